"""Fixed-step RK4 integration of the model, compiled, with divergence detection.

`advance` runs n steps inside Numba (no Python per step) with constant brake torques and wind,
checks the state after every step and stops at the first sign of divergence; the Python layer
turns that into a DivergenceError naming the simulation time and the offending quantity.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

from .derivative import evaluate
from .kinematics import coordinate_index
from .packing import ModelStatus


class Divergence(IntEnum):
    """Why `advance` stopped early (NONE: it did not).

    The first limit the new state broke (check_state), or MODEL_STATUS when it broke none but
    the derivative reported a ModelStatus other than OK on the way there.
    """

    NONE = 0
    NON_FINITE = 1
    FLAP_LIMIT = 2
    ROTOR_SPEED_LIMIT = 3
    TILT_LIMIT = 4
    BELOW_GROUND = 5
    MODEL_STATUS = 6


# Slots of the limits vector.
L_MAX_FLAP, L_MIN_ROTOR, L_MAX_ROTOR, L_MAX_TILT, N_LIMITS = range(5)


@njit(cache=True)
def check_state(x, spin, n_blades, limits):
    """(code, index, value) of the first limit x violates, or (Divergence.NONE, -1, 0.0)."""
    n_q = x.shape[0] // 2
    for j in range(x.shape[0]):
        if not math.isfinite(x[j]):
            return Divergence.NON_FINITE, j, x[j]
    for j in (3, 4):
        if abs(x[j]) > limits[L_MAX_TILT]:
            return Divergence.TILT_LIMIT, j, x[j]
    if x[2] < 0.0:
        return Divergence.BELOW_GROUND, 2, x[2]
    for i in range(spin.shape[0]):
        kp = coordinate_index(i, n_blades)
        omega = spin[i] * x[n_q + kp]
        if omega < limits[L_MIN_ROTOR] or omega > limits[L_MAX_ROTOR]:
            return Divergence.ROTOR_SPEED_LIMIT, kp, omega
        for n in range(n_blades):
            if abs(x[kp + 1 + n]) > limits[L_MAX_FLAP]:
                return Divergence.FLAP_LIMIT, kp + 1 + n, x[kp + 1 + n]
    return Divergence.NONE, -1, 0.0


@njit(cache=True)
def _worse(a, b):
    """The larger of two ModelStatus members (Numba's max does not take IntEnum members)."""
    return a if a >= b else b  # noqa: FURB136 (see the docstring)


@njit(cache=True)
def rk4_step(x, dt, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades, free,
             out):
    """One classical RK4 step; returns (new state, worst model status of the four stages)."""
    n = x.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    s1 = evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades, free,
                  k1, out)
    s2 = evaluate(x + 0.5 * dt * k1, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k2, out)
    s3 = evaluate(x + 0.5 * dt * k2, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k3, out)
    s4 = evaluate(x + dt * k3, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k4, out)
    status = _worse(_worse(s1, s2), _worse(s3, s4))
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), status


@njit(cache=True)
def advance(x, t, dt, n_steps, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
            n_blades, free, limits, out, xdot):
    """Runs n_steps RK4 steps from (t, x).

    Returns (x, t, steps_done, divergence code, index, value, model status). On divergence x is
    the last healthy state. `out` and `xdot` hold the outputs and x_dot at the returned state.
    """
    t_start = t
    for step in range(n_steps):
        x_new, status = rk4_step(x, dt, u, wind, p, hub_pos, spin, frame_inertia, elem_s,
                                 elem_ds, n_blades, free, out)
        code, index, value = check_state(x_new, spin, n_blades, limits)
        if code == Divergence.NONE and status != ModelStatus.OK:
            code, index, value = Divergence.MODEL_STATUS, -1, float(status.value)
        if code != Divergence.NONE:
            evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades,
                     free, xdot, out)
            return x, t, step, code, index, value, status
        x = x_new
        t = t_start + (step + 1) * dt  # no accumulated rounding over long runs
    evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades, free,
             xdot, out)
    return x, t, n_steps, Divergence.NONE, -1, 0.0, ModelStatus.OK
