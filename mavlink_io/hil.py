"""The HIL link's payloads: actuator controls in (validated), sensors and truth quaternion out.

Besides the PX4 set (HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION) the vehicle's two other
instruments go to the flight controller at 10 Hz as NAMED_VALUE_FLOAT: the braking generators'
tachometers (RPM_A, RPM_B, RPM_D, RPM_E, rpm, positive in each rotor's own spin sense) and
the tether load cell at C (TETHER_T, N); and once a second, first in its datagram, the trim's
steady braking (TRIM_U1..TRIM_U4, Nm), so that a flight controller starts its integrators there
without being told. ESC_STATUS would be the natural message, but pymavlink's
common dialect (2.4.50) does not have it. Both instruments are ideal (no noise): they are
telemetry for the ground station, not inputs of the estimator or the control law.

Controls (docs/interfaces.md): HIL_ACTUATOR_CONTROLS.controls[0..3] are the braking torques
u_1..u_4 divided by the torque limit (1 Nm), so in [-1, 0]; braking applies only while `mode`
carries MAV_MODE_FLAG_SAFETY_ARMED. Anything outside [-1, 0] (NaN included) is clamped (NaN -> 0,
released) and counted; the SITL reports the first such message by STATUSTEXT.

The truth passed to the senders is any object with the fields of `sitl.truth.Truth` (this layer
does not import the simulator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import conventions
from .endpoint import mavlink, saturate, saturate_int16
from .identity import (
    HIL_NEXT_NAME,
    LOCKSTEP_FLAG,
    ROTOR_RPM_NAMES,
    TETHER_TENSION_NAME,
    TORQUE_LIMIT_NM,
    TRIM_BRAKE_NAMES,
)
from .sensors import HIL_SENSOR_FIELDS

STANDARD_GRAVITY_M_S2 = 9.80665  # 1 g: the unit of HIL_STATE_QUATERNION's accelerations (mG)
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class Controls:
    time_usec: int
    brakes_nm: np.ndarray  # (4,) u_1..u_4 after clamping and the armed check
    armed: bool
    lockstep: bool
    clamped: int  # how many of the four channels were out of range
    next_tick_usec: int | None = None  # batched lockstep: the next sample to be answered


def decode_controls(msg, next_tick_delta_usec: int | None = None) -> Controls:
    """Validated braking torques from a HIL_ACTUATOR_CONTROLS message; next_tick_delta_usec is
    the value of the HIL_NEXT that came before it, if one did (batched lockstep)."""
    raw = list(msg.controls[:4])
    clamped = 0
    u = np.zeros(4)
    for i, value in enumerate(raw):
        value = float(value)
        if not math.isfinite(value):
            clamped += 1
            value = 0.0
        elif value < -1.0 or value > 0.0:
            clamped += 1
            value = min(0.0, max(-1.0, value))
        u[i] = value * TORQUE_LIMIT_NM
    armed = bool(msg.mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    if not armed:
        u[:] = 0.0
    time_usec = int(msg.time_usec)
    next_tick = None if next_tick_delta_usec is None else time_usec + next_tick_delta_usec
    return Controls(time_usec, u, armed, bool(msg.flags & LOCKSTEP_FLAG), clamped, next_tick)


def encode_controls(mav, time_usec: int, brakes_nm, armed: bool = True, lockstep: bool = True):
    """The flight controller's side: HIL_ACTUATOR_CONTROLS for torques u_1..u_4 (Nm)."""
    controls = [0.0] * 16
    for i, value in enumerate(brakes_nm):
        controls[i] = float(value) / TORQUE_LIMIT_NM
    mode = mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
    return mav.hil_actuator_controls_encode(time_usec, controls, mode,
                                            LOCKSTEP_FLAG if lockstep else 0)


