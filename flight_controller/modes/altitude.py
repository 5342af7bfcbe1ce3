"""Altitude hold: an outer loop that chooses the pitch reference beta_r to hold an altitude z
(model z up, above the anchor; MAVLink's local NED z is -z). The paper's inner PI loops hold
beta_r as in attitude mode; roll and yaw references stay the station's attitude target.

    e = z_target - z
    beta_r = beta_I + kp e - kd z_dot                clipped to [beta_min, beta_ceiling]
    beta_I' = ki e                                   (not while clipped and e pushes further)
    beta_ceiling = min(beta_max, beta - (T - T_max) / TENSION_SLOPE)   when T > T_max

Which side of the altitude maximum (docs/guided_flight.md): z(beta) at equilibrium rises up to
beta ~8.5 deg (V_w = 10 m/s, l_t = 1000 m) and falls beyond, and the maximum moves to lower
beta as the wind rises (6.5 deg at 12 m/s). The loop assumes dz/dbeta > 0 and keeps beta_r
below ALT_BETA_MAX (7 deg by default: 3 m under the maximum at 10 m/s, on the flat top at 12
m/s), so it never reaches the branch where the sign is reversed. A target the ceiling cannot
reach leaves beta_r at the ceiling, integrator frozen: the vehicle sits as high as the
ceiling allows, and climbs again when the wind allows it.

The integrator is kept in beta units and starts at the reference the inner loops held when the
mode was entered, so taking over is bumpless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..attitude import GainError, gain
from .base import Estimate, Mode, Target

PX4_ALTCTL = 2 << 16  # custom_mode in PX4's layout: main mode 2, altitude control
STANDARD_ALTITUDE_HOLD = 4  # MAV_STANDARD_MODE_ALTITUDE_HOLD
#: d(tension)/d(beta) at equilibrium, N/deg (the map: 228 at 4.5-5 deg, 270 at 7.5-8.5 deg,
#: V_w = 10 m/s): how far below the present beta the tension limit puts the ceiling.
TENSION_SLOPE_N_PER_DEG = 250.0


@dataclass(frozen=True)
class AltitudeGains:
    """The altitude loop's gains (deg of beta_r per m, ...), beta_r's bounds, the tether
    tension limit and the altitude targets accepted."""

    alt_kp: float = gain(0.15, "ALT_KP", "deg/m", "altitude error -> beta_r", high=5.0)
    alt_ki: float = gain(0.0015, "ALT_KI", "deg/(m s)", "altitude error integral -> beta_r",
                         high=1.0)
    alt_kd: float = gain(0.5, "ALT_KD", "deg/(m/s)", "climb rate -> beta_r (damping)",
                         high=50.0)
    alt_beta_min_deg: float = gain(4.0, "ALT_BETA_MIN", "deg", "lowest beta_r the loop asks",
                                   high=15.0)
    alt_beta_max_deg: float = gain(7.0, "ALT_BETA_MAX", "deg",
                                   "highest beta_r the loop asks (below the altitude maximum)",
                                   high=15.0)
    alt_tension_max_n: float = gain(1500.0, "ALT_TENSION_MAX", "N",
                                    "tether tension above which beta_r is lowered", high=1e5)
    alt_z_min_m: float = gain(100.0, "ALT_Z_MIN", "m", "lowest altitude target accepted",
                              high=1e5)
    alt_z_max_m: float = gain(950.0, "ALT_Z_MAX", "m",
                              "highest altitude target accepted (reachable at the ceiling)",
                              high=1e5)

    def __post_init__(self) -> None:
        if not self.alt_beta_min_deg < self.alt_beta_max_deg:
            raise GainError(f"[controller] alt_beta_min_deg = {self.alt_beta_min_deg} must be "
                            f"below alt_beta_max_deg = {self.alt_beta_max_deg}")
        if not self.alt_z_min_m < self.alt_z_max_m:
            raise GainError(f"[controller] alt_z_min_m = {self.alt_z_min_m} must be below "
                            f"alt_z_max_m = {self.alt_z_max_m}")


@dataclass(frozen=True)
class AltitudeState:
    """The loop's integrator, as a beta_r in deg, and whether beta_r is at a bound."""

    beta_i_deg: float
    clipped: int = 0  # -1 at the floor, +1 at the ceiling, 0 inside


def reachable_z(gains: AltitudeGains, z_m: float) -> float:
    """The altitude target accepted for z_m: within [ALT_Z_MIN, ALT_Z_MAX]."""
    return min(max(z_m, gains.alt_z_min_m), gains.alt_z_max_m)


def beta_ceiling_deg(gains: AltitudeGains, beta_deg: float, tension_n: float) -> float:
    """ALT_BETA_MAX, lowered below the present beta while the tension exceeds its limit."""
    excess = tension_n - gains.alt_tension_max_n if math.isfinite(tension_n) else 0.0
    if excess <= 0.0:
        return gains.alt_beta_max_deg
    cap = beta_deg - excess / TENSION_SLOPE_N_PER_DEG
    return max(gains.alt_beta_min_deg, min(gains.alt_beta_max_deg, cap))


def start_altitude(target: Target, estimate: Estimate, reference_rad) -> AltitudeState:
    return AltitudeState(math.degrees(reference_rad[1]))


def pitch_for_altitude(target: Target, estimate: Estimate, gains: AltitudeGains,
                       state: AltitudeState, dt_s: float) -> tuple:
    error = target.z_m - float(estimate.position_m[2])
    climb = float(estimate.velocity_m_s[2])
    beta_deg = math.degrees(float(estimate.attitude_rad[1]))
    low = gains.alt_beta_min_deg
    high = max(low, beta_ceiling_deg(gains, beta_deg, estimate.tension_n))
    wanted = state.beta_i_deg + gains.alt_kp * error - gains.alt_kd * climb
    beta_r = min(max(wanted, low), high)
    clipped = 1 if wanted > high else -1 if wanted < low else 0
    winding = (clipped > 0 and error > 0.0) or (clipped < 0 and error < 0.0)
    integral = state.beta_i_deg if winding else state.beta_i_deg + gains.alt_ki * error * dt_s
    integral = min(max(integral, low), high)
    xi_r, _, chi_r = target.attitude_rad
    return (xi_r, math.radians(beta_r), chi_r), AltitudeState(integral, clipped)


def _hold_altitude(target: Target, estimate: Estimate, gains, state: AltitudeState,
                   dt_s: float) -> tuple:
    return pitch_for_altitude(target, estimate, gains["altitude"], state, dt_s)


ALTITUDE = Mode("altitude", PX4_ALTCTL, AltitudeGains, _hold_altitude, STANDARD_ALTITUDE_HOLD,
                start_altitude)
