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

import os
from typing import Callable, Mapping, Optional, Union

from . import _smasim as _core
from ._smasim import InputError, MaterialParameters, RigParameters, WireParameters
from .parameters import Parameters
from .results import Result, Run, load
from .scenario import Scenario, pwm
from .studies import FitResult, StudyResult, compare, fit, hysteresis, paper, solver_cases, solvers, synthetic_parameters

__all__ = [
    "InputError", "Parameters", "MaterialParameters", "WireParameters", "RigParameters",
    "Scenario", "Run", "Result", "run", "load", "pwm", "version",
    "hysteresis", "paper", "solvers", "solver_cases", "compare", "fit", "StudyResult", "FitResult",
    "synthetic_parameters",
]

PathLike = Union[str, os.PathLike]


def version() -> str:
    """smasim's version and git revision, as ``smasim --version`` prints it."""
    return _core.version()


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
                ``u = controller(measured, t_s, previous_u)`` with the
                measured output x_k (sensor-quantized; the angle [deg] on
                the rotary load, the displacement [m] on a linear one:
                ``Scenario.controller["output_unit"]``), the sample time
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
