"""The studies of validation/ from Python: hysteresis, paper, solvers, compare, fit."""

from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional, Union

import numpy as np

from . import _smasim as _core
from .parameters import Parameters, _core_parameters
from .results import Run, _decode, load

PathLike = Union[str, os.PathLike]


class StudyResult:
    """A study as its command writes it: ``status`` (0 when it checked out),
    ``log`` (what the command prints), ``file`` (its HDF5 file), ``runs``
    (group path -> Run, from that file), ``attributes`` (the file's), and
    the study's ``table`` where it has one."""

    def __init__(self, status: int, log: str, file: Path, table: Any = None):
        self.status, self.log, self.file = status, log, file
        runs = load(file)
        self.attributes = runs.pop("/")
        self.runs = runs
        self.table = table

    def __repr__(self) -> str:
        return f"smasim.StudyResult({str(self.file)!r}, status={self.status}, {len(self.runs)} groups)"


def _study_dir(output_directory: Optional[PathLike]) -> Path:
    return Path(output_directory) if output_directory is not None else Path(tempfile.mkdtemp(prefix="smasim_"))


def hysteresis(output_directory: Optional[PathLike] = None, plots: bool = False) -> StudyResult:
    """``smasim hysteresis``: the major loop (0 -> 4 V -> 0) and both minor-loop
    sequences with every kinetics law (paper Figs. 3-4). Writes
    ``output_directory/hysteresis.h5`` (a fresh temporary directory when
    None; PNGs when ``plots``). ``table``: per major-loop run the M->A and
    A->M start/end temperatures [degC] and the stroke [deg]."""
    d = _study_dir(output_directory)
    status, log = _core._hysteresis_study(str(d), plots)
    r = StudyResult(status, log, d / "hysteresis.h5")
    r.table = {p: {k: v for k, v in run_.metrics.items() if k in ("ma_start_T", "ma_end_T", "am_start_T", "am_end_T", "stroke")}
               for p, run_ in r.runs.items() if p.startswith("major_loop/")}
    return r


_TABLE1_METRICS = ("t_settle", "mean_error", "delta_error", "delta_error_dot", "chattering")


def paper(output_directory: Optional[PathLike] = None, plots: bool = False) -> StudyResult:
    """``smasim paper``: the hysteresis runs, the 80 deg step of all six
    controllers and Table 1. ``table`` is Table 1 as a dict: law ->
    {metric: value on the measured angle, ``true_<metric>``: on the true
    angle, ``paper_<metric>``: the paper's value (where it gives one)};
    metrics t_settle [s] (inf: not settled), mean_error [deg], delta_error
    [deg], delta_error_dot [deg/s], chattering [count]."""
    d = _study_dir(output_directory)
    status, log = _core._paper_study(str(d), plots)
    r = StudyResult(status, log, d / "paper.h5")
    import h5py
    with h5py.File(r.file, "r") as f:
        reference = tomllib.loads(_decode(f["inputs/paper_table1"][()]))
    table = {}
    for law in ("pid_zn", "tdc", "pid_tdc", "smcte", "smcte_bl", "relay"):
        m = r.runs[law].metrics
        row = {}
        for k in _TABLE1_METRICS:
            row[k] = float(m[k])
            row["true_" + k] = float(m["true_" + k])
            if k in reference.get(law, {}):
                row["paper_" + k] = float(reference[law][k])
        table[law] = row
    r.table = table
    return r


_SWEEP_FIELDS = ("rtol_or_h", "max_angle_error", "max_xi_error", "max_event_time_error", "same_events",
                 "completed", "steps", "evaluations", "jacobians", "wall_time")


def solvers(cases: Optional[Iterable[str]] = None, repeats: int = 1, output_directory: Optional[PathLike] = None,
            plots: bool = False, problems: bool = False) -> StudyResult:
    """``smasim solvers``: the work-precision study of every integrator
    against a tight IDA reference. ``cases``: labels to run (default all:
    ``solver_cases()``); ``repeats``: runs per point (wall time = median).
    ``table``: a structured array, one row per (case, solver, tolerance or
    step): rtol_or_h [- or s], max_angle_error [deg], max_xi_error [-],
    max_event_time_error [s], same_events, completed, steps, evaluations,
    jacobians, wall_time [s]. ``problems=True`` runs HIRES, ROBER, Van der
    Pol and the Robertson DAE instead (``table`` then None: see ``runs``)."""
    d = _study_dir(output_directory)
    status, log = _core._solver_study(str(d), plots, problems, int(repeats), list(cases or []))
    r = StudyResult(status, log, d / ("problems.h5" if problems else "solvers.h5"))
    if not problems:
        rows = []
        for p, run_ in r.runs.items():
            if p.count("/") != 2 or p.endswith("/reference") or "rtol_or_h" not in run_.channels:
                continue
            case, solver = p.rsplit("/", 1)
            cols = [run_.channels.get(k, np.full(len(run_.channels["rtol_or_h"]), np.nan)) for k in _SWEEP_FIELDS]
            for i in range(len(cols[0])):
                rows.append((case, solver) + tuple(float(c[i]) for c in cols))
        width = max([1] + [len(x[0]) for x in rows])
        dtype = [("case", f"U{width}"), ("solver", "U16")] + [(k, "f8") for k in _SWEEP_FIELDS]
        r.table = np.array(rows, dtype=dtype)
    return r


