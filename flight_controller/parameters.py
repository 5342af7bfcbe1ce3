"""The flight controller's parameters as ground stations see them (served by
mavlink_io.parameters).

Every mode's gains (their MAVLink names come with their fields, see attitude.gain), the control
rate, the limits on the reference a station may set, and the ground-station timeout are named
REAL32 parameters. A PARAM_SET is checked against the parameter's range (and, for gains, the
controller's own consistency check) and refused by answering with the unchanged value. The
table can be saved to and loaded from a JSON file (MAV_CMD_PREFLIGHT_STORAGE).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .autopilot import CONTROL_RATE_RANGE_HZ
from .modes import GAIN_FIELDS, GAIN_PARAMETERS

REFERENCE_LIMITS_DEG = {"beta": (0.0, 15.0), "xi": (-10.0, 10.0), "chi": (-30.0, 30.0)}
#: name -> (range, what it is). REF_*: the references SET_ATTITUDE_TARGET may ask for, deg.
OTHER_PARAMS = {
    "CTRL_RATE_HZ": (CONTROL_RATE_RANGE_HZ, "control loop rate, Hz"),
    "GCS_TIMEOUT_S": ((0.5, 3600.0), "ground station silent this long = lost, s"),
    **{f"REF_{axis.upper()}_{end}": ((-90.0, 90.0), f"{end.lower()} {axis}_r accepted, deg")
       for axis in REFERENCE_LIMITS_DEG for end in ("MIN", "MAX")},
}
LIMITS = {**{name: (GAIN_FIELDS[f].metadata["min"], GAIN_FIELDS[f].metadata["max"])
             for name, (_, f) in GAIN_PARAMETERS.items()},
          **{name: bounds for name, (bounds, _) in OTHER_PARAMS.items()}}


class ParameterTable:
    """Reads and writes the flight controller's settings by MAVLink name; holds no state.
    fc: anything with `autopilot` (autopilot.Autopilot) and `face` (gcs_timeout_s,
    reference_limits_deg)."""

    def __init__(self, fc):
        self.fc = fc

    @property
    def names(self) -> list[str]:
        return [*GAIN_PARAMETERS, *OTHER_PARAMS]

    def get(self, name: str) -> float:
        fc = self.fc
        if name in GAIN_PARAMETERS:
            return fc.autopilot.gain(GAIN_PARAMETERS[name][1])
        if name == "CTRL_RATE_HZ":
            return float(fc.autopilot.rate_hz)
        if name == "GCS_TIMEOUT_S":
            return float(fc.face.gcs_timeout_s)
        axis, end = name[4:].lower().split("_")
        return float(fc.face.reference_limits_deg[axis][0 if end == "min" else 1])

    def set(self, name: str, value: float) -> bool:
        """Applies value if it is allowed; returns whether it was."""
        if name not in LIMITS or not math.isfinite(value):
            return False
        low, high = LIMITS[name]
        if not low <= value <= high:
            return False
        fc = self.fc
        if name in GAIN_PARAMETERS:
            return fc.autopilot.set_gain(GAIN_PARAMETERS[name][1], float(value))
        if name == "CTRL_RATE_HZ":
            return fc.autopilot.set_rate(float(value))
        if name == "GCS_TIMEOUT_S":
            fc.face.gcs_timeout_s = float(value)
            return True
        axis, end = name[4:].lower().split("_")
        low_now, high_now = fc.face.reference_limits_deg[axis]
        bounds = (value, high_now) if end == "min" else (low_now, value)
        if not bounds[0] < bounds[1]:
            return False
        fc.face.reference_limits_deg[axis] = bounds
        return True

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps({n: self.get(n) for n in self.names}, indent=1) + "\n")

    def load(self, path: str | Path) -> list[str]:
        """Applies a saved table; returns the names it refused."""
        data = json.loads(Path(path).read_text())
        return [name for name, value in data.items() if not self.set(name, float(value))]
