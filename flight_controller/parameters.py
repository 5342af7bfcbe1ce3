"""The flight controller's parameters as ground stations see them (served by
mavlink_io.parameters).

Every mode's gains (their MAVLink names come with their fields, see attitude.gain), the control
rate, the limits on the reference a station may set, and the ground-station timeout are named
REAL32 parameters. A PARAM_SET is checked against the parameter's range (and, for gains, the
controller's own consistency check) and refused by answering with the unchanged value. The
SITL's SIM_* parameters follow them in the list once the SITL has told them (sim_relay.py).

The parameter file (--param-file, saved on MAV_CMD_PREFLIGHT_STORAGE) is TOML, one `NAME =
value` a line, like every other file of the project; a file named *.json is JSON (the older
format, still read and written). Loading refuses the whole file, with one line naming the
parameter and its range, on an unknown name, a value out of range or a set the controller
refuses (U_MIN_NM not below U_MAX_NM): a flight controller never flies half its settings.
"""

from __future__ import annotations

import json
import math
import tomllib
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
    "SYS_FAILURE_EN": ((0.0, 1.0), "1: MAV_CMD_INJECT_FAILURE is carried out, 0: denied "
                                   "(PX4's name)"),
}
LIMITS = {**{name: (GAIN_FIELDS[f].metadata["min"], GAIN_FIELDS[f].metadata["max"])
             for name, (_, f) in GAIN_PARAMETERS.items()},
          **{name: bounds for name, (bounds, _) in OTHER_PARAMS.items()}}


class ParameterFileError(ValueError):
    """A parameter file cannot be used; the message is one line naming what and why."""


def _parse(path: Path, text: str) -> dict:
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ParameterFileError(f"{path}: not valid JSON ({err})") from None
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ParameterFileError(f"{path}: not valid TOML ({err}); write one NAME = value "
                                     f"a line") from None
    if not isinstance(data, dict):
        raise ParameterFileError(f"{path}: expected NAME = value pairs")
    return data


def read_parameter_file(path: str | Path) -> dict[str, float]:
    """{NAME: value} from a TOML (or *.json) parameter file, each name known and each value in
    its range; raises ParameterFileError."""
    path = Path(path)
    if path.is_dir():
        raise ParameterFileError(f"{path}: is a directory, not a parameter file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterFileError(f"{path}: cannot be read ({err})") from None
    values = {}
    for name, value in _parse(path, text).items():
        if name not in LIMITS:
            raise ParameterFileError(f"{path}: unknown parameter {name!r}; known: "
                                     f"{', '.join(LIMITS)}")
        low, high = LIMITS[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterFileError(f"{path}: {name} = {value!r}: expected a number in "
                                     f"[{low:g}, {high:g}]")
        if not (math.isfinite(value) and low <= value <= high):
            raise ParameterFileError(f"{path}: {name} = {value!r} is out of range "
                                     f"[{low:g}, {high:g}]")
        values[name] = float(value)
    return values


class ParameterTable:
    """Reads and writes the flight controller's settings by MAVLink name; holds no state.
    fc: anything with `autopilot` (autopilot.Autopilot) and `face` (gcs_timeout_s,
    reference_limits_deg, and `relay`, a sim_relay.SimRelay or None)."""

    def __init__(self, fc):
        self.fc = fc

    @property
    def own_names(self) -> list[str]:
        return [*GAIN_PARAMETERS, *OTHER_PARAMS]

    @property
    def relayed_names(self) -> list[str]:
        """The SITL's, listed after the own ones (NaN until the SITL has told them)."""
        relay = getattr(self.fc.face, "relay", None)
        return relay.names if relay is not None else []

    @property
    def names(self) -> list[str]:
        return [*self.own_names, *self.relayed_names]

    def get(self, name: str) -> float:
        fc = self.fc
        if name in self.relayed_names:
            return fc.face.relay.values[name]
        if name in GAIN_PARAMETERS:
            return fc.autopilot.gain(GAIN_PARAMETERS[name][1])
        if name == "CTRL_RATE_HZ":
            return float(fc.autopilot.rate_hz)
        if name == "GCS_TIMEOUT_S":
            return float(fc.face.gcs_timeout_s)
        if name == "SYS_FAILURE_EN":
            return 1.0 if fc.face.failure_injection_enabled else 0.0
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
        if name == "SYS_FAILURE_EN":
            if value not in (0.0, 1.0):
                return False
            fc.face.failure_injection_enabled = value == 1.0
            return True
        axis, end = name[4:].lower().split("_")
        low_now, high_now = fc.face.reference_limits_deg[axis]
        bounds = (value, high_now) if end == "min" else (low_now, value)
        if not bounds[0] < bounds[1]:
            return False
        fc.face.reference_limits_deg[axis] = bounds
        return True

    def save(self, path: str | Path) -> None:
        """The flight controller's own parameters (not the SITL's) as TOML, or JSON for a
        *.json path."""
        path = Path(path)
        values = {n: self.get(n) for n in self.own_names}
        if path.suffix.lower() == ".json":
            text = json.dumps(values, indent=1) + "\n"
        else:
            text = "".join(f"{name} = {value!r}\n" for name, value in values.items())
        path.write_text(text)

    def apply(self, values: dict[str, float], where: str = "parameters") -> None:
        """Applies every value or raises ParameterFileError naming the one refused. Values
        that depend on each other (U_MIN_NM below U_MAX_NM) may come in any order."""
        todo = dict(values)
        while todo:
            done = [name for name, value in todo.items() if self.set(name, value)]
            if not done:
                name, value = next(iter(todo.items()))
                raise ParameterFileError(f"{where}: {name} = {value:g} refused: "
                                         f"{_why_refused(name)}")
            for name in done:
                del todo[name]

    def load(self, path: str | Path) -> None:
        """Reads and applies a parameter file (raises ParameterFileError)."""
        self.apply(read_parameter_file(path), str(path))


def _why_refused(name: str) -> str:
    if name in ("U_MIN_NM", "U_MAX_NM"):
        return "U_MIN_NM must stay below U_MAX_NM"
    for low, high in (("ALT_BETA_MIN", "ALT_BETA_MAX"), ("ALT_Z_MIN", "ALT_Z_MAX")):
        if name in (low, high):
            return f"{low} must stay below {high}"
    if name.startswith("REF_"):
        return f"REF_{name[4:-4]}_MIN must stay below REF_{name[4:-4]}_MAX"
    return "the controller refused it"