def solver_cases() -> list:
    """The work-precision study's case labels (``"major_loop/modified"``, ...)."""
    return list(_core._solver_study_cases())


def _data_paths(data: Union[PathLike, Iterable[PathLike]]) -> list:
    if isinstance(data, (str, os.PathLike)):
        return [os.fspath(data)]
    return [os.fspath(p) for p in data]


def compare(data: Union[PathLike, Iterable[PathLike]], parameters: Union[None, Parameters, Mapping, PathLike] = None,
            kinetics: str = "modified", stress: str = "nominal") -> dict:
    """``smasim compare``: each measured isobaric test (dataset descriptions
    or text files, data/measured/README.md) simulated as a material point.
    Returns test name -> Run with channels T [degC], strain_measured,
    strain_simulated, residual [-], ... and metrics rmse, max_error, nrmse
    [-], offset [-], data_/model_ A_s, A_f, M_s, M_f [degC], ...
    ``stress``: ``"nominal"`` or ``"measured"``."""
    p = _core_parameters(parameters) or _core._Parameters()
    return {r.path.split("/", 1)[1]: Run._from_core(r) for r in _core._compare(_data_paths(data), p, kinetics, stress)}


class FitResult:
    """``smasim fit``: ``parameters`` (Parameters, the start with the fitted
    values), ``values`` (structured array: name, units, initial, value,
    standard_error, at_bound; material parameters, then ``offset.<test>``),
    ``correlation`` (n x n), ``converged``, ``termination``, ``initial_cost``,
    ``final_cost``, ``cost_history``, ``sigma2``, ``iterations``,
    ``wall_time`` [s], ``tests`` (name -> Run at the optimum), ``log``."""

    def __init__(self, d: dict):
        vals = d.pop("values")
        width = max([1] + [len(v[0]) for v in vals])
        uwidth = max([1] + [len(v[1]) for v in vals])
        self.values = np.array([tuple(v) for v in vals], dtype=[
            ("name", f"U{width}"), ("units", f"U{uwidth}"), ("initial", "f8"), ("value", "f8"),
            ("standard_error", "f8"), ("at_bound", "?")])
        n = len(vals)
        self.correlation = np.array(d.pop("correlation"), dtype=float).reshape(n, n) if n else np.zeros((0, 0))
        self.parameters = Parameters(d.pop("parameters"))
        self.tests = {r.path.split("/", 1)[1]: Run._from_core(r) for r in d.pop("tests")}
        self.cost_history = np.array(d.pop("cost_history"))
        self.__dict__.update(d)

    def __getitem__(self, name: str) -> np.void:
        """The row of one fitted value: ``fit["A_s"]["value"]``."""
        i = np.flatnonzero(self.values["name"] == name)
        if not len(i):
            raise KeyError(name)
        return self.values[i[0]]

    def __repr__(self) -> str:
        return f"smasim.FitResult(converged={self.converged}, final_cost={self.final_cost:.6g}, {len(self.values)} values)"


def fit(data: Union[PathLike, Iterable[PathLike]], specification: PathLike,
        parameters: Union[None, Parameters, Mapping, PathLike] = None) -> FitResult:
    """``smasim fit``: identifies the parameters a fit specification names
    (data/fit/default.toml) jointly over every test of ``data`` (Ceres,
    bounded Levenberg-Marquardt) from ``parameters`` (default: MODEL.md 5),
    with standard errors. Returns a FitResult; writes nothing."""
    p = _core_parameters(parameters) or _core._Parameters()
    return FitResult(_core._fit(_data_paths(data), os.fspath(specification), p))


def synthetic_parameters() -> Parameters:
    """The known parameters data/measured/synthetic_isobaric was generated from."""
    return Parameters(_core._synthetic_parameters())
