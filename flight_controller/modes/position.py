"""Station keeping (position hold): altitude hold's loop on beta_r (altitude.py, with its
gains) and a lateral loop on the roll reference xi_r that holds the cross-wind position y
(model Y; MAVLink's local NED y, east, is the same). The yaw reference stays the station's.

    e_y = y_target - y
    xi_r = xi_I - kp e_y + kd y_dot                  clipped to [-POS_XI_MAX, POS_XI_MAX]
    xi_I' = -ki e_y                                   (not while clipped and e_y pushes further)

The sign: a positive roll xi moves the vehicle toward -y (a 1 deg roll step settles ~65 m
toward -y at V_w = 10 m/s, l_t = 1000 m: docs/guided_flight.md), so a vehicle short of its
target (e_y > 0) is rolled negative. x is not held: the tether decides it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..attitude import gain
from .altitude import AltitudeState, pitch_for_altitude, start_altitude
from .base import Estimate, Mode, Target

PX4_POSCTL = 3 << 16  # custom_mode in PX4's layout: main mode 3, position control
STANDARD_POSITION_HOLD = 1  # MAV_STANDARD_MODE_POSITION_HOLD


@dataclass(frozen=True)
class PositionGains:
    """The lateral loop's gains (deg of xi_r per m, ...) and its roll bound."""

    pos_kp_y: float = gain(0.02, "POS_KP_Y", "deg/m", "lateral error -> xi_r", high=1.0)
    pos_ki_y: float = gain(0.0005, "POS_KI_Y", "deg/(m s)", "lateral error integral -> xi_r",
                           high=0.1)
    pos_kd_y: float = gain(0.2, "POS_KD_Y", "deg/(m/s)", "lateral speed -> xi_r (damping)",
                           high=10.0)
    pos_xi_max_deg: float = gain(5.0, "POS_XI_MAX", "deg", "largest |xi_r| the loop asks",
                                 high=10.0)


@dataclass(frozen=True)
class PositionState:
    altitude: AltitudeState
    xi_i_deg: float  # the lateral integrator, as a xi_r in deg


def start_position(target: Target, estimate: Estimate, reference_rad) -> PositionState:
    return PositionState(start_altitude(target, estimate, reference_rad),
                         math.degrees(reference_rad[0]))


def roll_for_lateral(target: Target, estimate: Estimate, gains: PositionGains,
                     xi_i_deg: float, dt_s: float) -> tuple[float, float]:
    """(xi_r in rad, the next integrator in deg)."""
    error = target.y_m - float(estimate.position_m[1])
    speed = float(estimate.velocity_m_s[1])
    bound = gains.pos_xi_max_deg
    wanted = xi_i_deg - gains.pos_kp_y * error + gains.pos_kd_y * speed
    xi_r = min(max(wanted, -bound), bound)
    winding = (wanted > bound and error < 0.0) or (wanted < -bound and error > 0.0)
    integral = xi_i_deg if winding else xi_i_deg - gains.pos_ki_y * error * dt_s
    return math.radians(xi_r), min(max(integral, -bound), bound)


def _hold_position(target: Target, estimate: Estimate, gains, state: PositionState,
                   dt_s: float) -> tuple:
    (_, beta_r, chi_r), altitude = pitch_for_altitude(target, estimate, gains["altitude"],
                                                      state.altitude, dt_s)
    xi_r, xi_i = roll_for_lateral(target, estimate, gains["position"], state.xi_i_deg, dt_s)
    return (xi_r, beta_r, chi_r), PositionState(altitude, xi_i)


POSITION = Mode("position", PX4_POSCTL, PositionGains, _hold_position, STANDARD_POSITION_HOLD,
                start_position)
