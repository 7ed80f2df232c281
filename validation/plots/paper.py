"""Figures of `smasim paper` (paper Figs. 6-10) from paper.h5, drawn by plot_file.py.

step_responses (angle, temperature, voltage and command of the six
controllers, Figs. 6-9), phase_plots (error against error rate, Fig. 10)
and limit_cycles (the last 20 s of the error on the true angle). The
hysteresis figures of paper.h5 are hysteresis.py's (prefix "hysteresis/").
"""
import matplotlib.pyplot as plt
import numpy as np

from figure_output import PAGE_IN

FIGURES = ["step_responses", "phase_plots", "limit_cycles"]

CONTROLLERS = ["pid_zn", "tdc", "pid_tdc", "smcte", "smcte_bl", "relay"]
LABELS = {"pid_zn": "Z.N. PID", "tdc": "TDC", "pid_tdc": "PID (TDC gains)", "smcte": "SMCTE",
          "smcte_bl": "SMCTE-BL", "relay": "relay"}
# TDC and SMCTE-BL (and PID with TDC gains) nearly coincide: colour, line
# style and sparse markers keep every controller readable in print.
STYLES = {"pid_zn": dict(color="C0", ls="-"),
          "tdc": dict(color="C1", ls="-", marker="o", ms=2.5, markevery=0.08),
          "pid_tdc": dict(color="C2", ls="-."),
          "smcte": dict(color="C3", ls=":"),
          "smcte_bl": dict(color="C4", ls="--", marker="x", ms=3, markevery=(0.04, 0.08)),
          "relay": dict(color="C5", ls=(0, (5, 1, 1, 1, 1, 1)))}


def sample(g, name):
    return np.asarray(g[name][()])


def step_responses(f, out):
    fig, axes = plt.subplots(2, 2, figsize=(PAGE_IN, 4.8), sharex=True)
    for name in CONTROLLERS:
        g = f[name]
        t = sample(g, "t_sample")
        style = STYLES[name]
        axes[0, 0].plot(t, sample(g, "measured"), lw=1, label=LABELS[name], **style)
        axes[0, 1].plot(t, sample(g, "T_sample"), lw=1, **style)
        axes[1, 0].plot(t, sample(g, "V_sample"), lw=1, **style)
        axes[1, 1].plot(t, sample(g, "u"), lw=1, **style)
    axes[0, 0].axhline(80, color="k", ls=":", lw=0.8)
    for ax, label in zip(axes.flat, ["measured angle [deg]", "wire temperature T [°C]",
                                     "voltage V [V]", "command u = T_cmd − T_i [°C]"]):
        ax.set_ylabel(label)
        ax.set_xlim(0, 20)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].legend(ncol=2)
    fig.suptitle("80° step responses (paper Figs. 6–9), first 20 s of 100 s")
    fig.tight_layout()
    out.save(fig, "step_responses")


def phase_plots(f, out):
    fig, axes = plt.subplots(2, 3, figsize=(PAGE_IN, 4.6))
    for ax, name in zip(axes.flat, CONTROLLERS):
        g = f[name]
        t = sample(g, "t_sample")
        e = 80.0 - sample(g, "measured")
        e_true = 80.0 - sample(g, "theta_sample_deg")
        L = t[1] - t[0]
        ax.plot(e_true[1:], np.diff(e_true) / L, lw=0.8, label="true angle")
        ax.plot(e[1:], np.diff(e) / L, ".", ms=2, alpha=0.5, label="measured")
        ax.set_title(f"{LABELS[name]}: T_settle = {g.attrs['t_settle']:.2f} s")
        ax.set_xlabel("error e [deg]")
        ax.set_ylabel("error rate ė [deg/s]")
    axes[0, 0].legend()
    fig.suptitle("Error / error-rate phase plots (paper Fig. 10)")
    fig.tight_layout()
    out.save(fig, "phase_plots")


def limit_cycles(f, out):
    fig, axes = plt.subplots(2, 1, figsize=(PAGE_IN, 4.6), sharex=True)
    for name in CONTROLLERS:
        g = f[name]
        t = sample(g, "t_sample")
        keep = t >= t[-1] - 20.0
        e_true = 80.0 - sample(g, "theta_sample_deg")
        style = dict(STYLES[name], markevery=0.05) if "marker" in STYLES[name] else STYLES[name]
        axes[0].plot(t[keep], e_true[keep], lw=1,
                     label=f"{LABELS[name]} (Δe = {g.attrs['true_delta_error']:.3f}°)", **style)
        axes[1].plot(t[keep], sample(g, "u")[keep], lw=1,
                     label=f"{LABELS[name]} ({int(g.attrs['chattering'])} reversals)", **style)
    axes[0].set_ylabel("error on the true angle [deg]")
    axes[1].set_ylabel("command u [°C]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.legend(ncol=3)
    fig.suptitle("Limit cycles over the last 20 s (MODEL.md §4 window)")
    fig.tight_layout()
    out.save(fig, "limit_cycles")


def draw(f, out):
    step_responses(f, out)
    phase_plots(f, out)
    limit_cycles(f, out)
