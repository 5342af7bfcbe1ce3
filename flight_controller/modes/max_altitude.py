"""Maximum altitude: hold the pitch of the highest equilibrium for the wind the vehicle meets,
and follow it as the wind changes (docs/guided_flight.md).

Model-based, from the equilibrium map (sitl.model.equilibrium at l_t = 1000 m, V_w 10, 11,
12 m/s; the numbers are copied here, the flight controller does not load the model):

    wind estimate  V = the wind whose map tension T(beta, V) is the measured tension at the
                   present beta (linear in V between the map's rows, held to 10..12 m/s),
                   low-passed with MAX_WIND_TAU
    goal           beta_top(V) - MAX_BETA_MARGIN (the top: 8.53, 7.38, 6.48 deg at 10, 11,
                   12 m/s), below the tension limit's ceiling (altitude hold's ALT_TENSION_MAX)
    beta_r         moves toward the goal at MAX_BETA_RATE at most

Why not extremum seeking: the altitude answers a pitch change on two time scales (a swing
along the tether within ~20 s, then a ~350-s creep of rotor speeds and tension), and at the
flat top the static slope is a fraction of a metre per degree. A dither slow enough to see the
static slope would take many minutes per estimate; a faster one measures the swing's slope,
which is not zero at the static top. The map gives the top directly; what it needs is the
wind, and the tension measures it (it grows ~250 N per m/s at the top).
Valid for the map's tether length (1000 m) and winds (10-12 m/s); elsewhere the estimate is
held at the nearest row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..attitude import gain
from .altitude import beta_ceiling_deg
from .base import Estimate, Mode, Target

PX4_AUTO_LOITER = 4 << 16 | 3 << 24  # custom_mode in PX4's layout: AUTO (4), sub mode LOITER (3)
MAP_WINDS_M_S = (10.0, 11.0, 12.0)
MAP_BETAS_DEG = (4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5)
MAP_TENSION_N = (  # tension at C of the equilibrium, per wind (row) and beta (column)
    (396.6, 510.5, 628.7, 750.7, 876.1, 1004.6, 1135.9, 1269.8, 1406.2),
    (621.2, 760.1, 903.7, 1051.6, 1203.4, 1359.0, 1517.9, 1679.9, 1844.8),
    (869.4, 1035.0, 1206.0, 1382.1, 1562.9, 1747.9, 1936.9, 2129.6, 2325.8),
)
MAP_TOP_BETA_DEG = (8.53, 7.38, 6.48)  # vertex of z(beta) through the three highest points


@dataclass(frozen=True)
class MaxAltitudeGains:
    max_wind_tau_s: float = gain(60.0, "MAX_WIND_TAU", "s", "wind estimate's time constant",
                                 low=1.0, high=3600.0)
    max_beta_rate: float = gain(0.02, "MAX_BETA_RATE", "deg/s", "fastest beta_r change",
                                low=0.001, high=1.0)
    max_beta_margin: float = gain(0.25, "MAX_BETA_MARGIN", "deg",
                                  "how far below the top beta_r stays", high=3.0)


@dataclass(frozen=True)
class MaxAltitudeState:
    wind_m_s: float  # the filtered estimate
    beta_r_deg: float


def wind_from_tension(beta_deg: float, tension_n: float) -> float:
    """The map's wind for this tension at this pitch (held to the map's winds)."""
    beta = min(max(beta_deg, MAP_BETAS_DEG[0]), MAP_BETAS_DEG[-1])
    rows = [float(np.interp(beta, MAP_BETAS_DEG, row)) for row in MAP_TENSION_N]
    return float(np.interp(tension_n, rows, MAP_WINDS_M_S))


def top_beta_deg(wind_m_s: float) -> float:
    return float(np.interp(wind_m_s, MAP_WINDS_M_S, MAP_TOP_BETA_DEG))


def _measured_wind(estimate: Estimate, fallback: float) -> float:
    if not math.isfinite(estimate.tension_n):
        return fallback  # no load cell reading yet: keep the estimate
    return wind_from_tension(math.degrees(float(estimate.attitude_rad[1])), estimate.tension_n)


def start_max_altitude(target: Target, estimate: Estimate, reference_rad) -> MaxAltitudeState:
    return MaxAltitudeState(_measured_wind(estimate, MAP_WINDS_M_S[0]),
                            math.degrees(reference_rad[1]))


def pitch_for_max_altitude(target: Target, estimate: Estimate, gains, state: MaxAltitudeState,
                           dt_s: float) -> tuple:
    own = gains["max_altitude"]
    blend = min(1.0, dt_s / own.max_wind_tau_s)
    wind = state.wind_m_s + blend * (_measured_wind(estimate, state.wind_m_s) - state.wind_m_s)
    beta_deg = math.degrees(float(estimate.attitude_rad[1]))
    ceiling = beta_ceiling_deg(_without_beta_ceiling(gains["altitude"]), beta_deg,
                               estimate.tension_n)
    goal = min(top_beta_deg(wind) - own.max_beta_margin, ceiling)
    step = own.max_beta_rate * dt_s
    beta_r = state.beta_r_deg + min(max(goal - state.beta_r_deg, -step), step)
    xi_r, _, chi_r = target.attitude_rad
    return (xi_r, math.radians(beta_r), chi_r), MaxAltitudeState(wind, beta_r)


def _without_beta_ceiling(altitude_gains):
    """Altitude hold's gains with its beta ceiling lifted to the map's top: only the tension
    limit (ALT_TENSION_MAX) bounds this mode."""
    return replace(altitude_gains, alt_beta_max_deg=max(altitude_gains.alt_beta_max_deg,
                                                        MAP_TOP_BETA_DEG[0]))


MAX_ALTITUDE = Mode("max_altitude", PX4_AUTO_LOITER, MaxAltitudeGains, pitch_for_max_altitude,
                    0, start_max_altitude)
