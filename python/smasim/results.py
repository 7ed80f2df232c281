"""Runs and results as numpy arrays with units; reading smasim HDF5 files."""

from __future__ import annotations

import os
from typing import Any, Sequence, Union

import numpy as np

from . import _smasim as _core
from .scenario import Scenario

PathLike = Union[str, os.PathLike]


_EVENT_FIELDS = ("t", "indicator", "from", "to", "xi_before", "xi_after", "memory_after")


def _events_array(rows: Sequence[tuple]) -> np.ndarray:
    width = max([1] + [len(r[i]) for r in rows for i in (1, 2, 3)])
    dtype = np.dtype([("t", "f8"), ("indicator", f"U{width}"), ("from", f"U{width}"), ("to", f"U{width}"),
                      ("xi_before", "f8"), ("xi_after", "f8"), ("memory_after", "f8")])
    return np.array([tuple(r) for r in rows], dtype=dtype)


class Run:
    """One run (one HDF5 group): channels as numpy arrays, each with its unit.

    Channels (attributes, also ``run.channels[name]``; ``run.units[name]``):
    ``t`` [s], ``theta`` [rad], ``theta_deg`` [deg], ``omega`` [rad/s], ``T``
    [degC], ``sigma`` [MPa], ``xi`` [-], ``V`` [V], ``strain`` [-] (material
    point), ``process`` (0 none, 1 M->A, 2 A->M), ``memory`` [-], ``row_kind``
    (0 output, 1 before, 2 after an event); closed loops add the sample grid
    ``t_sample`` [s], ``theta_sample_deg``, ``measured``, ``reference`` [deg],
    ``u`` [degC], ``V_sample`` [V], ``T_sample`` [degC]; on a linear load
    ``x`` [m], ``x_dot`` [m/s], ``x_sample``, ``measured``, ``reference`` [m]
    in place of the angles (``run.units`` says which).

    ``events``: structured array (t [s], indicator, from, to, xi_before,
    xi_after, memory_after); ``stats``: integrator work (and wall_time [s]);
    ``metrics``: e.g. closed-loop t_settle [s], mean_error [deg]
    (``metrics_units``); ``completed``/``status``/``message``.
    """

    def __init__(self, path: str, channels: dict, units: dict, events: np.ndarray, stats: dict,
                 metrics: dict, metrics_units: dict, attributes: dict, completed: bool, message: str,
                 warnings: Sequence[str] = (), variant: str = "", log: str = ""):
        self.path, self.channels, self.units, self.events = path, channels, units, events
        self.stats, self.metrics, self.metrics_units, self.attributes = stats, metrics, metrics_units, attributes
        self.completed, self.message, self.warnings = completed, message, list(warnings)
        self.variant, self.log = variant, log

    @classmethod
    def _from_core(cls, r: _core._Run) -> "Run":
        channels = {n: r.channel(n) for n in r.channel_names}
        units = r.stats_units
        # Counts as int (their unit is "1"), times as float.
        stats = {k: int(v) if units.get(k) == "1" and float(v).is_integer() else v for k, v in r.stats.items()}
        return cls(r.path, channels, r.units, _events_array(r.events), stats, r.metrics, r.metrics_units,
                   r.attributes, r.completed, r.message or r.failure_message, r.warnings, r.variant, r.log)

    @property
    def status(self) -> str:
        """``"completed"`` or ``"failed"`` (then ``message`` says when and why)."""
        return "completed" if self.completed else "failed"

    def __getattr__(self, name: str) -> np.ndarray:
        channels = self.__dict__.get("channels", {})
        if name in channels:
            return channels[name]
        raise AttributeError(f"run {self.__dict__.get('path', '?')!r} has no channel or attribute {name!r} "
                             f"(channels: {', '.join(channels)})")

    def __dir__(self):
        return list(super().__dir__()) + list(self.channels)

    def __repr__(self) -> str:
        n = len(self.channels.get("t", ()))
        return f"smasim.Run({self.path!r}, {self.status}, {n} rows, {len(self.events)} events)"


