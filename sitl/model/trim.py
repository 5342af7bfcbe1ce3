"""Trim: put the vehicle near its equilibrium for a pitch reference, wind and tether length.

What it solves (a quasi-static trim, docs/model.md §12.1's "one rotor time-marched" idea for
all four):
1. Rotors. In uniform wind the rotor loads do not depend on where the vehicle is, only on its
   attitude (under a wind profile, on its height too: see 3). So the frame is held at
   (xi, beta, chi) = (0, beta_r, wind heading) and the 52-state
   model is run with the frame's six coordinates locked until every rotor reaches its periodic
   autorotation (rotor speed steady, flapping periodic). Averaged over whole revolutions, the
   generalized force the frame would feel if released, R_f = Q_f - B_f - A_fr q_ddot_r
   (aerodynamics, gravity, and the rotors' reactions, brakes included), is what the tether and
   the brakes must cancel.
2. Brakes. The braking torques u_1 (upwind rotor) and u_3 = u_4 (lateral pair) are found by
   Newton on the revolution-averaged pitching and yawing moments: the steady braking that the
   paper's controller converges to, so a run starts without a large attitude transient.
3. Tether. The tether at C must pull with H = the mean force along the wind and V = mean lift
   minus weight. The elastic catenary's forward relations give the (l_p, z_c) where it does.
   Under a wind profile steps 1-3 repeat with the frame held at the z_c step 3 found, until
   z_c moves by less than PROFILE_HEIGHT_TOLERANCE_M (a fixed point: the rotors' force changes
   little with height, so it converges in a few rounds).
Not solved: the rolling moment and side force (zero by symmetry up to the rotors' 1/rev
flapping), and the frame's own motion (it starts at rest). The result is a state near
equilibrium, not an exact periodic orbit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import layout
from .model import Model
from .packing import wind_vector
from .params import VehicleParams
from .tether import CatenaryCode, catenary_geometry, solve_catenary

SPIN_UP_CHUNK_S = 10.0
MAX_SPIN_UP_S = 600.0
STEADY_ROTOR_SPEED_RAD_S = 5e-4  # change over one chunk that counts as steady
MAX_BRAKE_ITERATIONS = 8
BRAKE_MOMENT_TOLERANCE_NM = 0.01
BRAKE_PROBE_NM = 0.05
AVERAGED_REVOLUTIONS = 4
HELD_HEIGHT_M = 1000.0  # where the frame is held in uniform wind (anywhere above ground)
PROFILE_HEIGHT_TOLERANCE_M = 0.05
MAX_PROFILE_ROUNDS = 8


class TrimError(ValueError):
    """No trim exists at the requested condition; the message says which quantity fails."""


class SpinUpError(TrimError):
    """The rotors did not settle into periodic autorotation within MAX_SPIN_UP_S."""


@dataclass(frozen=True)
class Trim:
    """A near-equilibrium state and what the trim found on the way."""

    x: np.ndarray  # (52,) the state
    beta_deg: float
    wind_m_s: float
    rotor_speed_rad_s: np.ndarray  # (4,) sigma_i psi_dot_i
    brakes_nm: np.ndarray  # (4,) the steady braking torques u_1..u_4
    mean_force_n: np.ndarray  # (3,) revolution-averaged force on the vehicle but the tether
    mean_moment_nm: np.ndarray  # (3,) revolution-averaged residual on (xi, beta, chi)
    tether_horizontal_n: float
    tether_vertical_n: float
    spin_up_s: float


def total_weight(params: VehicleParams) -> float:
    a, r = params.airframe, params.rotor
    mass = a.frame_mass_kg + layout.N_ROTORS * (a.hub_mass_kg
                                                 + layout.BLADES_PER_ROTOR * r.blade_mass_kg)
    return mass * params.environment.gravity_m_per_s2


def _held_rotor_state(params: VehicleParams, beta: float, heading: float, wind: float,
                      z_c: float):
    x = np.zeros(layout.N_X)
    x[layout.Z_C] = z_c
    x[layout.BETA] = beta
    x[layout.CHI] = heading
    tip_speed = max(wind, 1.0) / 0.2  # mu ~ 0.2 starts the rotors above their stall speed
    x[layout.PSI_DOT] = layout.SPIN_SIGN * tip_speed / params.rotor.tip_radius_m
    x[layout.THETA.ravel()] = math.radians(3.0)
    return x


def _spin_up(held: Model, x, u, wind_vec, dt):
    """Runs the held-frame model until the rotor speeds are steady; returns (x, seconds)."""
    t = 0.0
    steps = int(round(SPIN_UP_CHUNK_S / dt))
    while t < MAX_SPIN_UP_S:
        before = layout.rotor_speeds(x)
        x = held.advance(x, t, dt, steps, u, wind_vec).x
        t += SPIN_UP_CHUNK_S
        if np.abs(layout.rotor_speeds(x) - before).max() < STEADY_ROTOR_SPEED_RAD_S:
            return x, t
    raise SpinUpError(f"rotors did not settle within {MAX_SPIN_UP_S:.0f} s (rotor speeds "
                    f"{np.round(layout.rotor_speeds(x), 3)} rad/s)")


def _frame_residual(free_model: Model, held: Model, x, u, wind_vec) -> np.ndarray:
    """R_f = Q_f - B_f - A_fr q_ddot_r: what would accelerate the frame if it were let go."""
    n = layout.N_Q
    q_ddot = held.derivative(0.0, x, u, wind_vec)[n:]
    q_ddot[: layout.N_FRAME] = 0.0
    parts = free_model.generalized_forces(x, u, wind_vec)
    total = parts["aero"] + parts["brake"] - free_model.bias(x[:n], x[n:])
    return (total - free_model.mass_matrix(x[:n]) @ q_ddot)[: layout.N_FRAME]


def _revolution_average(free_model: Model, held: Model, x, u, wind_vec, dt):
    """Hann-weighted mean frame residual and model outputs over AVERAGED_REVOLUTIONS of rotor
    A; returns (mean residual, state after, mean outputs).

    The rotors turn at slightly different speeds, so no window is a whole number of
    revolutions of all four; a plain mean then leaks their blade-passage harmonics (several
    Nm in yaw) into the result as a slow beat of ~0.1 Nm. The Hann taper suppresses that
    leakage by orders of magnitude and is exact for a constant."""
    omega = abs(x[layout.PSI_DOT[0]])
    n = max(16, int(round(AVERAGED_REVOLUTIONS * 2.0 * math.pi / (omega * dt))))
    weights = np.sin(math.pi * (np.arange(n) + 0.5) / n) ** 2
    weights /= weights.sum()
    total = np.zeros(layout.N_FRAME)
    out_total = 0.0
    for k in range(n):
        total += weights[k] * _frame_residual(free_model, held, x, u, wind_vec)
        step = held.advance(x, k * dt, dt, 1, u, wind_vec)
        x = step.x
        out_total = out_total + weights[k] * step.outputs
    return total, x, out_total


def _brakes(u_pitch: float, u_lateral: float) -> np.ndarray:
    return np.array([u_pitch, 0.0, u_lateral, u_lateral])


def _trim_brakes(free_model, held, x, wind_vec, dt, limits):
    """Newton on (pitch, yaw) moments over (u_1, u_3 = u_4); returns (u, residual, x, mean
    outputs over the last averaging revolutions)."""
    u = np.zeros(2)
    x, _ = _spin_up(held, x, _brakes(*u), wind_vec, dt)
    residual, x, outputs = _revolution_average(free_model, held, x, _brakes(*u), wind_vec, dt)
    if residual[2] <= 0.0:
        # Braking only slows rotors and lowers their lift: no brake setting lifts a vehicle
        # that unbraked rotors cannot, so the callers' lift check can decide now.
        return _brakes(*u), residual, x, outputs
    for _ in range(MAX_BRAKE_ITERATIONS):
        moments = residual[[layout.BETA, layout.CHI]]
        if np.all(np.abs(moments) < BRAKE_MOMENT_TOLERANCE_NM):
            break
        jac = np.empty((2, 2))
        for j in range(2):
            du = np.zeros(2)
            du[j] = -BRAKE_PROBE_NM
            xp, _ = _spin_up(held, x, _brakes(*(u + du)), wind_vec, dt)
            probe, _, _ = _revolution_average(free_model, held, xp, _brakes(*(u + du)),
                                              wind_vec, dt)
            jac[:, j] = (probe[[layout.BETA, layout.CHI]] - moments) / du[j]
        u = np.clip(u - np.linalg.solve(jac, moments), *limits)
        x, _ = _spin_up(held, x, _brakes(*u), wind_vec, dt)
        residual, x, outputs = _revolution_average(free_model, held, x, _brakes(*u), wind_vec,
                                                   dt)
    return _brakes(*u), residual, x, outputs


@dataclass(frozen=True)
class RotorBalance:
    """Step 1 and 2 of the trim: the held frame with periodic rotors and balanced brakes."""

    x: np.ndarray  # (52,) held-frame state at the end of the averaging revolutions
    brakes_nm: np.ndarray  # (4,)
    mean_force_n: np.ndarray  # (3,) revolution-averaged force on the vehicle but the tether
    mean_moment_nm: np.ndarray  # (3,) revolution-averaged residual on (xi, beta, chi)
    mean_outputs: np.ndarray  # (N_OUT,) model outputs averaged over the same revolutions
    spin_up_s: float


def balance_rotors(params: VehicleParams, beta_deg: float, *, dt: float = 0.01,
                   brake_limits_nm: tuple[float, float] = (-1.0, 0.0),
                   z_c: float = HELD_HEIGHT_M, x0: np.ndarray | None = None) -> RotorBalance:
    """Rotors to periodic autorotation at pitch beta_deg, brakes balancing pitch and yaw.

    The frame is held at height z_c (which matters under a wind profile only), starting from
    x0's rotors if given. Nothing here depends on the tether."""
    env = params.environment
    wind = env.wind_speed_m_per_s
    if wind <= 0.0:
        raise TrimError(f"wind_speed_m_per_s = {wind}: an autogyro needs wind to fly (> 0)")
    heading = math.radians(env.wind_direction_deg)
    wind_vec = wind_vector(wind, env.wind_direction_deg)
    free = np.ones(layout.N_Q)
    free[: layout.N_FRAME] = 0.0
    held = Model(params, tether=False, free=free)
    free_model = Model(params, tether=False)
    if x0 is None:
        local = float(np.linalg.norm(held.wind_at_height(z_c, wind_vec)))  # profiled: not wind
        x0 = _held_rotor_state(params, math.radians(beta_deg), heading,
                               wind if env.wind_profile == "uniform" else local, z_c)
    else:
        x0 = x0.copy()
        x0[layout.Z_C] = z_c
    x, spin_up_s = _spin_up(held, x0, np.zeros(layout.N_ROTORS), wind_vec, dt)
    brakes, residual, x, outputs = _trim_brakes(free_model, held, x, wind_vec, dt,
                                                brake_limits_nm)
    return RotorBalance(x, brakes, residual[:3], residual[3:], outputs, spin_up_s)