def next_tick(mav, time_usec: int, next_tick_usec: int):
    """Batched lockstep: the NAMED_VALUE_INT HIL_NEXT that goes before the answer to time_usec,
    announcing that the next answer will be to the first sample at or after next_tick_usec."""
    return mav.named_value_int_encode(int(time_usec // 1000) & 0xFFFFFFFF,
                                      HIL_NEXT_NAME.encode(), int(next_tick_usec - time_usec))


def state_quaternion(mav, time_usec: int, truth, home, gravity_m_s2: float):
    """HIL_STATE_QUATERNION: the truth, for logs only (a flight controller must not use it).
    gravity_m_s2 is the model's, so the specific force is what the vehicle feels."""
    roll, pitch, yaw = conventions.euler_from_model(*truth.attitude_rad)
    q = conventions.quaternion_from_euler(roll, pitch, yaw)
    p, qr, r = conventions.to_frd(truth.omega_body_rad_s)
    n, e, d = conventions.to_ned(truth.position_m)
    lat, lon, alt = conventions.geodetic_from_ned(n, e, d, *home)
    v = conventions.to_ned(truth.velocity_m_s)
    specific = truth.c_f @ (truth.acceleration_m_s2 + np.array([0.0, 0.0, gravity_m_s2]))
    acc = conventions.to_frd(specific) / STANDARD_GRAVITY_M_S2 * 1000.0  # mG
    airspeed = saturate(np.linalg.norm(truth.wind_m_s - truth.velocity_m_s) * 100, 0, 65535)
    return mav.hil_state_quaternion_encode(
        time_usec, [float(c) for c in q], p, qr, r, int(round(lat * 1e7)),
        int(round(lon * 1e7)), int(round(alt * 1000)), *(saturate_int16(c * 100) for c in v),
        airspeed, airspeed, *(saturate_int16(c) for c in acc))


def instruments(mav, time_usec: int, rotor_speeds_rad_s, tension_n: float) -> list:
    """The tachometers and the tether load cell as NAMED_VALUE_FLOATs."""
    boot_ms = int(time_usec // 1000) & 0xFFFFFFFF
    values = dict(zip(ROTOR_RPM_NAMES, np.asarray(rotor_speeds_rad_s) * RAD_S_TO_RPM))
    values[TETHER_TENSION_NAME] = tension_n
    return [mav.named_value_float_encode(boot_ms, name.encode(), float(value))
            for name, value in values.items()]


def trim_brakes(mav, time_usec: int, brakes_nm) -> list:
    """The trim's steady braking u_1..u_4 (Nm) as NAMED_VALUE_FLOATs TRIM_U1..TRIM_U4."""
    boot_ms = int(time_usec // 1000) & 0xFFFFFFFF
    return [mav.named_value_float_encode(boot_ms, name.encode(), float(u))
            for name, u in zip(TRIM_BRAKE_NAMES, brakes_nm)]


def hil_sensor(mav, time_usec: int, values: dict, fields_updated: int):
    """HIL_SENSOR from field name -> value (HIL_SENSOR_FIELDS; a missing field is sent as 0)
    with fields_updated naming the fresh ones."""
    return mav.hil_sensor_encode(time_usec, *(float(values.get(name, 0.0))
                                              for name in HIL_SENSOR_FIELDS),
                                 fields_updated, 0)


def hil_gps(mav, time_usec: int, gps):
    """HIL_GPS from a GPS reading (no fix: zeros with fix_type 0 or 1)."""
    if not gps.has_fix:
        return mav.hil_gps_encode(time_usec, gps.fix_type, 0, 0, 0, 65535, 65535, 65535, 0, 0, 0,
                                  65535, gps.satellites_visible)
    vn, ve, vd = (saturate_int16(c * 100) for c in gps.vel_ned_m_s)
    return mav.hil_gps_encode(time_usec, gps.fix_type, int(round(gps.lat_deg * 1e7)),
                              int(round(gps.lon_deg * 1e7)), int(round(gps.alt_m * 1000)),
                              gps.eph_cm, gps.epv_cm,
                              saturate(gps.ground_speed_m_s * 100, 0, 65534),
                              vn, ve, vd, saturate(gps.course_deg * 100, 0, 35999),
                              gps.satellites_visible)
