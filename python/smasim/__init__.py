"""smasim: simulate shape-memory-alloy (SMA) wire actuators from Python.

The package drives the same C++ library as the ``smasim`` command line (not
the command line itself): a run from Python computes, bit for bit, the
numbers ``smasim run`` writes, and ``Result.to_hdf5`` writes the same file.

Units follow MODEL.md section 0: s, V, degC, MPa; angles in rad (``theta``)
or deg (``theta_deg``, closed-loop sample channels). Every array carries its
unit in ``Run.units``.

    import smasim
    result = smasim.run("data/scenarios/major_loop.toml")
    loop = result["modified"]          # one kinetics variant
    loop.T, loop.theta_deg, loop.xi    # numpy arrays [degC], [deg], [-]
    loop.events                        # numpy structured array

Bad input raises ``smasim.InputError`` (a ``ValueError``) with the command
line's message: the file (or ``<dict>``, ``<python>``), the key, what is
allowed and what was found.

The simulator runs with the GIL released, so runs in a
``concurrent.futures.ThreadPoolExecutor`` use several cores.
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import tomllib
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _smasim as _core
from ._smasim import InputError, MaterialParameters, RigParameters, WireParameters

__all__ = [
    "InputError", "Parameters", "MaterialParameters", "WireParameters", "RigParameters",
    "Scenario", "Run", "Result", "run", "load", "pwm", "version",
    "hysteresis", "paper", "solvers", "compare", "fit", "StudyResult", "FitResult",
]

PathLike = Union[str, os.PathLike]


def version() -> str:
    """smasim's version and git revision, as ``smasim --version`` prints it."""
    return _core.version()


# --------------------------------------------------------------------------
# TOML text from Python values (the C++ parsers check it, so every message is
# the command line's).

def _toml_value(v: Any, key: str) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)  # shortest round-trip form: the C++ side reads the same double
    if isinstance(v, (str, os.PathLike)):
        s = os.fspath(v)
        return '"' + s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple, np.ndarray)):
        items = [_toml_value(x, key) for x in (v.tolist() if isinstance(v, np.ndarray) else v)]
        # Several entries per line: the TOML reader refuses lines over 16 KiB.
        lines = [", ".join(items[i:i + 8]) for i in range(0, len(items), 8)]
        return "[\n  " + ",\n  ".join(lines) + "\n]" if len(items) > 8 else "[" + ", ".join(items) + "]"
    raise TypeError(f"{key}: cannot be written as a TOML value: {type(v).__name__}")


def _toml_table(table: Mapping[str, Any], prefix: str = "") -> str:
    """Scalars first, then sub-tables as [prefix.key] sections."""
    scalars, tables = [], []
    for k, v in table.items():
        if isinstance(v, Mapping):
            tables.append((k, v))
        elif v is not None:
            scalars.append(f"{k} = {_toml_value(v, prefix + k)}")
    out = "\n".join(scalars) + ("\n" if scalars else "")
    for k, v in tables:
        name = prefix + k
        out += f"\n[{name}]\n" + _toml_table(v, name + ".")
    return out


def _nest(d: Mapping[str, Any]) -> dict:
    """{'material.E': 1} and {'material': {'E': 1}} alike become nested dicts."""
    out: dict = {}
    for k, v in d.items():
        parts = str(k).split(".")
        node = out
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise InputError(f"<dict>: {k}: {p} is both a value and a table")
        if isinstance(v, Mapping):
            node.setdefault(parts[-1], {}).update(_nest(v))
        else:
            node[parts[-1]] = v
    return out


# --------------------------------------------------------------------------
# Parameters