def tether_position(params: VehicleParams, force_n) -> tuple[float, float]:
    """(l_p, z_c) where the elastic catenary pulls on C with the opposite of force_n (3,).

    Raises TrimError when the force cannot lift the vehicle, TetherError when no catenary fits."""
    env, teth = params.environment, params.tether
    heading = math.radians(env.wind_direction_deg)
    along = force_n[0] * math.cos(heading) + force_n[1] * math.sin(heading)
    vertical = force_n[2]
    if vertical <= 0.0:
        raise TrimError(f"wind = {env.wind_speed_m_per_s} m/s: the rotors cannot lift the "
                        f"vehicle (net lift {vertical:.1f} N, weight {total_weight(params):.1f} N)")
    w = teth.linear_density_kg_per_m * env.gravity_m_per_s2
    suspended = vertical >= w * teth.length_m
    code = CatenaryCode.SUSPENDED if suspended else CatenaryCode.TOUCHDOWN
    l_p, z_c = catenary_geometry(along, vertical, teth.length_m, w, teth.axial_stiffness_n, code)
    solve_catenary(l_p, z_c, teth.length_m, w, teth.axial_stiffness_n)  # raises if impossible
    return l_p, z_c


def _held_by_tether(params: VehicleParams, beta_deg: float, balance: RotorBalance):
    try:
        return tether_position(params, balance.mean_force_n)
    except TrimError as err:
        raise TrimError(f"beta = {beta_deg} deg, {err}") from None


