"""TOML text from Python values: what Python builds goes through the C++
parsers as text, so every check and message is the command line's."""

from __future__ import annotations

import math
import os
from typing import Any, Mapping

import numpy as np

from ._smasim import InputError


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