class Result:
    """What ``smasim.run`` returns: one Run per kinetics variant of the
    scenario (``result["modified"]``, ``result.runs``), as the groups of the
    file ``smasim run`` writes. With a single variant, the run's channels and
    fields are also the result's (``result.t``, ``result.metrics``)."""

    def __init__(self, core: _core._RunFile, scenario: Scenario):
        self._core = core
        self.scenario = scenario
        self.runs = {}
        for r in core.runs:
            run_ = Run._from_core(r)
            self.runs[run_.variant] = run_

    @property
    def completed(self) -> bool:
        return all(r.completed for r in self.runs.values())

    @property
    def status(self) -> str:
        """``"completed"`` when every run completed, else ``"failed"``."""
        return "completed" if self.completed else "failed"

    def to_hdf5(self, path: PathLike) -> None:
        """Writes the file ``smasim run SCENARIO -o path`` writes (same groups,
        datasets, attributes and stored inputs; only ``created`` and
        ``stats/wall_time`` differ), atomically. An existing regular file is
        replaced; a path that is an input is refused (InputError)."""
        self._core.to_hdf5(os.fspath(path))

    def __getitem__(self, variant: str) -> Run:
        return self.runs[variant]

    def __iter__(self):
        return iter(self.runs.values())

    def __len__(self) -> int:
        return len(self.runs)

    def __getattr__(self, name: str):
        runs = self.__dict__.get("runs")
        if runs is None:
            raise AttributeError(name)
        if len(runs) == 1:
            return getattr(next(iter(runs.values())), name)
        raise AttributeError(f"this result has {len(runs)} runs ({', '.join(runs)}): "
                             f"pick one, e.g. result[{next(iter(runs))!r}].{name}")

    def __repr__(self) -> str:
        return f"smasim.Result({self.scenario.name!r}, {self.status}, runs={list(self.runs)})"


def _decode(v: Any) -> Any:
    if isinstance(v, bytes):
        return v.decode()
    if isinstance(v, np.ndarray) and v.shape == ():
        return _decode(v[()])
    if isinstance(v, np.generic):
        return v.item()
    return v


def load(path: PathLike) -> dict:
    """Reads any smasim output (``smasim run``, studies) with h5py: a dict from
    group path (``"major_loop/modified"``) to Run, plus the file attributes
    under the key ``"/"`` (a dict)."""
    import h5py
    out: dict = {}
    with h5py.File(os.fspath(path), "r") as f:
        out["/"] = {k: _decode(v) for k, v in f.attrs.items()}

        def visit(name: str, obj: Any) -> None:
            if not isinstance(obj, h5py.Group) or name.startswith("inputs") or name.split("/")[-1] in ("stats", "metrics"):
                return
            datasets = {k: v for k, v in obj.items() if isinstance(v, h5py.Dataset) and k != "events"}
            if not datasets and "stats" not in obj and "metrics" not in obj:
                return
            channels = {k: v[()] for k, v in datasets.items()}
            units = {k: _decode(v.attrs.get("units", "")) for k, v in datasets.items()}
            events = np.zeros(0, dtype=[(n, "f8") for n in _EVENT_FIELDS])
            if "events" in obj:
                raw = obj["events"][()]
                rows = [tuple(_decode(x) for x in r) for r in raw]
                events = _events_array(rows) if rows else events
            stats = {}
            if "stats" in obj:
                for k, v in obj["stats"].items():
                    x = _decode(v[()])
                    unit = _decode(v.attrs.get("units", ""))
                    stats[k] = int(x) if unit == "1" and float(x).is_integer() else x
            metrics, metrics_units = {}, {}
            if "metrics" in obj:
                for k, v in obj["metrics"].attrs.items():
                    metrics[k] = _decode(v)
                for k, v in obj["metrics"].items():
                    metrics[k] = _decode(v[()])
                    metrics_units[k] = _decode(v.attrs.get("units", ""))
            attributes = {k: _decode(v) for k, v in obj.attrs.items()}
            status = attributes.get("status", "complete")
            completed = status in ("complete", "completed") and attributes.get("completed", 1) not in (0, "0")
            out[name] = Run(name, channels, units, events, stats, metrics, metrics_units, attributes,
                            completed, str(attributes.get("failure_message", "")))
        f.visititems(visit)
    return out
