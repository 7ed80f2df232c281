#!/usr/bin/python3
"""Figures of the hysteresis study (paper Figs. 3 and 4) from hysteresis.h5.

Usage: /usr/bin/python3 hysteresis.py FILE.h5 OUTPUT_DIR [GROUP_PREFIX]
Writes OUTPUT_DIR/major_loop.png and OUTPUT_DIR/minor_loops.png from the
groups <prefix>major_loop/..., <prefix>minor_*/... (prefix "" in
hysteresis.h5, "hysteresis/" in paper.h5). Reads the file with h5py only,
so it shows the layout any reader sees.
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import safe_save  # noqa: E402  (beside this script)

JUMP = 1e-9  # |Δξ| above this at a process change is a jump


def channel(group, name):
    return np.asarray(group[name][()])


def jumps(group):
    """(t, xi_before, xi_after) of the process changes where ξ jumped."""
    ev = group["events"][()]
    if ev.size == 0:
        return []
    keep = np.abs(ev["xi_after"] - ev["xi_before"]) > JUMP
    return list(zip(ev["t"][keep], ev["xi_before"][keep], ev["xi_after"][keep]))


def temperature_at(group, t):
    ts, temps = channel(group, "t"), channel(group, "T")
    return temps[np.argmin(np.abs(ts - t))]


def major_loop(f, out, prefix):
    g = f[prefix + "major_loop/modified"]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(channel(g, "T"), channel(g, "theta_deg"), lw=1.5, label="modified Liang model (IDA)")
    m = g["metrics"]
    for key, style in (("ma_start_T", "r:"), ("ma_end_T", "r--"), ("am_start_T", "b:"), ("am_end_T", "b--")):
        if key in m:
            ax.axvline(m[key][()], color=style[0], ls=style[1:], lw=0.8, label=f"{key} = {m[key][()]:.1f} °C")
    ax.set_xlabel("wire temperature T [°C]")
    ax.set_ylabel("angle θ [deg]")
    ax.set_title("Major loop: voltage 0 → 4 V → 0 over 200 s (paper Fig. 3)")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    safe_save.save(fig, f"{out}/major_loop.png", dpi=130)
    plt.close(fig)


def minor_loops(f, out, prefix):
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, name, title in zip(
        axes,
        ("minor_isobaric", "minor_actuator"),
        ("(a) material point at 150 MPa", "(b) actuator, prescribed T"),
    ):
        for variant, style in (("modified", "-"), ("original", "--")):
            g = f[f"{prefix}{name}/{variant}"]
            ax.plot(channel(g, "T"), channel(g, "xi"), style, lw=1.3, label=f"{variant} Liang")
            for t, before, after in jumps(g):
                temp = temperature_at(g, t)
                ax.plot([temp, temp], [before, after], "k-", lw=2)
                ax.plot(temp, after, "ko", ms=4)
                ax.annotate(f"Δξ={after - before:+.3f}", (temp, after), fontsize=7,
                            xytext=(4, -10), textcoords="offset points")
        ax.set_xlabel("wire temperature T [°C]")
        ax.set_ylabel("martensite fraction ξ [-]")
        ax.set_title(f"Minor loops {title} (paper Fig. 4)", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    safe_save.save(fig, f"{out}/minor_loops.png", dpi=130)
    plt.close(fig)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    prefix = sys.argv[3] if len(sys.argv) == 4 else ""
    with h5py.File(sys.argv[1], "r") as f:
        major_loop(f, sys.argv[2], prefix)
        minor_loops(f, sys.argv[2], prefix)


if __name__ == "__main__":
    safe_save.run(main)
