"""Vehicle faults (a scenario's [[faults]] tables, or the SITL's --faults file), defined and
parsed here, applied by the SITL and, for those that exist there, by the offline runner. Pure
functions of the fault list and the time.

    brake_stuck     rotor's brake holds torque_nm whatever is commanded
    brake_dead      rotor's brake applies nothing (u = 0)
    sensor_stuck    sensor (imu, magnetometer, barometer) keeps reporting its reading at onset
    sensor_dropout  sensor (imu, magnetometer, barometer) sends nothing new
    sensor_intermittent  sensor (imu, magnetometer, barometer) sends nothing in every second
                    second from its onset (1 s on, 1 s off)
    gps_outage      the GPS reports no fix
    gust            the mean wind rises by speed_m_s along its direction
    tether_break    the tether parts at the anchor: the vehicle is free (for good: no
                    duration_s)
    tether_snag     the line is stuck: its length stays whatever the winch does
    winch_runaway   the winch pays out at full speed whatever it is told
Each starts at t_s and lasts duration_s (for ever if not given). Draws from the sensor
generator are not changed by a fault, so everything but the faulty part stays as it was.
A new kind: its entry in KINDS (keys and description) and where it acts, both in this file
(plus the SITL or offline runner if it acts on something they do not pass here yet).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavlink_io.identity import ROTOR_NAMES
from mavlink_io.sensors import BY_NAME, HIL_SENSOR_SPECS

from .sensors.suite import SensorFrame

FAULT_SENSORS = tuple(s.name for s in HIL_SENSOR_SPECS)  # what sensor_stuck/dropout may name
FOREVER_S = 1e9


class FaultError(ValueError):
    """A fault table is invalid; the message names the field and what is allowed."""


@dataclass(frozen=True)
class VehicleFault:
    kind: str
    t_s: float
    duration_s: float = math.inf
    rotor: int | None = None  # 0..3 for the brake faults
    torque_nm: float = 0.0  # brake_stuck
    sensor: str | None = None  # the sensor faults
    speed_m_s: float = 0.0  # gust

    def active(self, t: float) -> bool:
        return self.t_s - 1e-9 <= t < self.t_s + self.duration_s - 1e-9

    def describe(self) -> str:
        span = "" if self.duration_s >= FOREVER_S else f" for {self.duration_s:g} s"
        return f"fault: {KINDS[self.kind].describe(self)}{span}"

    def table(self) -> dict[str, Any]:
        """The fault as a [[faults]] table (what parse_fault reads back)."""
        out: dict[str, Any] = {"kind": self.kind, "t_s": self.t_s}
        if self.duration_s < FOREVER_S:
            out["duration_s"] = self.duration_s
        for key in KINDS[self.kind].keys:
            value = getattr(self, key)
            out[key] = ROTOR_NAMES[value] if key == "rotor" else value
        return out


@dataclass(frozen=True)
class FaultKind:
    keys: tuple[str, ...]  # what a table of this kind must give besides t_s (and duration_s)
    describe: Callable[[VehicleFault], str]


KINDS = {
    "brake_stuck": FaultKind(("rotor", "torque_nm"),
                             lambda f: f"brake {ROTOR_NAMES[f.rotor]} stuck at {f.torque_nm:g} Nm"),
    "brake_dead": FaultKind(("rotor",), lambda f: f"brake {ROTOR_NAMES[f.rotor]} dead"),
    "sensor_stuck": FaultKind(("sensor",), lambda f: f"{f.sensor} stuck"),
    "sensor_dropout": FaultKind(("sensor",), lambda f: f"{f.sensor} out"),
    "gps_outage": FaultKind((), lambda f: "GPS outage"),
    "sensor_intermittent": FaultKind(("sensor",), lambda f: f"{f.sensor} intermittent"),
    "gust": FaultKind(("speed_m_s",), lambda f: f"gust +{f.speed_m_s:g} m/s"),
    "tether_break": FaultKind((), lambda f: "tether broken, vehicle free"),
    "tether_snag": FaultKind((), lambda f: "tether snagged"),
    "winch_runaway": FaultKind((), lambda f: "winch runaway"),
}
SENSOR_FAULTS = ("sensor_stuck", "sensor_dropout", "sensor_intermittent")
INTERMITTENT_PERIOD_S = 2.0  # on for the first half, off for the second


# --- parsing ------------------------------------------------------------------------------
def _number(where: str, value: Any, low: float, high: float, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FaultError(f"{where} = {value!r}: expected a number ({unit})")
    if not math.isfinite(value) or not low <= value <= high:
        raise FaultError(f"{where} = {value!r} {unit} is out of range [{low:g}, {high:g}]")
    return float(value)


def _choice(where: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise FaultError(f"{where} = {value!r}; one of {', '.join(allowed)}")
    return value


def parse_fault(where: str, raw: Any, duration_s: float = FOREVER_S) -> VehicleFault:
    """One [[faults]] table, validated; `where` names it in errors."""
    if not isinstance(raw, Mapping):
        raise FaultError(f"{where} must be a table")
    kind = raw.get("kind")
    if kind not in KINDS:
        raise FaultError(f"{where} kind = {kind!r}; allowed: {', '.join(KINDS)}")
    needed = KINDS[kind].keys
    allowed = ["t_s", "kind", "duration_s", *needed]
    unknown = sorted(set(raw) - set(allowed))
    if unknown:
        raise FaultError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(allowed)}")
    if kind == "tether_break" and "duration_s" in raw:
        raise FaultError(f"{where} (tether_break): a broken tether stays broken; "
                         f"remove duration_s")
    missing = [k for k in ("t_s", *needed) if k not in raw]
    if missing:
        raise FaultError(f"{where} ({kind}): missing {', '.join(missing)}")
    values: dict[str, Any] = {
        "t_s": _number(f"{where} t_s", raw["t_s"], 0.0, duration_s, "s"),
        "duration_s": _number(f"{where} duration_s", raw.get("duration_s", FOREVER_S), 1e-3,
                              FOREVER_S, "s")}
    if "rotor" in needed:
        values["rotor"] = ROTOR_NAMES.index(_choice(f"{where} rotor", raw["rotor"], ROTOR_NAMES))
    if "torque_nm" in needed:
        values["torque_nm"] = _number(f"{where} torque_nm", raw["torque_nm"], -1.0, 0.0, "Nm")
    if "sensor" in needed:
        values["sensor"] = _choice(f"{where} sensor", raw["sensor"], FAULT_SENSORS)
    if "speed_m_s" in needed:
        values["speed_m_s"] = _number(f"{where} speed_m_s", raw["speed_m_s"], -30.0, 40.0, "m/s")
    return VehicleFault(kind, **values)


def parse_faults(tables: Any, duration_s: float = FOREVER_S) -> tuple[VehicleFault, ...]:
    if not isinstance(tables, list):
        raise FaultError("faults must be an array of tables ([[faults]])")
    return tuple(parse_fault(f"[[faults]] #{i + 1}", raw, duration_s)
                 for i, raw in enumerate(tables))


def load_faults(path: str | Path) -> tuple[VehicleFault, ...]:
    """A TOML file of [[faults]] tables (what `autogyro-sitl --faults` reads)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as err:
        raise FaultError(f"fault file {path}: cannot read it "
                         f"({getattr(err, 'strerror', None) or err})") from None
    except tomllib.TOMLDecodeError as err:
        raise FaultError(f"fault file {path}: not valid TOML ({err})") from None
    unknown = sorted(set(data) - {"faults"})
    if unknown:
        raise FaultError(f"fault file {path}: unknown key {unknown[0]!r}; allowed: faults")
    try:
        return parse_faults(data.get("faults", []))
    except FaultError as err:
        raise FaultError(f"fault file {path}: {err}") from None


