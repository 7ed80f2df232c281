"""smasim.Parameters: plant parameters (MODEL.md section 5)."""

from __future__ import annotations

import os
import tomllib
from typing import Any, Mapping, Optional, Union

from . import _smasim as _core
from ._smasim import MaterialParameters, RigParameters, WireParameters
from ._toml import _nest, _toml_table

PathLike = Union[str, os.PathLike]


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
        """Reads and checks a parameter file (layout: simulation/parameter_file.h).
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
