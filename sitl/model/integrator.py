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
             out, k1=None):
    """One classical RK4 step; returns (new state, worst model status of the four stages).

    k1, when given, is f(x, u, wind) already known with status OK (the first stage is then
    not evaluated again)."""
    n = x.shape[0]
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    if k1 is None:
        k1 = np.empty(n)
        s1 = evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades,
                      free, k1, out)
    else:
        s1 = ModelStatus.OK
    s2 = evaluate(x + 0.5 * dt * k1, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k2, out)
    s3 = evaluate(x + 0.5 * dt * k2, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k3, out)
    s4 = evaluate(x + dt * k3, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
                  n_blades, free, k4, out)
    status = _worse(_worse(s1, s2), _worse(s3, s4))
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4), status


@njit(cache=True)
def _same(a, b) -> bool:
    if a.shape[0] != b.shape[0]:
        return False
    for j in range(a.shape[0]):
        if a[j] != b[j]:
            return False
    return True


@njit(cache=True)
def _memo_holds(memo, x, u, wind) -> bool:
    """Whether memo = (x, u, wind, x_dot, [status]) of the last call's final evaluation is
    f at this call's start: the same inputs exactly, and status OK."""
    return (memo[4][0] == ModelStatus.OK.value and _same(memo[0], x) and _same(memo[1], u)
            and _same(memo[2], wind))


@njit(cache=True)
def advance(x, t, dt, n_steps, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds,
            n_blades, free, limits, out, xdot, memo):
    """Runs n_steps RK4 steps from (t, x).

    Returns (x, t, steps_done, divergence code, index, value, model status). On divergence x is
    the last healthy state. `out` and `xdot` hold the outputs and x_dot at the returned state.

    memo (new_memo) holds the previous call's final evaluation, and this call updates it: when
    a call starts where the last one ended, with the same u and wind (the SITL's steps between
    two control ticks), that evaluation is its first stage and one of the step's five
    evaluations is saved. The result is bitwise the same either way (tests/test_integrator.py):
    the derivative is a pure function of (x, u, wind).
    """
    t_start = t
    for step in range(n_steps):
        if step == 0 and _memo_holds(memo, x, u, wind):
            x_new, status = rk4_step(x, dt, u, wind, p, hub_pos, spin, frame_inertia, elem_s,
                                     elem_ds, n_blades, free, out, memo[3])
        else:
            x_new, status = rk4_step(x, dt, u, wind, p, hub_pos, spin, frame_inertia, elem_s,
                                     elem_ds, n_blades, free, out)
        code, index, value = check_state(x_new, spin, n_blades, limits)
        if code == Divergence.NONE and status != ModelStatus.OK:
            code, index, value = Divergence.MODEL_STATUS, -1, float(status.value)
        if code != Divergence.NONE:
            evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades,
                     free, xdot, out)
            memo[4][0] = -1
            return x, t, step, code, index, value, status
        x = x_new
        t = t_start + (step + 1) * dt  # no accumulated rounding over long runs
    final = evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades,
                     free, xdot, out)
    _remember(memo, x, u, wind, xdot, final.value)
    return x, t, n_steps, Divergence.NONE, -1, 0.0, ModelStatus.OK


@njit(cache=True)
def _remember(memo, x, u, wind, xdot, status):
    memo[0][:] = x
    memo[1][:] = u
    memo[2][:] = wind
    memo[3][:] = xdot
    memo[4][0] = status


def new_memo(n_x: int, n_u: int, n_wind: int) -> tuple:
    """An empty memo for `advance`: (x, u, wind, x_dot, [status]); status -1 holds nothing."""
    return (np.zeros(n_x), np.zeros(n_u), np.zeros(n_wind), np.zeros(n_x),
            np.full(1, -1, dtype=np.int64))
