"""The flight controller's parameters as ground stations see them (the parameter protocol).

Every gain and limit of the attitude controller is a named REAL32 parameter; a PARAM_SET is
checked against the field's range (and the controller's own consistency check) and refused by
answering with the unchanged value. The table can be saved to and loaded from a JSON file.
"""

from __future__ import annotations

import json
import math
from dataclasses import fields, replace
from pathlib import Path

from sitl.model.params import ParameterError

from .attitude import AttitudeGains

GAIN_PARAMS = {  # MAVLink name (<= 16 characters) -> AttitudeGains field
    "KP_BETA": "kp_beta", "KI_BETA": "ki_beta", "KP_XI": "kp_xi", "KI_XI": "ki_xi",
    "KP_CHI": "kp_chi", "KI_CHI": "ki_chi", "U_MIN_NM": "u_min_nm", "U_MAX_NM": "u_max_nm",
}
_META = {f.name: f.metadata for f in fields(AttitudeGains)}
LIMITS = {name: (_META[field_name]["min"], _META[field_name]["max"])
          for name, field_name in GAIN_PARAMS.items()}


class ParameterTable:
    """Reads and writes the controller's gains by MAVLink name; holds no other state."""

    def __init__(self, fc):
        self.fc = fc

    @property
    def names(self) -> list[str]:
        return list(GAIN_PARAMS)

    def get(self, name: str) -> float:
        return float(getattr(self.fc.gains, GAIN_PARAMS[name]))

    def set(self, name: str, value: float) -> bool:
        """Applies value if it is allowed; returns whether it was."""
        if name not in GAIN_PARAMS or not math.isfinite(value):
            return False
        low, high = LIMITS[name]
        if not low <= value <= high:
            return False
        try:
            self.fc.gains = replace(self.fc.gains, **{GAIN_PARAMS[name]: float(value)})
        except ParameterError:  # e.g. u_min above u_max
            return False
        return True

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps({n: self.get(n) for n in self.names}, indent=1) + "\n")

    def load(self, path: str | Path) -> list[str]:
        """Applies a saved table; returns the names it refused."""
        data = json.loads(Path(path).read_text())
        return [name for name, value in data.items() if not self.set(name, float(value))]
