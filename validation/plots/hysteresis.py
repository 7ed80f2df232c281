"""Figures of the hysteresis study (paper Figs. 3 and 4), drawn by plot_file.py.

major_loop and minor_loops from the groups <prefix>major_loop/...,
<prefix>minor_*/... (prefix "" in hysteresis.h5, "hysteresis/" in
paper.h5). Reads the file with h5py only, so it shows the layout any
reader sees.
"""
import matplotlib.pyplot as plt
import numpy as np

from figure_output import COLUMN_IN, PAGE_IN

FIGURES = ["major_loop", "minor_loops", "kinetics_comparison"]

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
    fig, ax = plt.subplots(figsize=(COLUMN_IN, 2.8))
    ax.plot(channel(g, "T"), channel(g, "theta_deg"), lw=1.5, label="modified Liang model (IDA)")
    m = g["metrics"]
    for key, style in (("ma_start_T", "r:"), ("ma_end_T", "r--"), ("am_start_T", "b:"), ("am_end_T", "b--")):
        if key in m:
            ax.axvline(m[key][()], color=style[0], ls=style[1:], lw=0.8, label=f"{key} = {m[key][()]:.1f} °C")
    ax.set_xlabel("wire temperature T [°C]")
    ax.set_ylabel("angle θ [deg]")
    ax.set_title("Major loop: V = 0 → 4 V → 0 over 200 s (paper Fig. 3)")
    ax.legend(loc="upper left")
    fig.tight_layout()
    out.save(fig, "major_loop")


def minor_loops(f, out, prefix):
    fig, axes = plt.subplots(1, 2, figsize=(PAGE_IN, 3.0))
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
                ax.annotate(f"Δξ={after - before:+.3f}", (temp, after), fontsize=6,
                            xytext=(4, -10), textcoords="offset points")
        ax.set_xlabel("wire temperature T [°C]")
        ax.set_ylabel("martensite fraction ξ [-]")
        ax.set_title(f"Minor loops {title} (paper Fig. 4)")
        ax.legend()
    fig.tight_layout()
    out.save(fig, "minor_loops")


# Line styles of the kinetics laws (models/README.md), in the order drawn.
KINETICS_STYLES = (
    ("modified", "-", "Liang modified"),
    ("original", "--", "Liang original"),
    ("tanaka", "-.", "Tanaka continuous"),
    ("tanaka_original", ":", "Tanaka original"),
    ("brinson", "k-", "Brinson (1993)"),
)


def kinetics_comparison(f, out, prefix):
    """The major loop and both minor-loop sequences of every kinetics law the
    file holds, on one page: where the laws' transformation bands, strokes
    and reversal treatments differ."""
    panels = (
        ("major_loop", "theta_deg", "angle θ [deg]", "(a) major loop, actuator"),
        ("minor_isobaric", "xi", "martensite fraction ξ [-]", "(b) minor loops, 150 MPa point"),
        ("minor_actuator", "xi", "martensite fraction ξ [-]", "(c) minor loops, actuator"),
    )
    fig, axes = plt.subplots(1, 3, figsize=(PAGE_IN, 2.8))
    for ax, (name, y, ylabel, title) in zip(axes, panels):
        for variant, style, label in KINETICS_STYLES:
            path = f"{prefix}{name}/{variant}"
            if path in f:
                g = f[path]
                ax.plot(channel(g, "T"), channel(g, y), style, lw=1.1, label=label)
        ax.set_xlabel("wire temperature T [°C]")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.legend()
    fig.suptitle("Kinetics laws compared on the paper's scenarios")
    fig.tight_layout()
    out.save(fig, "kinetics_comparison")


def draw(f, out, prefix=""):
    major_loop(f, out, prefix)
    minor_loops(f, out, prefix)
    kinetics_comparison(f, out, prefix)
