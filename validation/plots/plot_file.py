#!/usr/bin/python3
"""Figures from smasim HDF5 files: the one plotting path of smasim.

Usage: /usr/bin/python3 plot_file.py FILE.h5 [FILE2.h5 ...] -o DIR
           [--runs PATTERN] [--format png|pdf|svg] [--report FILE.tsv] [--list-outputs]

`smasim plot` runs this script, and every study command (`hysteresis`,
`paper`, `tune`, `solvers`, `compare`, `fit`) draws its figures through it.

- A study's file (root attribute `command`) gets that study's figures, with
  the names the study command writes (paper: major_loop, minor_loops,
  step_responses, phase_plots, limit_cycles; hysteresis: major_loop,
  minor_loops; tune: tune; solvers: work_precision_evaluations,
  work_precision_wall_time; solvers --problems: problems; compare and fit:
  <stem>_overlay, <stem>_residuals).
- A `smasim run` file, or the runs --runs selects (an fnmatch pattern on
  run group paths, e.g. 'minor_*' or '*/original'; it replaces the study
  figures), gets the run figures, every selected run of every file
  overlaid, legend "<file stem>:<run path>" for several files:
  <base>_time (angle, temperature, ξ, stress, voltage against time;
  process changes as dots on ξ, the jumps of ξ of the original kinetics as
  black bars), <base>_loop (angle and ξ against temperature), for material
  points <base>_point_time (strain, T, ξ, σ) and <base>_point_loop, for
  closed loops <base>_closed_loop (measured angle and reference, command,
  voltage, temperature at the samples) and <base>_limit_cycle (the last
  20 s: error on the true angle against time and its phase plot). <base>
  is the file's stem, or the stems joined by '+' (at most three, then
  '_and_N_more').
- With several files, study figures are prefixed by '<stem>_'.
- A failed run or file is plotted as far as it was computed; the script
  says where it stopped.

Exit status: 0 drawn; 2 bad input (a file that is missing, not HDF5, or
not written by smasim; no run matches --runs; two figures of the same
name), before any figure is written; 1 drawing failed.
--list-outputs prints the figure paths it would write, one a line, and
draws nothing (smasim checks them against the inputs first).
"""
import argparse
import fnmatch
import os
import sys


class BadInput(Exception):
    pass


try:
    import h5py
    import numpy as np
except ImportError as e:  # the python3 on PATH may lack them; /usr/bin/python3 has them
    print(f"plot_file.py: {sys.executable} cannot import {e.name} (needs h5py, numpy, matplotlib; "
          "scripts/setup.sh installs python3-h5py and python3-matplotlib)", file=sys.stderr)
    sys.exit(1)

JUMP = 1e-9  # |Δξ| above this at a process change is a jump (as in hysteresis.py)
LIMIT_CYCLE_WINDOW_S = 20.0  # MODEL.md §4: the limit-cycle metrics' window
LINE_STYLES = ["-", "--", "-.", ":"]


# ------------------------------------------------------------------ input --

def open_smasim_file(path):
    if not os.path.exists(path):
        raise BadInput(f"{path}: no such file")
    if os.path.isdir(path):
        raise BadInput(f"{path}: is a directory, not an HDF5 file")
    if not h5py.is_hdf5(path):
        raise BadInput(f"{path}: not an HDF5 file (smasim plot reads the .h5 files smasim writes)")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise BadInput(f"{path}: cannot be opened as HDF5: {e}")
    if "smasim_version" not in f.attrs or "command" not in f.attrs:
        f.close()
        raise BadInput(f"{path}: an HDF5 file not written by smasim (no root attributes "
                       "'smasim_version' and 'command'); smasim plot draws smasim's own files only")
    return f


def text(value):
    return value.decode() if isinstance(value, bytes) else str(value)


def runs_of(f):
    """Paths of the run groups: groups with a `status` attribute and a time channel `t`."""
    found = []

    def visit(name, obj):
        if isinstance(obj, h5py.Group) and "status" in obj.attrs and "t" in obj \
                and isinstance(obj["t"], h5py.Dataset):
            found.append(name)
    f.visititems(visit)
    return sorted(found)


