"""Writing the TOML files the ground-station tools hand to the SITL (a parameter file, a fault
file): tables of numbers and strings, and arrays of such tables. Floats are written with repr,
so they read back bit for bit."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string
    raise TypeError(f"cannot write {value!r} ({type(value).__name__}) as TOML")


def _pairs(table: Mapping[str, Any]) -> list[str]:
    return [f"{key} = {_value(value)}" for key, value in table.items()]


def toml_text(data: Mapping[str, Any]) -> str:
    """data: top-level keys mapping to scalars, tables (dicts) or arrays of tables (lists)."""
    lines = _pairs({k: v for k, v in data.items() if not isinstance(v, (dict, list))})
    for key, value in data.items():
        if isinstance(value, dict):
            lines += ["", f"[{key}]", *_pairs(value)]
        elif isinstance(value, list):
            for table in value:
                lines += ["", f"[[{key}]]", *_pairs(table)]
    return "\n".join(lines).lstrip("\n") + "\n"
