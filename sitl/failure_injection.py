"""MAV_CMD_INJECT_FAILURE (PX4's semantics and enums), carried out as live vehicle faults.

param1 FAILURE_UNIT, param2 FAILURE_TYPE, param3 instance (0: all). What is simulated:
    unit                          OK   OFF                  STUCK           INTERMITTENT
    SENSOR_GYRO, SENSOR_ACCEL     yes  sensor_dropout imu   sensor_stuck    sensor_intermittent
    SENSOR_MAG, SENSOR_BARO       yes  sensor_dropout       sensor_stuck    sensor_intermittent
    SENSOR_GPS                    yes  gps_outage (no fix)  -               -
    SYSTEM_MOTOR (instance 1..4 = rotor A, B, D, E; 0 all)
                                  yes  brake_dead           brake_stuck at the torque it has
The gyro and the accelerometer are one IMU here (HIL_SENSOR carries them as one sensor, and the
flight controller watches them together): a failure of either acts on both, and is said so.
Every other unit or type (GARBAGE, WRONG, SLOW, DELAYED; the airspeed, distance, flow, VIO
sensors; battery, servo, RC, avoidance, signal) is answered MAV_RESULT_UNSUPPORTED, never
accepted silently. FAILURE_TYPE_OK clears every injected failure of that unit (and instance).
Injected faults start now and last until cleared; they never change the random draws, so the
rest of the flight is what it would have been (sitl/vehicle_faults.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mavlink_io.endpoint import mavlink

from .vehicle_faults import VehicleFault

SENSOR_UNITS = {mavlink.FAILURE_UNIT_SENSOR_GYRO: "imu", mavlink.FAILURE_UNIT_SENSOR_ACCEL: "imu",
                mavlink.FAILURE_UNIT_SENSOR_MAG: "magnetometer",
                mavlink.FAILURE_UNIT_SENSOR_BARO: "barometer"}
SENSOR_KINDS = {mavlink.FAILURE_TYPE_OFF: "sensor_dropout",
                mavlink.FAILURE_TYPE_STUCK: "sensor_stuck",
                mavlink.FAILURE_TYPE_INTERMITTENT: "sensor_intermittent"}
UNIT_NAMES = {mavlink.FAILURE_UNIT_SENSOR_GYRO: "gyro", mavlink.FAILURE_UNIT_SENSOR_ACCEL: "accel",
              mavlink.FAILURE_UNIT_SENSOR_MAG: "mag", mavlink.FAILURE_UNIT_SENSOR_BARO: "baro",
              mavlink.FAILURE_UNIT_SENSOR_GPS: "gps", mavlink.FAILURE_UNIT_SYSTEM_MOTOR: "motor"}
N_ROTORS = 4


@dataclass
class InjectedFailures:
    """The failures injected so far, by (unit, instance)."""

    active: dict = field(default_factory=dict)  # (unit, instance) -> tuple of VehicleFault

    @property
    def faults(self) -> tuple[VehicleFault, ...]:
        return tuple(f for group in self.active.values() for f in group)

    def set_tether(self, kind: str, t_s: float) -> None:
        """SIM_TETHER_FAIL: one tether event (a kind of vehicle_faults, or "none") from t_s;
        a break already made stays (the SITL latches it)."""
        if kind == "none":
            self.active.pop("tether", None)
        else:
            self.active["tether"] = (VehicleFault(kind, t_s),)

    def inject(self, unit: int, kind: int, instance: int, t_s: float, brakes_nm) -> tuple:
        """(MAV_RESULT, what to say) for one INJECT_FAILURE at simulated time t_s; brakes_nm:
        the torques commanded now (a stuck motor keeps its own)."""
        if unit not in UNIT_NAMES:
            return mavlink.MAV_RESULT_UNSUPPORTED, f"failure unit {unit} not simulated"
        name = UNIT_NAMES[unit]
        if kind == mavlink.FAILURE_TYPE_OK:
            cleared = [key for key in self.active if key[0] == unit and instance in (0, key[1])]
            for key in cleared:
                del self.active[key]
            return mavlink.MAV_RESULT_ACCEPTED, f"failure cleared: {name}"
        faults = self._faults(unit, kind, instance, t_s, brakes_nm)
        if faults is None:
            return mavlink.MAV_RESULT_UNSUPPORTED, f"failure type {kind} of {name} not simulated"
        if not faults:
            return mavlink.MAV_RESULT_DENIED, f"{name} instance {instance} does not exist"
        self.active[(unit, instance)] = faults
        note = " (one IMU: gyro and accel)" if name in ("gyro", "accel") else ""
        return mavlink.MAV_RESULT_ACCEPTED, f"failure injected: {name} {_TYPE_NAMES[kind]}{note}"

    @staticmethod
    def _faults(unit, kind, instance, t_s, brakes_nm):
        """The faults that make it (empty: no such instance), or None if not simulated."""
        if unit in SENSOR_UNITS:
            if kind not in SENSOR_KINDS:
                return None
            return (VehicleFault(SENSOR_KINDS[kind], t_s, sensor=SENSOR_UNITS[unit]),) \
                if instance in (0, 1) else ()
        if unit == mavlink.FAILURE_UNIT_SENSOR_GPS:
            if kind != mavlink.FAILURE_TYPE_OFF:
                return None
            return (VehicleFault("gps_outage", t_s),) if instance in (0, 1) else ()
        if kind not in (mavlink.FAILURE_TYPE_OFF, mavlink.FAILURE_TYPE_STUCK):
            return None
        rotors = range(N_ROTORS) if instance == 0 else (
            [instance - 1] if 1 <= instance <= N_ROTORS else [])
        if kind == mavlink.FAILURE_TYPE_OFF:
            return tuple(VehicleFault("brake_dead", t_s, rotor=i) for i in rotors)
        return tuple(VehicleFault("brake_stuck", t_s, rotor=i,
                                  torque_nm=min(0.0, max(-1.0, float(brakes_nm[i]))))
                     for i in rotors)


_TYPE_NAMES = {mavlink.FAILURE_TYPE_OFF: "off", mavlink.FAILURE_TYPE_STUCK: "stuck",
               mavlink.FAILURE_TYPE_INTERMITTENT: "intermittent"}


def command_arguments(msg) -> tuple[int, int, int] | None:
    """(unit, type, instance) of an INJECT_FAILURE, or None if a parameter is not a number."""
    values = (msg.param1, msg.param2, msg.param3)
    if not all(math.isfinite(v) for v in values):
        return None
    return tuple(int(round(v)) for v in values)
