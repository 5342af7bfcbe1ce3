"""Equilibria: the periodic steady state the attitude controller holds at (beta_r, V_w, l_t).

The paper's equilibria are steady responses with the PI braking loops holding beta = beta_r,
xi = chi = 0 and y_c = 0. At such a point the frame is at rest on average, the rotors turn
periodically and the controller's output is a constant braking (its integrators). So instead
of flying the closed loop until it settles (hundreds of simulated seconds per point), this
module solves the averaged balance directly with the trim (`trim.balance_rotors`: frame held
at the attitude, rotors time-marched to periodic autorotation, Newton on the brakes for the
revolution-averaged pitch and yaw moments) and hangs the averaged force on the elastic
catenary. tests/test_equilibrium.py checks the result against closed-loop flight.

"Steady" means all of (STEADY_* below):
- every rotor speed changes by less than trim.STEADY_ROTOR_SPEED_RAD_S over a
  trim.SPIN_UP_CHUNK_S window of flight at the final brakes (periodic autorotation);
- averaged over two revolutions of rotor A, the generalized forces left on the frame's three
  rotations (xi, beta, chi) are below STEADY_MOMENT_NM with every brake inside [-1, 0] Nm,
  and the side force is below STEADY_SIDE_FORCE_N (so y_c = 0 needs no lateral tether pull);
- the catenary that carries exactly the averaged force exists and lies above the ground.
A point that fails a criterion is reported with status NOT_CONVERGED and the reason; a point
where no flight is possible (no wind, not enough lift, rotors that do not settle into
autorotation, no catenary) with status INFEASIBLE. Neither carries numbers.

In uniform wind the rotor balance does not depend on the tether or on where the vehicle is (the
tether acts at C), so one balance serves every tether length at the same (beta, V_w). Under a
wind profile it depends on the height: trim.balance_on_tether finds the height where the
tether holds the balance that was made there, once per tether length.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import layout
from .model import DivergenceError
from .packing import N_OUT_PER_ROTOR, OUT_ROTOR, R_MU, R_OMEGA, R_THRUST
from .params import VehicleParams
from .tether import TetherError, catenary_profile, solve_catenary
from .trim import (
    RotorBalance,
    SpinUpError,
    TrimError,
    balance_on_tether,
    balance_rotors,
    tether_position,
)

CONVERGED = "converged"
NOT_CONVERGED = "not_converged"
INFEASIBLE = "infeasible"

STEADY_MOMENT_NM = 0.05
STEADY_SIDE_FORCE_N = 1.0
PROFILE_POINTS = 60


@dataclass(frozen=True)
class SteadyState:
    """The numbers of a converged equilibrium (SI units, angles in degrees)."""

    z_ce_m: float
    x_ce_m: float
    tension_n: float  # |T| at C
    tether_horizontal_n: float  # H at C
    tether_vertical_n: float  # V at C (pulls C down)
    lift_margin_n: float  # V - w l_t: vertical pull left at the anchor; >= 0 <=> tether clear
    tether_regime: str  # "suspended" or "touchdown"
    mu: np.ndarray  # (4,) revolution-averaged tip-speed ratio per rotor A, B, D, E
    omega_rad_s: np.ndarray  # (4,) revolution-averaged sigma_i psi_dot_i
    thrust_n: np.ndarray  # (4,) revolution-averaged thrust
    u_nm: np.ndarray  # (4,) steady braking torques u_1..u_4
    moment_residual_nm: np.ndarray  # (3,) averaged residual on (xi, beta, chi)
    side_force_n: float
    profile_horizontal_m: np.ndarray  # (PROFILE_POINTS,) tether shape, anchor to C
    profile_z_m: np.ndarray

    @property
    def tether_clear(self) -> bool:
        return self.lift_margin_n >= 0.0


@dataclass(frozen=True)
class Equilibrium:
    """One point of the equilibrium map: its inputs, its status and, if converged, its state."""

    beta_deg: float
    wind_m_s: float
    tether_length_m: float
    status: str  # CONVERGED, NOT_CONVERGED or INFEASIBLE
    reason: str  # why not converged / infeasible; "" when converged
    steady: SteadyState | None  # None unless converged
    spin_up_s: float = math.nan  # simulated seconds the rotor spin-up took

    @property
    def converged(self) -> bool:
        return self.status == CONVERGED


def _rotor_slot(outputs: np.ndarray, slot: int) -> np.ndarray:
    return np.array([outputs[OUT_ROTOR + i * N_OUT_PER_ROTOR + slot]
                     for i in range(layout.N_ROTORS)])


def _unbalanced(balance: RotorBalance) -> str:
    """Why the averaged balance is not steady, or "" if it is."""
    names = ("roll (xi)", "pitch (beta)", "yaw (chi)")
    for name, moment in zip(names, balance.mean_moment_nm):
        if not abs(moment) < STEADY_MOMENT_NM:
            return (f"{name} moment {moment:+.3f} Nm left after the brake Newton (tolerance "
                    f"{STEADY_MOMENT_NM} Nm, brakes u = {np.round(balance.brakes_nm, 3)} Nm "
                    f"within [-1, 0])")
    side = balance.mean_force_n[1]
    if not abs(side) < STEADY_SIDE_FORCE_N:
        return f"side force {side:+.2f} N (tolerance {STEADY_SIDE_FORCE_N} N): y_c = 0 not held"
    return ""


def _on_tether(params: VehicleParams, balance: RotorBalance) -> SteadyState:
    env, teth = params.environment, params.tether
    w = teth.linear_density_kg_per_m * env.gravity_m_per_s2
    l_p, z_c = tether_position(params, balance.mean_force_n)
    sol = solve_catenary(l_p, z_c, teth.length_m, w, teth.axial_stiffness_n)
    s_x, s_z = catenary_profile(l_p, z_c, teth.length_m, w, teth.axial_stiffness_n,
                                PROFILE_POINTS)
    out = balance.mean_outputs
    return SteadyState(
        z_ce_m=z_c, x_ce_m=l_p, tension_n=sol.tension_n,
        tether_horizontal_n=sol.horizontal_tension_n,
        tether_vertical_n=sol.vertical_tension_n,
        lift_margin_n=sol.vertical_tension_n - w * teth.length_m,
        tether_regime=sol.regime,
        mu=_rotor_slot(out, R_MU), omega_rad_s=_rotor_slot(out, R_OMEGA),
        thrust_n=_rotor_slot(out, R_THRUST), u_nm=balance.brakes_nm.copy(),
        moment_residual_nm=balance.mean_moment_nm.copy(),
        side_force_n=float(balance.mean_force_n[1]),
        profile_horizontal_m=s_x, profile_z_m=s_z)


def _with_tether(params: VehicleParams, length_m: float) -> VehicleParams:
    return replace(params, tether=replace(params.tether, length_m=float(length_m)))


def solve_equilibria(params: VehicleParams, beta_deg: float, tether_lengths_m=None, *,
                     dt: float = 0.01) -> list[Equilibrium]:
    """Equilibria at pitch beta_deg in the parameters' wind, one per tether length (default:
    the parameters' length). In uniform wind one rotor balance serves all lengths; under a
    wind profile the balance depends on the height, so each length has its own."""
    lengths = [params.tether.length_m] if tether_lengths_m is None else list(tether_lengths_m)
    if params.environment.wind_profile == "uniform":
        return _solve(params, beta_deg, lengths, dt, profiled=False)
    return [_solve(_with_tether(params, length), beta_deg, [length], dt, profiled=True)[0]
            for length in lengths]


def _solve(params: VehicleParams, beta_deg: float, lengths: list, dt: float,
           profiled: bool) -> list[Equilibrium]:
    wind = params.environment.wind_speed_m_per_s

    def point(length, status, reason="", steady=None, spin_up=math.nan):
        return Equilibrium(float(beta_deg), wind, float(length), status, reason, steady,
                           spin_up)

    try:
        if profiled:
            balance = balance_on_tether(params, beta_deg, dt=dt)[0]
        else:
            balance = balance_rotors(params, beta_deg, dt=dt)
    except SpinUpError as err:
        return [point(length, NOT_CONVERGED, str(err)) for length in lengths]
    except (TrimError, TetherError, DivergenceError) as err:
        return [point(length, INFEASIBLE, str(err)) for length in lengths]
    lift = balance.mean_force_n[2]
    if not lift > 0.0:
        reason = f"the rotors cannot lift the vehicle (net lift {lift:.1f} N at {wind} m/s)"
        return [point(length, INFEASIBLE, reason, spin_up=balance.spin_up_s) for length in lengths]
    problem = _unbalanced(balance)
    if problem:
        return [point(length, NOT_CONVERGED, problem, spin_up=balance.spin_up_s)
                for length in lengths]
    results = []
    for length in lengths:
        try:
            steady = _on_tether(_with_tether(params, length), balance)
        except (TrimError, TetherError) as err:
            results.append(point(length, INFEASIBLE, str(err), spin_up=balance.spin_up_s))
            continue
        results.append(point(length, CONVERGED, "", steady, balance.spin_up_s))
    return results


def solve_equilibrium(params: VehicleParams, beta_deg: float, *, dt: float = 0.01) -> Equilibrium:
    """The equilibrium at pitch beta_deg in the parameters' wind and tether length."""
    return solve_equilibria(params, beta_deg, dt=dt)[0]
