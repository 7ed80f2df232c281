"""Figures of `smasim compare` and `smasim fit` (validation/regression.h),
drawn by plot_file.py.

Isobaric datasets: STEM_overlay (measured and simulated strain against
temperature, one panel per test, every heating and cooling branch of any
number of cycles, the tangent-intersection temperatures of data and model)
and STEM_residuals (simulated - measured strain against temperature and
against the row index, per test). Actuator datasets (tests with
output_measured): STEM_overlay (measured and simulated output, angle in deg
or displacement in mm, against time, with the input and the simulated wire
temperature, one panel per test) and STEM_residuals (simulated - measured
output against time). STEM is the file's stem. Reads the groups tests/<name> (and fit, when present)
with h5py only, so it shows the layout any reader sees.
"""
import matplotlib.pyplot as plt
import numpy as np

from figure_output import COLUMN_IN, PAGE_IN

FIGURES = ["overlay", "residuals"]  # each after "<stem>_"


def channel(group, name):
    return np.asarray(group[name][()])


def metric(group, name):
    m = group["metrics"]
    return float(m[name][()]) if name in m else float("nan")


def tests(f):
    if "tests" not in f:
        return []
    groups = [(name, f["tests"][name]) for name in f["tests"]]
    return sorted(groups, key=lambda ng: (metric(ng[1], "stress_used"), ng[0]))


def branches(g):
    """(heating mask, cooling mask); the peak row belongs to both."""
    b = channel(g, "branch")
    heating = b == 0
    cooling = b == 1
    peak = int(metric(g, "peak_row"))
    if 0 <= peak < len(b):
        cooling = cooling.copy()
        cooling[peak] = True
    return heating, cooling


def segments(g):
    """[(heating, rows)] per branch in row order (any number of cycles); each
    branch after the first also gets the turning row it starts from. Files
    without the channel branch_index: the heating and cooling masks."""
    if "branch_index" not in g:
        heating, cooling = branches(g)
        return [(True, np.flatnonzero(heating)), (False, np.flatnonzero(cooling))]
    b = channel(g, "branch")
    index = channel(g, "branch_index")
    out = []
    for j in np.unique(index):
        rows = np.flatnonzero(index == j)
        if rows[0] > 0:
            rows = np.concatenate(([rows[0] - 1], rows))
        out.append((bool(b[rows[-1]] == 0), rows))
    return out


def label(g):
    stress = metric(g, "stress_used")
    return f"{stress:.0f} MPa" if np.isfinite(stress) else ""


def overlay(f, out, stem):
    ts = tests(f)
    fig, axes = plt.subplots(1, max(len(ts), 1), figsize=(min(PAGE_IN, 2.5 * max(len(ts), 1) + 0.6), 3.0), squeeze=False)
    for ax, (name, g) in zip(axes[0], ts):
        T = channel(g, "T")
        data = 100 * channel(g, "strain_measured")
        model = 100 * channel(g, "strain_simulated")
        seen = set()
        for heating, rows in segments(g):
            kind = "heating" if heating else "cooling"
            first = kind not in seen
            seen.add(kind)
            ax.plot(T[rows], data[rows], ".", ms=2.5, color="tab:red" if heating else "tab:blue", alpha=0.6,
                    label=f"data, {kind}" if first else None)
            ax.plot(T[rows], model[rows], "-", lw=1.4, color="darkred" if heating else "navy",
                    label=f"model, {kind}" if first else None)
        for key, color, style in (("A_s", "tab:red", ":"), ("A_f", "tab:red", "--"),
                                  ("M_s", "tab:blue", "--"), ("M_f", "tab:blue", ":")):
            for source, alpha in (("data", 0.35), ("model", 0.9)):
                v = metric(g, f"{source}_{key}")
                if np.isfinite(v):
                    ax.axvline(v, color=color, ls=style, lw=0.7, alpha=alpha)
        ax.set_title(f"{name} ({label(g)})\nRMSE {100 * metric(g, 'rmse'):.3f} %, "
                     f"offset {100 * metric(g, 'offset'):.3f} %")
        ax.set_xlabel("temperature T [°C]")
        ax.set_ylabel("strain [%] (data's zero: hot austenite)")
    if ts:
        axes[0][0].legend(loc="lower left")
    title = "Isobaric tests: data and model (vertical lines: tangent-intersection A_s, A_f, M_s, M_f; faint: data)"
    if "fit" in f:
        m = f["fit"]["metrics"]
        names = [n for n in ("A_s", "A_f", "M_s", "M_f", "C_A", "C_M", "eps_L", "E", "Theta") if n in m]
        fitted = ", ".join(f"{n} = {float(m[n][()]):.4g}" for n in names)
        title += "\nfitted: " + fitted
    fig.suptitle(title, fontsize=7)
    fig.tight_layout()
    out.save(fig, stem + "_overlay")