class Parameters:
    """Plant parameters (MODEL.md section 5), grouped as in a parameter file:

    ``material``  E [MPa], eps_L [-], Theta [MPa/degC], M_f, M_s, A_s, A_f
                  [degC], C_M, C_A [MPa/degC]
    ``wire``      diameter [m], length [m], density [kg/m^3], c_p
                  [J/(kg K)], r_e [Ohm/m], h [W/(m^2 K)], H [J/kg]
    ``rig``       R [m], K [N/m], sigma_0 [MPa], J [kg m^2], rho
                  [N m s/rad], T_amb [degC], V_max [V]

    Attributes can be read and set (``p.material.A_s = 40.0``); a set is
    checked when the parameters are used (``validate()``, ``smasim.run``),
    with the command line's constraints and messages.
    """

    def __init__(self, _p: Optional[_core._Parameters] = None):
        self._p = _p if _p is not None else _core._Parameters()

    @classmethod
    def default(cls) -> "Parameters":
        """The built-in set, MODEL.md section 5 (= data/params/default.toml)."""
        return cls()

    @classmethod
    def from_toml(cls, path: PathLike) -> "Parameters":
        """Reads and checks a parameter file (layout: io/parameter_file.h).
        Raises InputError naming the file and every bad key."""
        return cls(_core._load_parameters(os.fspath(path)))

    @classmethod
    def from_toml_text(cls, text: str, source: str = "<text>") -> "Parameters":
        """As from_toml, from the file's text; ``source`` names it in messages."""
        return cls(_core._parse_parameters(text, source))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Parameters":
        """From ``{"material": {"A_s": 40.0}, "rig": {"K": 60.0}}`` (or dotted
        keys ``{"material.A_s": 40.0}``); keys not given keep their default.
        Raises InputError (source ``<dict>``) for unknown keys or bad values."""
        return cls.from_toml_text(_toml_table(_nest(d)), "<dict>")

    def to_dict(self) -> dict:
        """Every parameter as ``{"material": {...}, "wire": {...}, "rig": {...}}``."""
        return {k: v for k, v in tomllib.loads(self.to_toml()).items() if isinstance(v, dict)}

    def to_toml(self, name: str = "", description: str = "") -> str:
        """A parameter file every smasim command reads back bit for bit."""
        return self._p.to_toml(name, description)

    def validate(self) -> "Parameters":
        """Raises InputError (source ``smasim.Parameters``) listing every
        violated constraint; returns self when valid."""
        self._p.validate()
        return self

    def copy(self) -> "Parameters":
        return Parameters(self._p.copy())

    @property
    def material(self) -> MaterialParameters:
        """Liang-Rogers material constants (MODEL.md 1.2, 1.4)."""
        return self._p.material

    @property
    def wire(self) -> WireParameters:
        """Wire geometry, electrical and thermal data (MODEL.md 1.3)."""
        return self._p.wire

    @property
    def rig(self) -> RigParameters:
        """Pulley, spring, inertia, damping, ambient temperature, V_max (MODEL.md 1.1, 2)."""
        return self._p.rig

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Parameters) and self._p == other._p

    def __repr__(self) -> str:
        return "smasim.Parameters(" + repr(self.to_dict()) + ")"


def _core_parameters(p: Union[None, Parameters, Mapping, PathLike]) -> Optional[_core._Parameters]:
    if p is None:
        return None
    if isinstance(p, Parameters):
        return p._p
    if isinstance(p, Mapping):
        return Parameters.from_dict(p)._p
    return Parameters.from_toml(p)._p


# --------------------------------------------------------------------------
# Scenarios

def pwm(period_s: float, duty: float, high: float, t_end_s: float, low: float = 0.0,
        start_s: float = 0.0) -> dict:
    """A pulse-width-modulated profile for ``Scenario.build`` (``voltage=``,
    ``temperature=``): ``high`` for ``duty * period_s`` of every period from
    ``start_s``, ``low`` otherwise, until ``t_end_s`` [s]; held piecewise
    constant (``interpolation = "constant"``)."""
    if not (period_s > 0 and 0 < duty < 1):
        raise ValueError(f"pwm: need period_s > 0 and 0 < duty < 1, got {period_s}, {duty}")
    times, values = [], []
    if start_s > 0:
        times.append(0.0)
        values.append(low)
    k = 0
    while start_s + k * period_s < t_end_s:
        t0 = start_s + k * period_s
        times += [t0, t0 + duty * period_s]
        values += [high, low]
        k += 1
    return {"times": np.array(times), "values": np.array(values), "interpolation": "constant"}


def _profile(p: Any, name: str) -> Optional[dict]:
    if p is None:
        return None
    if isinstance(p, Mapping):
        return dict(p)
    if isinstance(p, (int, float, np.integer, np.floating)):
        return {"times": [0.0], "values": [float(p)]}
    if isinstance(p, tuple) and len(p) in (2, 3):
        d = {"times": np.asarray(p[0], dtype=float), "values": np.asarray(p[1], dtype=float)}
        if len(p) == 3:
            d["interpolation"] = p[2]
        return d
    raise TypeError(f"{name}: give a number (constant), (times, values[, interpolation]) "
                    f"or a dict with times, values, interpolation; got {type(p).__name__}")


