"""Work-precision diagrams of the solver study (issue 3), drawn by plot_file.py.

solvers.h5 (command `solvers`) -> work_precision_evaluations and
work_precision_wall_time: max angle error against
right-hand-side/residual evaluations and against wall time, log-log, one
panel per case (<scenario>/<variant>), one line per solver. Runs with a
different event sequence are hollow markers; failed or diverged runs are
drawn as crosses on the panel's top edge (their error is inf); the grey band
is below 3x the reference's uncertainty (ida vs cvode at the reference
tolerance), where errors cannot be measured. On the closed-loop case
(step_tdc), runs whose quantized measurement, hence command sequence,
left the reference's at some sample carry a black "+" (channel
same_commands = 0): their error is that of another control history.

problems.h5 (command `solvers --problems`) -> problems: significant correct digits (scd)
against evaluations and against wall time, one column per problem, one
line per solver; failed runs as crosses at scd = 0.

Reads the files with h5py only (the layout of validation/solver_study.h).
"""
import h5py
import matplotlib.pyplot as plt
import numpy as np

from figure_output import PAGE_IN

FIGURES = ["work_precision_evaluations", "work_precision_wall_time"]
PROBLEM_FIGURES = ["problems"]

# The study's labels (solver::integrator_labels, registry order).
SOLVERS = ["ida", "cvode", "dopri5", "rk4", "rosenbrock4", "arkode-dirk", "arkode-erk", "arkode-imex"]
STYLE = {"ida": ("C0", "o"), "cvode": ("C1", "s"), "dopri5": ("C2", "^"), "rk4": ("C3", "D"),
         "rosenbrock4": ("C4", "v"), "arkode-dirk": ("C5", "P"), "arkode-erk": ("C6", "X"),
         "arkode-imex": ("C7", "*")}
THRESHOLDS = [1e-3, 1e-6, 1e-9]


def labels(group):
    """The sweep groups under `group` (they carry a `solver` attribute): the
    known labels first, in SOLVERS order, then any other (a new integrator)."""
    found = [k for k in group if isinstance(group[k], h5py.Group) and "solver" in group[k].attrs]
    return [s for s in SOLVERS if s in found] + sorted(s for s in found if s not in SOLVERS)


def ch(group, name):
    return np.asarray(group[name][()], dtype=float)


def metric(group, name):
    if "metrics" in group and name in group["metrics"]:
        return float(group["metrics"][name][()])
    return float("nan")


def cases(f):
    """(label, {solver: group}) for every <scenario>/<variant> with sweep groups."""
    out = []
    for scenario in f:
        if not isinstance(f[scenario], h5py.Group):
            continue
        for variant in f[scenario]:
            g = f[scenario][variant]
            if not isinstance(g, h5py.Group):
                continue
            sweeps = {s: g[s] for s in labels(g)}
            if sweeps:
                out.append((f"{scenario}/{variant}", sweeps))
    return out


