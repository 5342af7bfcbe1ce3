"""The paper's attitude controller: three PI loops on (beta, xi, chi) -> braking torques u_1..u_4.

Eq. (PID_control) of Noboni & Das (2026), with e_beta = beta_r - beta (likewise xi, chi):
    u_1 = Kp_b e_b + Ki_b I_b  if beta > beta_r else 0      (brake upwind rotor A: beta down)
    u_2 = -(Kp_b e_b + Ki_b I_b)  if beta < beta_r else 0   (brake downwind rotor B: beta up)
    u_3 = Kp_x e_x + Ki_x I_x  if xi > xi_r else 0          (brake rotor D at +y2: xi down)
    u_4 = -(Kp_x e_x + Ki_x I_x)  if xi < xi_r else 0       (brake rotor E at -y2: xi up)
    u_yaw = Kp_c e_c + Ki_c I_c;  u_yaw < 0: u_3, u_4 += u_yaw / 2   (lateral brakes: chi down)
                                  u_yaw >= 0: u_1, u_2 -= u_yaw / 2  (longitudinal: chi up)
then every u_i is held in [u_min, u_max] = [-1, 0] Nm (braking only).

Anti-windup (the paper is silent; our choice): conditional integration. An integrator stops
integrating while every torque it drives is pinned at a limit and its error would push further
into that limit; and |Ki I| never exceeds the torque range. So a saturated loop recovers as soon
as its error changes sign, instead of first unwinding a large integral.

The controller is a pure function of (gains, integrator state, attitude, reference, dt); the
autopilot core (autopilot.py) holds its state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


class GainError(ValueError):
    """Gains that do not make a controller; the message names the field."""


def gain(default: float, param: str, unit: str, doc: str, low: float = 0.0, high: float = 1e6):
    """A gain field: its MAVLink parameter name (<= 16 characters), unit, range and meaning."""
    return field(default=default, metadata={"param": param, "unit": unit, "min": low,
                                            "max": high, "doc": doc})


@dataclass(frozen=True)
class AttitudeGains:
    """PI gains (angles in rad, torques in Nm) and torque limits; paper defaults."""

    kp_beta: float = gain(100.0, "KP_BETA", "Nm/rad", "pitch proportional gain K_p,beta")
    ki_beta: float = gain(2.0, "KI_BETA", "Nm/(rad s)", "pitch integral gain K_i,beta")
    kp_xi: float = gain(100.0, "KP_XI", "Nm/rad", "roll proportional gain K_p,xi")
    ki_xi: float = gain(2.0, "KI_XI", "Nm/(rad s)", "roll integral gain K_i,xi")
    kp_chi: float = gain(25.0, "KP_CHI", "Nm/rad", "yaw proportional gain K_p,chi")
    ki_chi: float = gain(2.0, "KI_CHI", "Nm/(rad s)", "yaw integral gain K_i,chi")
    u_min_nm: float = gain(-1.0, "U_MIN_NM", "Nm", "strongest braking torque", low=-100.0,
                           high=0.0)
    u_max_nm: float = gain(0.0, "U_MAX_NM", "Nm", "weakest braking torque (0 = brake released)",
                           low=-100.0, high=0.0)

    def __post_init__(self) -> None:
        if not self.u_min_nm < self.u_max_nm:
            raise GainError(f"[controller] u_min_nm = {self.u_min_nm} must be below "
                                 f"u_max_nm = {self.u_max_nm}")


@dataclass(frozen=True)
class Integrators:
    """The three PI integrals of the error, rad s: (beta, xi, chi)."""

    beta: float = 0.0
    xi: float = 0.0
    chi: float = 0.0


@dataclass(frozen=True)
class ControlOutput:
    u: np.ndarray  # (4,) braking torques, Nm
    integrators: Integrators
    u_yaw: float  # yaw correction before allocation, Nm


def _pair(kp, ki, err, integral):
    """(u_high, u_low): u_high brakes when the angle is above its reference (err < 0),
    u_low when below; both are released at the reference itself, as in the paper."""
    command = kp * err + ki * integral
    if err < 0.0:
        return command, 0.0
    if err > 0.0:
        return 0.0, -command
    return 0.0, 0.0


def _next_integral(integral, err, dt, ki, span, winding_up):
    """Integrate unless that would wind up a pinned torque; keep |ki I| within the torque span."""
    new = integral if winding_up else integral + err * dt
    limit = span / ki if ki > 0.0 else math.inf
    return min(max(new, -limit), limit)


def control(gains: AttitudeGains, state: Integrators, attitude, reference,
            dt: float) -> ControlOutput:
    """One controller update.

    attitude, reference: (xi, beta, chi) in rad (the paper's order in q); dt: time since the last
    update, s. Returns the clipped torques and the integrators for the next call.
    """
    xi, beta, chi = attitude
    xi_r, beta_r, chi_r = reference
    e_b, e_x, e_c = beta_r - beta, xi_r - xi, chi_r - chi
    u = np.zeros(4)
    u[0], u[1] = _pair(gains.kp_beta, gains.ki_beta, e_b, state.beta)
    u[2], u[3] = _pair(gains.kp_xi, gains.ki_xi, e_x, state.xi)
    u_yaw = gains.kp_chi * e_c + gains.ki_chi * state.chi
    if u_yaw < 0.0:
        u[2:] += 0.5 * u_yaw
    else:
        u[:2] -= 0.5 * u_yaw
    clipped = np.minimum(np.maximum(u, gains.u_min_nm), gains.u_max_nm)
    pinned = clipped <= gains.u_min_nm
    span = gains.u_max_nm - gains.u_min_nm
    pitch_winding = (e_b < 0.0 and pinned[0]) or (e_b > 0.0 and pinned[1])
    roll_winding = (e_x < 0.0 and pinned[2]) or (e_x > 0.0 and pinned[3])
    yaw_winding = ((u_yaw < 0.0 and e_c < 0.0 and (pinned[2] or pinned[3]))
                   or (u_yaw >= 0.0 and e_c > 0.0 and (pinned[0] or pinned[1])))
    new_state = Integrators(
        beta=_next_integral(state.beta, e_b, dt, gains.ki_beta, span, pitch_winding),
        xi=_next_integral(state.xi, e_x, dt, gains.ki_xi, span, roll_winding),
        chi=_next_integral(state.chi, e_c, dt, gains.ki_chi, span, yaw_winding),
    )
    return ControlOutput(clipped, new_state, u_yaw)


def initial_integrators(gains: AttitudeGains, brakes_nm) -> Integrators:
    """Integrators that make the controller's steady output equal a steady braking u_1..u_4
    (e.g. the trim's): u_1 = Ki_b I_b (beta just above beta_r) and u_3 = u_4 = Ki_c I_c / 2
    (u_yaw < 0)."""
    return Integrators(beta=brakes_nm[0] / gains.ki_beta if gains.ki_beta > 0 else 0.0,
                       chi=2.0 * brakes_nm[2] / gains.ki_chi if gains.ki_chi > 0 else 0.0)