class Scenario:
    """One simulation set-up: plant, kinetics variants, input (voltage,
    prescribed temperature and stress, or a closed loop), solver and output
    settings. The keys, units and ranges are data/scenarios/README.md's.

    Build one from a file (``Scenario.from_toml``), from TOML text, or in
    Python (``Scenario.build``). Either way the scenario is checked as the
    command line checks it, and its TOML text is what outputs store
    (``Result.to_hdf5`` writes a file ``smasim rerun`` accepts).
    """

    def __init__(self, _s: _core._Scenario, base_directory: str, files: Mapping[str, str]):
        self._s = _s
        self._base = base_directory  # where relative paths in its text resolve
        self._files = dict(files)    # texts read instead of files (virtual parameter and gain files)

    @classmethod
    def from_toml(cls, path: PathLike) -> "Scenario":
        """Reads and checks a scenario file (relative parameter and gain paths
        from the file's folder). Raises InputError listing every problem."""
        return cls(_core._load_scenario(os.fspath(path)), os.path.dirname(os.path.abspath(path)), {})

    @classmethod
    def from_toml_text(cls, text: str, source: str = "<python>",
                       base_directory: PathLike = ".", files: Optional[Mapping[str, str]] = None) -> "Scenario":
        """From a scenario's text; relative paths are taken from
        ``base_directory``; ``files`` maps resolved paths to texts read
        instead of the files on disk."""
        base = os.path.abspath(base_directory)
        return cls(_core._parse_scenario(text, source, base, dict(files or {})), base, files or {})

    def with_parameters(self, parameters: Union[Parameters, Mapping, PathLike]) -> "Scenario":
        """The same scenario on other plant parameters: its text with the
        top-level ``parameters`` key replaced, read and checked again (so a
        voltage above the new V_max, or an [initial] xi the new bands
        contradict, is refused as from a file), and stored so that an
        output reruns."""
        p = parameters if isinstance(parameters, Parameters) else (
            Parameters.from_dict(parameters) if isinstance(parameters, Mapping) else Parameters.from_toml(parameters))
        p.validate()
        virtual = os.path.join(self._base, f"{self.name}.python_parameters.toml")
        files = dict(self._files)
        files[virtual] = p.to_toml(self.name, "smasim.Parameters from Python")
        c = self.controller
        if c and c["gains_text"]:
            files.setdefault(c["gains_source"], c["gains_text"])  # the gains it was read with
        lines, top = [], True
        for line in self.text.splitlines(keepends=True):
            stripped = line.lstrip()
            top = top and not stripped.startswith("[")
            if top and re.match(r"parameters\s*=", stripped):
                line = "# replaced by smasim: " + line
            lines.append(line)
        text = f"parameters = {_toml_value(virtual, 'parameters')}  # set from Python\n" + "".join(lines)
        return Scenario(_core._parse_scenario(text, self.source, self._base, files), self._base, files)

    @classmethod
    def build(cls, name: str, t_end: float, *,
              voltage: Any = None, temperature: Any = None, stress: Any = None,
              controller: Optional[Mapping[str, Any]] = None,
              kind: Optional[str] = None,
              variants: Sequence[str] = ("modified",),
              parameters: Union[None, str, Parameters, Mapping] = None,
              output_interval: Optional[float] = None,
              solver: Union[None, str, Mapping[str, Any]] = None,
              events: Optional[Mapping[str, Any]] = None,
              initial: Optional[Mapping[str, Any]] = None,
              description: str = "") -> "Scenario":
        """A scenario built in Python.

        name             HDF5 group name (letters, digits, ``_``)
        t_end            end time [s]
        voltage          open-loop supply voltage [V]: a number (constant),
                         ``(times [s], values[, "linear"|"constant"])`` with numpy
                         arrays, a dict ``{times, values, interpolation}``, or
                         ``smasim.pwm(...)``
        temperature      prescribed wire temperature [degC], same forms
        stress           prescribed stress [MPa] (``kind="material_point"``)
        controller       closed loop: ``{"law": "tdc"|"smcte"|"smcte_bl"|"relay"|
                         "pid_zn"|"pid_tdc", "reference": deg, "period": s,
                         "gains": "default" | path | {"b_hat": deg/s^2 per degC,
                         "zeta": -, "omega_n": rad/s, "phi": deg/s},
                         "pid_form", "anti_windup", "sensor": {"resolution": deg,
                         "noise_std": deg, "seed": int}}``
        kind             ``"actuator"`` (default) or ``"material_point"``
        variants         kinetics laws: ``"modified"``, ``"original"``, ``"tanaka"``,
                         ``"tanaka_original"``
        parameters       ``"default"``, a parameter-file path, a Parameters or a dict
        output_interval  spacing of the output rows [s] (open loop)
        solver           a name (``"ida"``, ``"cvode"``, ``"arkode"``, ``"dopri5"``,
                         ``"rk4"``, ``"rosenbrock4"``) or ``{"name", "method", "rtol",
                         "atol", "max_steps", "max_step" [s], "step" [s],
                         "max_evaluations", "double_crossings"}``
        events           ``{"max_events_in_window", "window" [s]}``
        initial          ``{"phase": "from_cold"|"from_hot"}`` or ``{"xi", "history"}``
        """
        base = os.getcwd()
        files: dict = {}
        top: dict = {"name": name, "description": description or None, "kind": kind,
                     "variants": list(variants), "t_end": float(t_end)}
        if parameters is not None and not (isinstance(parameters, str) and parameters == "default"):
            if isinstance(parameters, (Parameters, Mapping)):
                # A virtual parameter file: its text is read from `files` now
                # and stored with every output (so rerun can use it).
                p = parameters if isinstance(parameters, Parameters) else Parameters.from_dict(parameters)
                # Absolute, so that `smasim rerun` resolves it to the stored copy.
                virtual = os.path.join(base, f"{name}.python_parameters.toml")
                files[virtual] = p.to_toml(name, "smasim.Parameters from Python")
                top["parameters"] = virtual
            else:
                top["parameters"] = os.fspath(parameters)
        for key, prof in (("voltage", voltage), ("temperature", temperature), ("stress", stress)):
            t = _profile(prof, key)
            if t is not None:
                top[key] = t
        if controller is not None:
            c = dict(controller)
            gains = c.get("gains")
            if isinstance(gains, Mapping):
                g = dict(gains)
                text = _toml_table({"tdc": {k: g[k] for k in ("b_hat", "zeta", "omega_n") if k in g},
                                    "smcte": {k: g[k] for k in ("phi",) if k in g}})
                virtual = os.path.join(base, f"{name}.python_gains.toml")
                files[virtual] = text
                c["gains"] = virtual
            top["controller"] = c
        if output_interval is not None:
            top["output"] = {"interval": float(output_interval)}
        if solver is not None:
            top["solver"] = {"name": solver} if isinstance(solver, str) else dict(solver)
        if events is not None:
            top["events"] = dict(events)
        if initial is not None:
            top["initial"] = dict(initial)
        text = "# built by the smasim Python package\n" + _toml_table(top)
        return cls.from_toml_text(text, "<python>", base, files)

    name = property(lambda self: self._s.name, doc="HDF5 group name")
    description = property(lambda self: self._s.description)
    source = property(lambda self: self._s.source, doc="the file it was read from, or <python>")
    text = property(lambda self: self._s.text, doc="the scenario's TOML text (stored in every output)")
    kind = property(lambda self: self._s.kind, doc='"actuator" or "material_point"')
    variants = property(lambda self: list(self._s.variants), doc="kinetics laws, one run each")
    t_end = property(lambda self: self._s.t_end, doc="end time [s]")
    output_interval = property(lambda self: self._s.output_interval, doc="output row spacing [s]")
    solver = property(lambda self: self._s.solver, doc="integrator name, method, rtol, atol, ...")
    controller = property(lambda self: self._s.controller, doc="closed-loop law, reference [deg], period [s], gains; None if open loop")

    @property
    def parameters(self) -> Parameters:
        """The plant parameters the scenario resolved (a copy)."""
        return Parameters(self._s.parameters.copy())

    def __repr__(self) -> str:
        return f"smasim.Scenario({self.name!r}, kind={self.kind!r}, variants={self.variants}, source={self.source!r})"


