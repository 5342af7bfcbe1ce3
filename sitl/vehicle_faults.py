"""Vehicle faults a scenario can inject (its [[faults]] tables), applied by the SITL and, for
those that exist there, by the offline runner. Pure functions of the fault list and the time.

    brake_stuck     rotor's brake holds torque_nm whatever is commanded
    brake_dead      rotor's brake applies nothing (u = 0)
    sensor_stuck    sensor (imu, magnetometer, barometer) keeps reporting its reading at onset
    sensor_dropout  sensor (imu, magnetometer, barometer) sends nothing new
    gps_outage      the GPS reports no fix
    gust            the mean wind rises by speed_m_s along its direction
Each starts at t_s and lasts duration_s (for ever if not given). Draws from the sensor
generator are not changed by a fault, so everything but the faulty part stays as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .sensors.schedule import BARO_BITS, IMU_BITS, MAG_BITS

KINDS = ("brake_stuck", "brake_dead", "sensor_stuck", "sensor_dropout", "gps_outage", "gust")
SENSORS = {"imu": IMU_BITS, "magnetometer": MAG_BITS, "barometer": BARO_BITS}
ROTORS = ("A", "B", "D", "E")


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
        what = {"brake_stuck": f"brake {ROTORS[self.rotor or 0]} stuck at {self.torque_nm:g} Nm",
                "brake_dead": f"brake {ROTORS[self.rotor or 0]} dead",
                "sensor_stuck": f"{self.sensor} stuck", "sensor_dropout": f"{self.sensor} out",
                "gps_outage": "GPS outage", "gust": f"gust +{self.speed_m_s:g} m/s"}[self.kind]
        span = "" if math.isinf(self.duration_s) else f" for {self.duration_s:g} s"
        return f"fault: {what}{span}"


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


def sensor_frame(faults, t: float, frame, frozen: dict):
    """The frame as the faulty sensors report it; `frozen` keeps the readings at a stuck
    sensor's onset (returned updated)."""
    frozen = dict(frozen)
    for f in faults:
        if f.kind not in ("sensor_stuck", "sensor_dropout") or not f.active(t):
            if f.kind == "sensor_stuck":
                frozen.pop(f.sensor, None)
            continue
        reading = getattr(frame, f.sensor)
        if f.kind == "sensor_dropout":
            frame = replace(frame, **{f.sensor: None},
                            fields_updated=frame.fields_updated & ~SENSORS[f.sensor])
        elif reading is not None:
            frozen.setdefault(f.sensor, reading)
            frame = replace(frame, **{f.sensor: frozen[f.sensor]})
    return frame, frozen


def onsets(faults, t_previous: float, t: float) -> list[str]:
    """Descriptions of the faults that began or ended in (t_previous, t]."""
    events = []
    for f in faults:
        if not f.active(t_previous) and f.active(t):
            events.append(f.describe())
        elif f.active(t_previous) and not f.active(t):
            events.append(f.describe().replace("fault:", "fault cleared:"))
    return events
