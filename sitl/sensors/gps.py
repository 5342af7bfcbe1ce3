"""GPS: geodetic position and NED velocity of C with white errors; an outage switch.

Position: NED from the anchor (home) = to_ned(position_m), plus noise (sigma_h on north and
east, sigma_v on down), then `geodetic_from_ned` (flat earth). Velocity: to_ned(velocity_m_s)
plus per-axis noise; ground speed and course over ground come from the noisy velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mavlink_io.conventions import geodetic_from_ned, to_ned

from ._arrays import frozen_vector
from .params import GpsParams

UINT16_UNKNOWN = 65535  # MAVLink's "unknown" for eph, epv, cog


@dataclass(frozen=True)
class GpsReading:
    """One fix. Without a fix (fix_type < 2) position, velocity and course are None."""

    t_s: float
    fix_type: int  # MAVLink GPS_FIX_TYPE: 0 no GPS, 1 no fix, 2 2D, 3 3D
    satellites_visible: int
    lat_deg: float | None
    lon_deg: float | None
    alt_m: float | None  # AMSL
    vel_ned_m_s: np.ndarray | None  # (3,)
    ground_speed_m_s: float | None
    course_deg: float | None  # over ground, [0, 360)
    eph_cm: int  # 100 * horizontal sigma; 65535 when unknown
    epv_cm: int  # 100 * vertical sigma; 65535 when unknown

    def __post_init__(self) -> None:
        if self.vel_ned_m_s is not None:
            object.__setattr__(self, "vel_ned_m_s", frozen_vector(self.vel_ned_m_s))

    @property
    def has_fix(self) -> bool:
        return self.fix_type >= 2 and self.lat_deg is not None


def _sigma_cm(sigma_m: float) -> int:
    return min(int(round(100.0 * sigma_m)), UINT16_UNKNOWN - 1)


def gps_sample(truth, params: GpsParams, rng: np.random.Generator,
               outage: bool = False) -> GpsReading:
    """One GPS fix, or during an outage fix_type 0, 0 satellites and no position.

    Always draws 6 standard normals (3 position, 3 velocity), outage or not, so injecting an
    outage does not shift the random streams of any other sensor.
    """
    z = rng.standard_normal(6)
    t = float(truth.t_s)
    if outage:
        return GpsReading(t, 0, 0, None, None, None, None, None, None,
                          UINT16_UNKNOWN, UINT16_UNKNOWN)
    sigma_pos = np.array([params.horizontal_sigma_m, params.horizontal_sigma_m,
                          params.vertical_sigma_m])
    north, east, down = to_ned(truth.position_m) + sigma_pos * z[:3]
    lat, lon, alt = geodetic_from_ned(north, east, down, params.home_lat_deg,
                                      params.home_lon_deg, params.home_alt_m)
    vel = to_ned(truth.velocity_m_s) + params.velocity_sigma_m_s * z[3:]
    course = math.degrees(math.atan2(vel[1], vel[0])) % 360.0
    if course >= 360.0:  # a tiny negative angle rounds to 360.0
        course = 0.0
    return GpsReading(t, params.fix_type, params.satellites_visible, lat, lon, alt, vel,
                      math.hypot(vel[0], vel[1]), course, _sigma_cm(params.horizontal_sigma_m),
                      _sigma_cm(params.vertical_sigma_m))
