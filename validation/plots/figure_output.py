"""Where and how every smasim figure is saved (shared by plot_file.py and the
study modules it dispatches to).

A FigureOutput knows the output directory, the format (png, pdf or svg), a
name prefix (the file stem when several files are plotted) and, when asked
for, a report: one tab-separated line per drawn line of every figure
(figure path, axes index, axes y label, line label, points, first and last
x and y, at full precision), so that a test can compare what was plotted
with the HDF5 datasets. Every figure goes through safe_save.save (atomic,
never replaces a non-regular file).
"""
import os

import numpy as np

import safe_save  # beside this script

# matplotlib is imported on the first figure only: listing the figures a
# file gets (plot_file.py --list-outputs) needs h5py alone, and is fast.

FORMATS = ("png", "pdf", "svg")

# One journal column is 3.5 in, a full page width 7.2 in (IEEE/Elsevier);
# fonts of 8 pt stay legible at that size.
COLUMN_IN = 3.5
PAGE_IN = 7.2
STYLE = {
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 6.5,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "figure.titlesize": 9,
    "lines.linewidth": 1.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.4,
}
DPI = 200


def apply_style():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update(STYLE)


def report_value(v):
    return repr(float(v)) if np.ndim(v) == 0 else "nan"


class FigureOutput:
    def __init__(self, directory, fmt="png", prefix="", report=None):
        if fmt not in FORMATS:
            raise ValueError(f"format {fmt!r}: allowed are {', '.join(FORMATS)}")
        self.directory = directory
        self.fmt = fmt
        self.prefix = prefix
        self.report = report  # an open text file or None
        self.written = []

    def path(self, name):
        """The path of figure `name` (no extension)."""
        return os.path.join(self.directory, f"{self.prefix}{name}.{self.fmt}")

    def save(self, fig, name, dpi=DPI):
        path = self.path(name)
        if self.report is not None:
            self._report(fig, path)
        safe_save.save(fig, path, dpi=dpi)
        import matplotlib.pyplot as plt
        plt.close(fig)
        self.written.append(path)

    def _report(self, fig, path):
        for index, ax in enumerate(fig.axes):
            for line in ax.get_lines():
                x = np.asarray(line.get_xdata(), dtype=float)
                y = np.asarray(line.get_ydata(), dtype=float)
                if x.size == 0:
                    continue
                label = line.get_label()
                if label.startswith("_"):
                    label = ""
                fields = [path, str(index), ax.get_ylabel(), label, str(x.size),
                          report_value(x[0]), report_value(x[-1]), report_value(y[0]), report_value(y[-1])]
                self.report.write("\t".join(f.replace("\t", " ").replace("\n", " ") for f in fields) + "\n")
