#!/usr/bin/python3
"""Figures of `smasim paper` (paper Figs. 6-10) from paper.h5.

Usage: /usr/bin/python3 paper.py PAPER.h5 OUTPUT_DIR
Writes step_responses.png (angle, temperature, voltage and command of the six
controllers, Figs. 6-9), phase_plots.png (error against error rate, Fig. 10)
and limit_cycles.png (the last 20 s of the error on the true angle).
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import safe_save  # noqa: E402  (beside this script)

CONTROLLERS = ["pid_zn", "tdc", "pid_tdc", "smcte", "smcte_bl", "relay"]
LABELS = {"pid_zn": "Z.N. PID", "tdc": "TDC", "pid_tdc": "PID (TDC gains)", "smcte": "SMCTE",
          "smcte_bl": "SMCTE-BL", "relay": "relay"}


def sample(g, name):
    return np.asarray(g[name][()])


def step_responses(f, out):
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), sharex=True)
    for name in CONTROLLERS:
        g = f[name]
        t = sample(g, "t_sample")
        axes[0, 0].plot(t, sample(g, "measured"), lw=1, label=LABELS[name])
        axes[0, 1].plot(t, sample(g, "T_sample"), lw=1)
        axes[1, 0].plot(t, sample(g, "V_sample"), lw=1)
        axes[1, 1].plot(t, sample(g, "u"), lw=1)
    axes[0, 0].axhline(80, color="k", ls=":", lw=0.8)
    for ax, label in zip(axes.flat, ["measured angle [deg]", "wire temperature T [°C]",
                                     "voltage V [V]", "command u = T_cmd − T_i [°C]"]):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.set_xlim(0, 20)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("80° step responses (paper Figs. 6–9), first 20 s of 100 s")
    fig.tight_layout()
    safe_save.save(fig, f"{out}/step_responses.png", dpi=120)
    plt.close(fig)


def phase_plots(f, out):
    fig, axes = plt.subplots(2, 3, figsize=(13, 8))
    for ax, name in zip(axes.flat, CONTROLLERS):
        g = f[name]
        t = sample(g, "t_sample")
        e = 80.0 - sample(g, "measured")
        e_true = 80.0 - sample(g, "theta_sample_deg")
        L = t[1] - t[0]
        ax.plot(e_true[1:], np.diff(e_true) / L, lw=0.8, label="true angle")
        ax.plot(e[1:], np.diff(e) / L, ".", ms=2, alpha=0.5, label="measured")
        ax.set_title(f"{LABELS[name]}: T_settle = {g.attrs['t_settle']:.2f} s", fontsize=10)
        ax.set_xlabel("error e [deg]")
        ax.set_ylabel("error rate ė [deg/s]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Error / error-rate phase plots (paper Fig. 10)")
    fig.tight_layout()
    safe_save.save(fig, f"{out}/phase_plots.png", dpi=120)
    plt.close(fig)


def limit_cycles(f, out):
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), sharex=True)
    for name in CONTROLLERS:
        g = f[name]
        t = sample(g, "t_sample")
        keep = t >= t[-1] - 20.0
        e_true = 80.0 - sample(g, "theta_sample_deg")
        axes[0].plot(t[keep], e_true[keep], lw=1,
                     label=f"{LABELS[name]} (Δe = {g.attrs['true_delta_error']:.3f}°)")
        axes[1].plot(t[keep], sample(g, "u")[keep], lw=1, label=f"{LABELS[name]} ({int(g.attrs['chattering'])} reversals)")
    axes[0].set_ylabel("error on the true angle [deg]")
    axes[1].set_ylabel("command u [°C]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle("Limit cycles over the last 20 s (MODEL.md §4 window)")
    fig.tight_layout()
    safe_save.save(fig, f"{out}/limit_cycles.png", dpi=120)
    plt.close(fig)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with h5py.File(sys.argv[1], "r") as f:
        step_responses(f, sys.argv[2])
        phase_plots(f, sys.argv[2])
        limit_cycles(f, sys.argv[2])


if __name__ == "__main__":
    safe_save.run(main)