def residuals(f, out, stem):
    ts = tests(f)
    fig, axes = plt.subplots(2, 1, figsize=(COLUMN_IN, 4.6))
    for name, g in ts:
        T = channel(g, "T")
        r = 100 * channel(g, "residual")
        line = None
        seen = set()
        for heating, rows in segments(g):
            kind = "heating" if heating else "cooling"
            lab = f"{name}, {kind}" if kind not in seen else None
            seen.add(kind)
            drawn, = axes[0].plot(T[rows], r[rows], "-" if heating else "--", lw=1.0,
                                  color=None if line is None else line.get_color(), label=lab)
            line = line or drawn
        axes[1].plot(np.arange(len(r)), r, "-", lw=1.0, color=None if line is None else line.get_color(), label=name)
    axes[0].set_xlabel("temperature T [°C]")
    axes[1].set_xlabel("data row (pseudo-time t_k = k s)")
    for ax in axes:
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel("model - data [% strain]")
        ax.legend()
    axes[0].set_title("Strain residuals (simulated with its offset - measured)")
    fig.tight_layout()
    out.save(fig, stem + "_residuals")


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def actuator_tests(f):
    if "tests" not in f:
        return []
    return sorted(((name, f["tests"][name]) for name in f["tests"]), key=lambda ng: ng[0])


def is_actuator(f):
    ts = actuator_tests(f)
    return bool(ts) and "output_measured" in ts[0][1]


def output_scale(g):
    """(factor, unit) to show the output in: mm for a displacement in m."""
    units = text(g["output_measured"].attrs.get("units", ""))
    return (1e3, "mm") if units.split(" ")[0] == "m" else (1.0, units.split(" ")[0] or "SI")


def actuator_overlay(f, out, stem):
    ts = actuator_tests(f)
    fig, axes = plt.subplots(2, max(len(ts), 1), figsize=(min(PAGE_IN, 2.6 * max(len(ts), 1) + 0.6), 4.4),
                             squeeze=False, sharex="col")
    for k, (name, g) in enumerate(ts):
        t = channel(g, "t")
        scale, unit = output_scale(g)
        top, bottom = axes[0][k], axes[1][k]
        top.plot(t, scale * channel(g, "output_measured"), ".", ms=1.5, color="tab:gray", alpha=0.6, label="measured")
        top.plot(t, scale * channel(g, "output_simulated"), "-", lw=1.2, color="tab:red", label="simulated")
        top.set_title(f"{name}\nRMSE {scale * metric(g, 'rmse'):.3g} {unit}, "
                      f"max {scale * metric(g, 'max_error'):.3g} {unit}")
        top.set_ylabel(f"output [{unit}]")
        bottom.plot(t, channel(g, "T"), "-", lw=1.0, color="tab:orange", label="wire T (model)")
        bottom.set_ylabel("temperature T [°C]")
        bottom.set_xlabel("time t [s]")
        if "input" in g:
            twin = bottom.twinx()
            twin.step(t, channel(g, "input"), where="post", lw=0.8, color="tab:blue", alpha=0.7)
            twin.set_ylabel("input (as driven)", color="tab:blue", fontsize=6)
    if ts:
        axes[0][0].legend(loc="best")
    title = "Actuator tests: measured and simulated output (top), wire temperature and input (bottom)"
    if "fit" in f:
        m = f["fit"]["metrics"]
        names = [n for n in text(f["fit"].attrs.get("parameter_order", "")).split(",") if n in m]
        title += "\nfitted: " + ", ".join(f"{n} = {float(m[n][()]):.4g}" for n in names)
    fig.suptitle(title, fontsize=7)
    fig.tight_layout()
    out.save(fig, stem + "_overlay")


def actuator_residuals(f, out, stem):
    ts = actuator_tests(f)
    fig, ax = plt.subplots(1, 1, figsize=(COLUMN_IN, 2.8))
    unit = "SI"
    for name, g in ts:
        scale, unit = output_scale(g)
        ax.plot(channel(g, "t"), scale * channel(g, "residual"), "-", lw=0.9, label=name)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(f"simulated - measured [{unit}]")
    ax.set_title("Output residuals (simulated with its offset - measured)")
    if ts:
        ax.legend()
    fig.tight_layout()
    out.save(fig, stem + "_residuals")


def draw(f, out, stem):
    if is_actuator(f):
        actuator_overlay(f, out, stem)
        actuator_residuals(f, out, stem)
        return
    overlay(f, out, stem)
    residuals(f, out, stem)
