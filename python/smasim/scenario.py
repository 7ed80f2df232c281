"""smasim.Scenario: one simulation set-up (data/scenarios/README.md)."""

from __future__ import annotations

import os
import re
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _smasim as _core
from ._toml import _toml_table, _toml_value
from .parameters import Parameters

PathLike = Union[str, os.PathLike]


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
                         "noise_std": deg, "seed": int}}``; on a linear load
                         the same in metres: ``"reference_m"``, gains
                         ``"b_hat_m"`` [m/s^2 per degC] and ``"phi_m"`` [m/s],
                         sensor ``"resolution_m"``, ``"noise_std_m"``
                         (data/scenarios/README.md)
        kind             ``"actuator"`` (default) or ``"material_point"``
        variants         kinetics laws: ``"modified"``, ``"original"``, ``"tanaka"``,
                         ``"tanaka_original"``, ``"brinson"``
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
                text = _toml_table({"tdc": {k: g[k] for k in ("b_hat", "b_hat_m", "zeta", "omega_n") if k in g},
                                    "smcte": {k: g[k] for k in ("phi", "phi_m") if k in g}})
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