def study_figures(command, stem):
    """The figure names (no extension) of a study's file, or None for a run file."""
    if command == "hysteresis":
        return ["major_loop", "minor_loops", "kinetics_comparison"]
    if command == "paper":
        return ["major_loop", "minor_loops", "kinetics_comparison", "step_responses", "phase_plots", "limit_cycles"]
    if command == "tune":
        return ["tune"]
    if command == "solvers":
        return ["work_precision_evaluations", "work_precision_wall_time"]
    if command == "solvers --problems":
        return ["problems"]
    if command in ("compare", "fit"):
        return [f"{stem}_overlay", f"{stem}_residuals"]
    return None


def draw_study(command, f, out, stem):
    import hysteresis
    if command == "hysteresis":
        hysteresis.draw(f, out, "")
    elif command == "paper":
        import paper
        hysteresis.draw(f, out, "hysteresis/")
        paper.draw(f, out)
    elif command == "tune":
        import tune
        tune.draw(f, out)
    elif command == "solvers":
        import solvers
        solvers.plant(f, out)
    elif command == "solvers --problems":
        import solvers
        solvers.problems(f, out)
    elif command in ("compare", "fit"):
        import regression
        regression.draw(f, out, stem)


class Run:
    """One selected run group of one file."""

    def __init__(self, file_path, f, path, label):
        self.file_path = file_path
        self.group = f[path]
        self.path = path
        self.label = label
        g = self.group
        self.kind = text(g.attrs.get("kind", "material_point" if "strain" in g else "actuator"))
        self.closed_loop = "t_sample" in g and "measured" in g
        self.failed = text(g.attrs.get("status", "")) != "complete"
        self.message = text(g.attrs.get("failure_message", ""))

    def has(self, name):
        return name in self.group and isinstance(self.group[name], h5py.Dataset) and self.group[name].ndim == 1

    def ch(self, name):
        return np.asarray(self.group[name][()], dtype=float)

    def xi_jumps(self):
        """(t, xi_before, xi_after) of the process changes where ξ jumped."""
        if "events" not in self.group:
            return []
        ev = self.group["events"][()]
        if ev.size == 0:
            return []
        keep = np.abs(ev["xi_after"] - ev["xi_before"]) > JUMP
        return list(zip(ev["t"][keep], ev["xi_before"][keep], ev["xi_after"][keep]))

    def change_times(self):
        if "events" not in self.group:
            return np.array([])
        ev = self.group["events"][()]
        if ev.size == 0:
            return np.array([])
        changes = np.array([text(a) != text(b) for a, b in zip(ev["from"], ev["to"])], dtype=bool)
        return np.asarray(ev["t"][changes], dtype=float)


def select_runs(files, pattern):
    several = len(files) > 1
    runs = []
    for path, stem, f in files:
        for run in runs_of(f):
            if pattern is not None and not fnmatch.fnmatchcase(run, pattern):
                continue
            label = f"{stem}:{run}" if several else run
            runs.append(Run(path, f, run, label))
    return runs


def base_name(stems):
    if len(stems) <= 3:
        return "+".join(stems)
    return f"{stems[0]}_and_{len(stems) - 1}_more"


def run_figures(runs, base):
    names = []
    if any(r.kind != "material_point" for r in runs):
        names += [f"{base}_time", f"{base}_loop"]
    if any(r.kind == "material_point" for r in runs):
        names += [f"{base}_point_time", f"{base}_point_loop"]
    if any(r.closed_loop for r in runs):
        names += [f"{base}_closed_loop", f"{base}_limit_cycle"]
    return names


# ----------------------------------------------------------- run figures --