# --------------------------------------------------------------------------
# Results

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
    ``u`` [degC], ``V_sample`` [V], ``T_sample`` [degC].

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


Controller = Callable[[float, float, float], float]


def run(scenario: Union[Scenario, PathLike], parameters: Union[None, Parameters, Mapping, PathLike] = None,
        *, controller: Optional[Controller] = None) -> Result:
    """Simulates a scenario with each of its kinetics variants.

    scenario    a Scenario, or the path of a scenario file (TOML,
                data/scenarios/README.md)
    parameters  plant parameters replacing the scenario's: a Parameters, a
                dict (``Parameters.from_dict``) or a parameter-file path;
                the scenario is checked again with them
                (``Scenario.with_parameters``); None keeps the scenario's
    controller  closed-loop scenarios only: a Python law replacing the
                scenario's ``law``, called once per sample as
                ``u = controller(measured_deg, t_s, previous_u)`` with the
                measured angle x_k [deg] (sensor-quantized), the sample time
                t_k = k L [s] and the previous clamped command u_{k-1}
                [degC]; it returns the temperature increment u_k [degC]
                (T_cmd = T_amb + u), which the loop clamps to [0, T_max -
                T_amb] and hands to the inner temperature loop, exactly as
                for the built-in laws. If it has a ``reset()`` method, that
                is called before each run. An exception it raises ends the
                run and is raised here.

    Returns a Result (one Run per variant: numpy arrays with units, events,
    stats, metrics, status). A run that fails (solver failure, divergence,
    too much work) is returned with ``status == "failed"`` and its message,
    as the command line keeps it in its file; bad input raises InputError.
    The GIL is released while the simulator runs.
    """
    s = scenario if isinstance(scenario, Scenario) else Scenario.from_toml(scenario)
    if parameters is not None:
        s = s.with_parameters(parameters)
    return Result(_core._run(s._s, controller), s)


# --------------------------------------------------------------------------
# Reading smasim HDF5 files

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


# --------------------------------------------------------------------------
# Studies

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