# --- acting --------------------------------------------------------------------------------
def brakes(faults, t: float, u: np.ndarray) -> np.ndarray:
    """The torques the rotors feel: the commanded ones, but where a brake is faulty."""
    out = np.array(u, dtype=float)
    for f in faults:
        if f.active(t) and f.kind == "brake_stuck":
            out[f.rotor] = f.torque_nm
        elif f.active(t) and f.kind == "brake_dead":
            out[f.rotor] = 0.0
    return out


def gust_speed(faults, t: float) -> float:
    return sum(f.speed_m_s for f in faults if f.kind == "gust" and f.active(t))


def gps_outage(faults, t: float) -> bool:
    return any(f.kind == "gps_outage" and f.active(t) for f in faults)


def tether_broken(faults, t: float) -> bool:
    return any(f.kind == "tether_break" and f.active(t) for f in faults)


def winch_faults(faults, t: float) -> tuple[bool, bool]:
    """(snagged, runaway) at t."""
    active = {f.kind for f in faults if f.active(t)}
    return "tether_snag" in active, "winch_runaway" in active


def sensor_frame(faults, t: float, frame: SensorFrame, frozen: dict):
    """The frame as the faulty sensors report it; `frozen` keeps the readings at a stuck
    sensor's onset (returned updated: a sensor no longer stuck is forgotten)."""
    readings, bits = dict(frame.readings), frame.fields_updated
    stuck = set()
    frozen = dict(frozen)
    for f in faults:
        if f.kind not in SENSOR_FAULTS or not f.active(t):
            continue
        if f.kind == "sensor_stuck":
            stuck.add(f.sensor)
            if readings[f.sensor] is not None:
                frozen.setdefault(f.sensor, readings[f.sensor])
                readings[f.sensor] = frozen[f.sensor]
        elif f.kind == "sensor_dropout" or (t - f.t_s) % INTERMITTENT_PERIOD_S >= \
                0.5 * INTERMITTENT_PERIOD_S:
            readings[f.sensor] = None
            bits &= ~BY_NAME[f.sensor].bits
    frozen = {name: value for name, value in frozen.items() if name in stuck}
    return SensorFrame(frame.k, frame.t_s, bits, readings), frozen


def onsets(faults, t_previous: float, t: float) -> list[str]:
    """Descriptions of the faults that began or ended in (t_previous, t]."""
    events = []
    for f in faults:
        if not f.active(t_previous) and f.active(t):
            events.append(f.describe())
        elif f.active(t_previous) and not f.active(t):
            events.append(f.describe().replace("fault:", "fault cleared:"))
    return events