def style(i):
    return dict(color=f"C{i % 10}", ls=LINE_STYLES[(i // 10 + i) % len(LINE_STYLES)])


def mark_changes(ax, run, st, y_name, x_of_t=None):
    """Dots at the process changes on the curve y(t) (or y(x(t)))."""
    times = run.change_times()
    if times.size == 0 or not run.has(y_name):
        return
    t, y = run.ch("t"), run.ch(y_name)
    idx = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
    x = t[idx] if x_of_t is None else run.ch(x_of_t)[idx]
    ax.plot(x, y[idx], "o", color=st["color"], ms=2.2, mfc="none", mew=0.6)


def draw_jumps(ax, run, x_of_t=None):
    """The original kinetics' jumps of ξ: a black bar from ξ before to after, a dot at after."""
    jumps = run.xi_jumps()
    if not jumps:
        return
    t = run.ch("t")
    for t_jump, before, after in jumps:
        x = t_jump if x_of_t is None else run.ch(x_of_t)[np.argmin(np.abs(t - t_jump))]
        ax.plot([x, x], [before, after], "k-", lw=1.6)
        ax.plot(x, after, "ko", ms=2.5)


def note_failures(fig, runs):
    failed = [r for r in runs if r.failed]
    if failed:
        fig.text(0.01, 0.005, "failed: " + "; ".join(
            f"{r.label} stopped at t = {r.ch('t')[-1] if r.ch('t').size else 0:.6g} s" for r in failed),
            fontsize=6, color="firebrick", va="bottom")


def time_figure(runs, out, name, panels, title):
    import matplotlib.pyplot as plt
    from figure_output import COLUMN_IN
    panels = [p for p in panels if any(r.has(p[0]) for r in runs)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(COLUMN_IN, 1.15 * len(panels) + 0.7),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    for i, run in enumerate(runs):
        st = style(i)
        t = run.ch("t")
        for ax, (channel, label, scale) in zip(axes, panels):
            if not run.has(channel):
                continue
            ax.plot(t, scale * run.ch(channel), lw=0.9, label=run.label, **st)
            if channel == "xi":
                mark_changes(ax, run, st, "xi")
                draw_jumps(ax, run)
    for ax, (_, label, _) in zip(axes, panels):
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time t [s]")
    axes[0].legend(loc="best")
    axes[0].set_title(title)
    note_failures(fig, runs)
    fig.tight_layout()
    fig.align_ylabels(axes)
    out.save(fig, name)


def loop_figure(runs, out, name, y_panels, title, xlabel):
    import matplotlib.pyplot as plt
    from figure_output import PAGE_IN
    y_panels = [p for p in y_panels if any(r.has(p[0]) for r in runs)]
    fig, axes = plt.subplots(1, len(y_panels), figsize=(PAGE_IN, 2.8), squeeze=False)
    axes = axes[0]
    for i, run in enumerate(runs):
        st = style(i)
        for ax, (channel, label, scale) in zip(axes, y_panels):
            if not run.has(channel) or not run.has("T"):
                continue
            ax.plot(run.ch("T"), scale * run.ch(channel), lw=0.9, label=run.label, **st)
            if channel == "xi":
                mark_changes(ax, run, st, "xi", x_of_t="T")
                draw_jumps(ax, run, x_of_t="T")
    for ax, (_, label, _) in zip(axes, y_panels):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
    axes[0].legend(loc="best")
    fig.suptitle(title)
    note_failures(fig, runs)
    fig.tight_layout()
    out.save(fig, name)


def loop_output(run):
    """(scale, unit, true-output channel) of a closed loop's samples: the
    rotary load's angle in degrees, a linear load's displacement (stored in
    m) in mm."""
    if run.has("x_sample"):
        return 1000.0, "mm", "x_sample"
    return 1.0, "deg", "theta_sample_deg"


def output_label(runs, angle, displacement):
    units = {loop_output(r)[1] for r in runs}
    return " / ".join(([angle] if "deg" in units else []) + ([displacement] if "mm" in units else []))


def closed_loop_figure(runs, out, name):
    import matplotlib.pyplot as plt
    from figure_output import PAGE_IN
    fig, axes = plt.subplots(2, 2, figsize=(PAGE_IN, 4.4), sharex=True)
    for i, run in enumerate(runs):
        st = style(i)
        t = run.ch("t_sample")
        scale = loop_output(run)[0]
        axes[0, 0].plot(t, scale * run.ch("measured"), lw=0.9, label=f"{run.label} measured", **st)
        if run.has("reference"):
            axes[0, 0].plot(t, scale * run.ch("reference"), color=st["color"], ls=":", lw=0.8,
                            label=f"{run.label} reference")
        axes[0, 1].plot(t, run.ch("u"), lw=0.9, **st)
        if run.has("V_sample"):
            axes[1, 0].plot(t, run.ch("V_sample"), lw=0.9, **st)
        if run.has("T_sample"):
            axes[1, 1].plot(t, run.ch("T_sample"), lw=0.9, **st)
    for ax, label in zip(axes.flat, [output_label(runs, "angle θ [deg]", "displacement x [mm]"),
                                     "command u = T_cmd − T_i [°C]",
                                     "voltage V [V]", "wire temperature T [°C]"]):
        ax.set_ylabel(label)
    for ax in axes[1]:
        ax.set_xlabel("time t [s] (samples t_k = kL)")
    axes[0, 0].legend(loc="best")
    fig.suptitle("Closed loop: measured output and reference, command, voltage, temperature")
    note_failures(fig, runs)
    fig.tight_layout()
    out.save(fig, name)


def limit_cycle_figure(runs, out, name):
    import matplotlib.pyplot as plt
    from figure_output import PAGE_IN
    fig, axes = plt.subplots(1, 2, figsize=(PAGE_IN, 2.8))
    for i, run in enumerate(runs):
        st = style(i)
        t = run.ch("t_sample")
        if t.size < 2:
            continue
        keep = t >= t[-1] - LIMIT_CYCLE_WINDOW_S
        scale, _, true_output = loop_output(run)
        reference = run.ch("reference") if run.has("reference") else np.zeros_like(t)
        e = scale * (reference - run.ch(true_output))[keep]
        axes[0].plot(t[keep], e, lw=0.9, label=run.label, **st)
        if e.size > 1:
            L = t[1] - t[0]
            axes[1].plot(e[1:], np.diff(e) / L, lw=0.7, **st)
    axes[0].set_xlabel("time t [s]")
    unit = output_label(runs, "deg", "mm")
    what = {"deg": "angle", "mm": "displacement"}.get(unit, "output")
    axes[0].set_ylabel(f"error on the true {what} e [{unit}]")
    axes[1].set_xlabel(f"error e [{unit}]")
    axes[1].set_ylabel(f"error rate ė [{unit}/s]")
    axes[0].legend(loc="best")
    fig.suptitle(f"Limit cycle: the last {LIMIT_CYCLE_WINDOW_S:g} s of each run (MODEL.md §4 window)")
    note_failures(fig, runs)
    fig.tight_layout()
    out.save(fig, name)


def draw_runs(runs, out, base):
    actuators = [r for r in runs if r.kind != "material_point"]
    points = [r for r in runs if r.kind == "material_point"]
    loops = [r for r in runs if r.closed_loop]
    if actuators:
        time_figure(actuators, out, f"{base}_time",
                    [("theta_deg", "angle θ [deg]", 1.0), ("x", "displacement x [mm]", 1000.0),
                     ("T", "temp. T [°C]", 1.0),
                     ("xi", "martensite ξ [-]", 1.0), ("sigma", "stress σ [MPa]", 1.0),
                     ("V", "voltage V [V]", 1.0)],
                    "Actuator runs (T prescribed where no voltage is shown)")
        loop_figure(actuators, out, f"{base}_loop",
                    [("theta_deg", "angle θ [deg]", 1.0), ("x", "displacement x [mm]", 1000.0),
                     ("xi", "martensite fraction ξ [-]", 1.0)],
                    "Hysteresis: angle and martensite fraction against temperature", "wire temperature T [°C]")
    if points:
        time_figure(points, out, f"{base}_point_time",
                    [("strain", "strain ε [%]", 100.0), ("T", "temp. T [°C]", 1.0),
                     ("xi", "martensite ξ [-]", 1.0), ("sigma", "stress σ [MPa]", 1.0)],
                    "Material-point runs (T and σ prescribed)")
        loop_figure(points, out, f"{base}_point_loop",
                    [("xi", "martensite fraction ξ [-]", 1.0), ("strain", "strain ε [%]", 100.0)],
                    "Hysteresis: martensite fraction and strain against temperature", "temperature T [°C]")
    if loops:
        closed_loop_figure(loops, out, f"{base}_closed_loop")
        limit_cycle_figure(loops, out, f"{base}_limit_cycle")


# ------------------------------------------------------------------- main --

def plan(args):
    """(files, jobs, outputs): the opened files, what to draw, every figure path."""
    from figure_output import FigureOutput
    files = []
    try:
        for path in args.files:
            stem = os.path.splitext(os.path.basename(path))[0]
            files.append((path, stem, open_smasim_file(path)))
    except BadInput:
        for _, _, f in files:
            f.close()
        raise
    several = len(files) > 1
    jobs, names = [], []
    run_files = []
    for path, stem, f in files:
        command = text(f.attrs["command"])
        figures = None if args.runs is not None else study_figures(command, stem)
        if figures is None:
            run_files.append((path, stem, f))
            continue
        prefix = f"{stem}_" if several and command not in ("compare", "fit") else ""
        jobs.append(("study", command, f, stem, prefix))
        names += [prefix + n for n in figures]
    if run_files:
        runs = select_runs(run_files, args.runs)
        if not runs:
            what = f"matches --runs '{args.runs}'" if args.runs is not None else "was found"
            raise BadInput(f"{', '.join(p for p, _, _ in run_files)}: no run group {what} "
                           f"(runs: {', '.join(r for _, _, f in run_files for r in runs_of(f)) or 'none'})")
        base = base_name([s for _, s, _ in run_files])
        jobs.append(("runs", runs, base))
        names += run_figures(runs, base)
    probe = FigureOutput(args.output, args.format)
    outputs = [probe.path(n) for n in names]
    seen = set()
    for o in outputs:
        if o in seen:
            raise BadInput(f"two figures would be written to {o} (files of the same stem?); "
                           "plot them one at a time or into different -o directories")
        seen.add(o)
    return files, jobs, outputs


def print_status(files, jobs):
    """Says which file or run failed and where it stopped (on stderr: a study
    command's buffered stdout would otherwise interleave with it)."""
    for path, _, f in files:
        status = text(f.attrs.get("status", ""))
        if status != "complete":
            print(f"{path}: file status '{status}': {text(f.attrs.get('failure_message', ''))}",
                  file=sys.stderr)
    for job in jobs:
        if job[0] == "runs":
            for r in job[1]:
                if r.failed:
                    t = r.ch("t")
                    where = f"stopped at t = {t[-1]:.9g} s ({t.size} rows)" if t.size else "no rows"
                    print(f"{r.file_path}:{r.path}: failed, plotted as far as computed: {where}: {r.message}",
                          file=sys.stderr)


def main(argv):
    parser = argparse.ArgumentParser(prog="plot_file.py", description=__doc__.split("\n")[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("-o", "--output", help="output directory (default: the first file's)")
    parser.add_argument("--runs", help="fnmatch pattern on run group paths")
    parser.add_argument("--format", default="png", choices=["png", "pdf", "svg"])
    parser.add_argument("--report", help="write the plotted lines' lengths and end values here (TSV)")
    parser.add_argument("--list-outputs", action="store_true", help="print the figure paths only")
    args = parser.parse_args(argv)
    if args.output is None:
        args.output = os.path.dirname(args.files[0]) or "."
    try:
        files, jobs, outputs = plan(args)
    except BadInput as e:
        print(f"smasim plot: bad input: {e}", file=sys.stderr)
        return 2
    if args.list_outputs:
        try:
            import matplotlib  # noqa: F401  (drawing will need it)
        except ImportError:
            print(f"smasim plot: {sys.executable} cannot import matplotlib (scripts/setup.sh installs "
                  "python3-matplotlib)", file=sys.stderr)
            return 1
        print("\n".join(outputs))
        return 0
    try:
        os.makedirs(args.output, exist_ok=True)
    except OSError as e:
        print(f"smasim plot: cannot create the output directory {args.output}: {e}", file=sys.stderr)
        return 1
    from figure_output import FigureOutput, apply_style
    apply_style()
    report = open(args.report, "w", encoding="utf-8") if args.report else None
    try:
        print_status(files, jobs)
        for job in jobs:
            if job[0] == "study":
                _, command, f, stem, prefix = job
                draw_study(command, f, FigureOutput(args.output, args.format, prefix, report), stem)
            else:
                _, runs, base = job
                draw_runs(runs, FigureOutput(args.output, args.format, "", report), base)
    except (KeyError, ValueError, TypeError, IndexError) as e:
        print(f"smasim plot: cannot draw: {type(e).__name__}: {e} (is the file complete?)", file=sys.stderr)
        return 1
    finally:
        if report is not None:
            report.close()
        for _, _, f in files:
            f.close()
    return 0


if __name__ == "__main__":
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import safe_save
    safe_save.run(main, sys.argv[1:])