def balance_on_tether(params: VehicleParams, beta_deg: float, *, dt: float = 0.01,
                      brake_limits_nm: tuple[float, float] = (-1.0, 0.0)):
    """(RotorBalance, l_p, z_c): the rotor balance at the height where the tether holds it.

    In uniform wind one balance at HELD_HEIGHT_M; under a wind profile the fixed point of
    balance and tether height (module docstring, step 3). Raises TrimError, TetherError."""
    balance = balance_rotors(params, beta_deg, dt=dt, brake_limits_nm=brake_limits_nm)
    l_p, z_c = _held_by_tether(params, beta_deg, balance)
    if params.environment.wind_profile == "uniform":
        return balance, l_p, z_c
    for _ in range(MAX_PROFILE_ROUNDS):
        balance = balance_rotors(params, beta_deg, dt=dt, brake_limits_nm=brake_limits_nm,
                                 z_c=z_c, x0=balance.x)
        z_held = z_c
        l_p, z_c = _held_by_tether(params, beta_deg, balance)
        if abs(z_c - z_held) < PROFILE_HEIGHT_TOLERANCE_M:
            return balance, l_p, z_c
    raise TrimError(f"beta = {beta_deg} deg: the height under the wind profile did not settle "
                    f"within {MAX_PROFILE_ROUNDS} rounds (last change {z_c - z_held:+.2f} m)")


def trim(params: VehicleParams, beta_deg: float, *, dt: float = 0.01,
         brake_limits_nm: tuple[float, float] = (-1.0, 0.0)) -> Trim:
    """Near-equilibrium 52-state at pitch beta_deg in the parameters' wind and tether."""
    heading = math.radians(params.environment.wind_direction_deg)
    balance, l_p, z_c = balance_on_tether(params, beta_deg, dt=dt,
                                          brake_limits_nm=brake_limits_nm)
    force = balance.mean_force_n
    x = balance.x.copy()
    x[layout.X_C], x[layout.Y_C], x[layout.Z_C] = l_p * math.cos(heading), \
        l_p * math.sin(heading), z_c
    x[layout.FRAME_RATES] = 0.0
    along = force[0] * math.cos(heading) + force[1] * math.sin(heading)
    return Trim(x, beta_deg, params.environment.wind_speed_m_per_s, layout.rotor_speeds(x),
                balance.brakes_nm, force, balance.mean_moment_nm, along, force[2],
                balance.spin_up_s)