def panel(ax, label, sweeps, x_name, x_label):
    top = 1.0
    finite_errors = [e for g in sweeps.values() for e in ch(g, "max_angle_error") if np.isfinite(e) and e > 0]
    if finite_errors:
        top = max(finite_errors) * 30
    uncertainty = float("nan")
    for solver, g in sweeps.items():
        colour, marker = STYLE.get(solver, ("k", "."))
        x = ch(g, x_name)
        err = ch(g, "max_angle_error")
        same = ch(g, "same_events") > 0.5
        ref = ch(g, "is_reference") > 0.5 if "is_reference" in g else np.zeros_like(same)
        ok = np.isfinite(err) & (err > 0) & ~ref
        uncertainty = metric(g, "reference_uncertainty")
        ax.plot(x[ok], err[ok], "-", color=colour, lw=1, alpha=0.7)
        ax.plot(x[ok & same], err[ok & same], marker, color=colour, ms=4, label=solver)
        ax.plot(x[ok & ~same], err[ok & ~same], marker, mfc="none", color=colour, ms=6)
        if "same_commands" in g:
            other = ok & (ch(g, "same_commands") < 0.5)
            ax.plot(x[other], err[other], "+", color="k", ms=8, mew=1.2)
        bad = ~np.isfinite(err)
        if bad.any():
            ax.plot(x[bad], np.full(bad.sum(), top), "x", color=colour, ms=7, mew=1.5)
    for t in THRESHOLDS:
        ax.axhline(t, color="k", lw=0.6, ls=":")
    if np.isfinite(uncertainty) and uncertainty > 0:
        ax.axhspan(1e-30, 3 * uncertainty, color="0.85", zorder=0)
    ax.set_xscale("log")
    ax.set_yscale("log")
    lo = min(finite_errors) / 10 if finite_errors else 1e-12
    ax.set_ylim(min(lo, 1e-10), top * 3)
    ax.set_title(label, fontsize=9)
    ax.set_xlabel(x_label, fontsize=8)
    ax.set_ylabel("max angle error [deg]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3, which="both", lw=0.3)


def plant(f, out):
    found = cases(f)
    for x_name, x_label, name in (
        ("evaluations", "RHS / residual evaluations", "work_precision_evaluations"),
        ("wall_time", "wall time [s] (median)", "work_precision_wall_time"),
    ):
        n = len(found)
        cols = 3 if n > 4 else max(1, n)
        rows = (n + cols - 1) // cols
        fig, axes = plt.subplots(rows, cols, figsize=(PAGE_IN, 2.3 * rows + 0.6), squeeze=False)
        for ax, (label, sweeps) in zip(axes.flat, found):
            panel(ax, label, sweeps, x_name, x_label)
        for ax in list(axes.flat)[n:]:
            ax.axis("off")
        axes.flat[0].legend(fontsize=7, loc="lower left")
        fig.suptitle(
            "Work-precision: max |θ − θ_ref| (material point: strain as pulley angle); hollow: other "
            "event sequence, ×: failed/diverged, +: other command sequence (closed loop); grey: below "
            "reference accuracy",
            fontsize=7, wrap=True)
        fig.tight_layout()
        out.save(fig, name)


def problems(f, out):
    names = [p for p in ("hires", "rober", "vdpolm", "roberts_dae") if p in f]
    fig, axes = plt.subplots(2, len(names), figsize=(PAGE_IN, 4.4), squeeze=False)
    for col, problem in enumerate(names):
        for row, (x_name, x_label) in enumerate(
            (("evaluations", "RHS / residual evaluations"), ("wall_time", "wall time [s] (median)"))
        ):
            ax = axes[row][col]
            for solver in labels(f[problem]):
                g = f[problem][solver]
                colour, marker = STYLE.get(solver, ("k", "."))
                x, scd = ch(g, x_name), ch(g, "scd")
                ok = np.isfinite(scd)
                ax.plot(x[ok], scd[ok], "-" + marker, color=colour, ms=4, lw=1, label=solver)
                if (~ok).any():
                    ax.plot(x[~ok], np.zeros((~ok).sum()), "x", color=colour, ms=7, mew=1.5)
                if problem == "roberts_dae" and "root_time_digits" in g:
                    rd = ch(g, "root_time_digits")
                    okr = np.isfinite(rd)
                    ax.plot(x[okr], rd[okr], ":" + marker, mfc="none", color=colour, ms=4, lw=0.8,
                            label=f"{solver} root times")
            ax.axhline(8, color="k", lw=0.6, ls=":")
            ax.set_xscale("log")
            ax.set_title(problem, fontsize=9)
            ax.set_xlabel(x_label, fontsize=8)
            ax.set_ylabel("scd [digits]", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3, which="both", lw=0.3)
            if row == 0:
                ax.legend(fontsize=7)
    fig.suptitle("Standard stiff problems: mixed significant correct digits (Bari test set) vs work; "
                 "×: failed", fontsize=7)
    fig.tight_layout()
    out.save(fig, "problems")
