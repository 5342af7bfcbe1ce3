"""The model's frames in MAVLink's conventions (docs/model.md, "MAVLink frames").

Model: inertial X (downwind), Y, Z up; body x2 (downwind end), y2, z2 (rotor axes).
MAVLink: NED, body forward-right-down. A half turn about Y maps one onto the other:
    N = -X, E = Y, D = -Z;   forward = -x2, right = y2, down = -z2,
so roll = -xi, pitch = +beta, yaw = -chi: a ground station sees "nose up" for beta > 0 and a
SET_ATTITUDE_TARGET pitch is beta_r directly. North is upwind when the wind blows along +X.
"""

from __future__ import annotations

import math

import numpy as np

EARTH_RADIUS_M = 6378137.0  # WGS-84 equatorial radius, for the flat-earth map around home
FLIP_SIGNS = (-1.0, 1.0, -1.0)  # XYZ -> NED and x2y2z2 -> FRD, component-wise (compiled
# kernels hold the tuple as a constant)
FLIP = np.array(FLIP_SIGNS)


def to_ned(v_xyz) -> np.ndarray:
    """An inertial vector (or position from the anchor) in north-east-down."""
    return FLIP * np.asarray(v_xyz, dtype=float)


def from_ned(v_ned) -> np.ndarray:
    return FLIP * np.asarray(v_ned, dtype=float)


def to_frd(v_body) -> np.ndarray:
    """A vector in frame axes (x2, y2, z2) in forward-right-down body axes."""
    return FLIP * np.asarray(v_body, dtype=float)


def euler_from_model(xi: float, beta: float, chi: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in MAVLink's convention, rad; yaw wrapped to (-pi, pi]."""
    yaw = -chi
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return -xi, beta, yaw


def model_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float]:
    """(xi, beta, chi) from MAVLink (roll, pitch, yaw), rad."""
    return -roll, pitch, -yaw


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """[w, x, y, z] of the NED -> body rotation for aerospace (z-y-x) Euler angles."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def euler_from_quaternion(q) -> tuple[float, float, float]:
    """(roll, pitch, yaw) from [w, x, y, z]; q need not be normalised but must not be zero."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def wind_from_direction_deg(model_direction_deg: float) -> float:
    """The meteorological direction the wind comes FROM (deg clockwise from north, SIM_WIND_DIR)
    of the model's direction it blows toward (deg from +X toward +Y)."""
    return (-model_direction_deg) % 360.0


def model_direction_deg(wind_from_deg: float) -> float:
    return -wind_from_deg


def geodetic_from_ned(north_m: float, east_m: float, down_m: float, home_lat_deg: float,
                      home_lon_deg: float, home_alt_m: float) -> tuple[float, float, float]:
    """(lat deg, lon deg, alt m AMSL) of a point north/east/down of home (flat earth)."""
    earth_radius = EARTH_RADIUS_M
    lat = home_lat_deg + math.degrees(north_m / earth_radius)
    east_radius = earth_radius * math.cos(math.radians(home_lat_deg))
    lon = home_lon_deg + math.degrees(east_m / east_radius)
    return lat, lon, home_alt_m - down_m


def ned_from_geodetic(lat_deg: float, lon_deg: float, alt_m: float, home_lat_deg: float,
                      home_lon_deg: float, home_alt_m: float) -> np.ndarray:
    """Inverse of geodetic_from_ned: (north, east, down) of a fix relative to home, m."""
    earth_radius = EARTH_RADIUS_M
    north = math.radians(lat_deg - home_lat_deg) * earth_radius
    east_radius = earth_radius * math.cos(math.radians(home_lat_deg))
    east = math.radians(lon_deg - home_lon_deg) * east_radius
    return np.array([north, east, home_alt_m - alt_m])
