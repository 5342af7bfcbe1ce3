"""The state derivative x_dot = f(t, x, u, wind) of the 52-state model, compiled.

A(q) q_ddot = Q(q, q_dot, u, wind) - B(q, q_dot)  (Eq. kin_mat), with
Q = aerodynamics (BEMT) + tether (elastic catenary at C) + brakes (sigma_i u_i on psi_i, EOM_con).
f is pure: it reads nothing but its arguments and remembers nothing between calls.
Coordinates whose `free` entry is 0 are held still (their rows of A become the identity).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .aerodynamics import parasite_drag, rotor_aero
from .kinematics import all_blade_axes, coordinate_index, frame_angular
from .mechanics import mass_and_bias_at
from .packing import (
    N_OUT_PER_ROTOR,
    OUT_ROTOR,
    OUT_STATUS,
    OUT_TETHER_ANGLE,
    OUT_TETHER_H,
    OUT_TETHER_REGIME,
    OUT_TETHER_TENSION,
    OUT_TETHER_V,
    P_AERO_ON,
    P_DRAG_AREA,
    P_TETHER_EA,
    P_TETHER_LENGTH,
    P_TETHER_ON,
    P_TETHER_WEIGHT,
    R_BRAKE_POWER,
    ModelStatus,
)
from .tether import CatenaryCode, catenary_hv, force_on_vehicle


@njit(cache=True)
def _tether_status(code):
    """The ModelStatus for a CatenaryCode: OK for any regime, the matching error otherwise."""
    if code == CatenaryCode.ERROR_BELOW_GROUND:
        return ModelStatus.TETHER_BELOW_GROUND
    if code == CatenaryCode.ERROR_NOT_CONVERGED:
        return ModelStatus.TETHER_NOT_CONVERGED
    if code < 0:
        return ModelStatus.TETHER_INVALID_INPUT
    return ModelStatus.OK


@njit(cache=True)
def tether_force(q, p, gen_force, out):
    """Adds the catenary's pull on C to gen_force[0:3]; returns a ModelStatus.

    The force is the tether module's own (force_on_vehicle), the one checked against MoorPy.
    """
    l_p = math.hypot(q[0], q[1])
    h, v, code = catenary_hv(l_p, q[2], p[P_TETHER_LENGTH], p[P_TETHER_WEIGHT], p[P_TETHER_EA])
    out[OUT_TETHER_H] = h
    out[OUT_TETHER_V] = v
    out[OUT_TETHER_TENSION] = math.hypot(h, v)
    out[OUT_TETHER_ANGLE] = math.atan2(h, v)
    out[OUT_TETHER_REGIME] = code.value
    status = _tether_status(code)
    if status == ModelStatus.OK:
        f_x, f_y, f_z = force_on_vehicle(q[0], q[1], h, v)
        gen_force[0] += f_x
        gen_force[1] += f_y
        gen_force[2] += f_z
    return status


@njit(cache=True)
def generalized_forces(x, u, wind, p, hub_pos, spin, elem_s, elem_ds, n_blades, n_q,
                       q_aero, q_tether, q_brake, out, elem_force):
    """Fills the three parts of Q separately (each zeroed first) and the outputs; returns status."""
    c_f, g_mat, w_f, _ = frame_angular(x[:n_q], x[n_q:])
    axes = all_blade_axes(c_f, x[:n_q], hub_pos.shape[0], n_blades)
    return generalized_forces_at(x, u, wind, p, hub_pos, spin, elem_s, elem_ds, n_blades, n_q,
                                 c_f, g_mat, w_f, axes, q_aero, q_tether, q_brake, out,
                                 elem_force)


@njit(cache=True)
def generalized_forces_at(x, u, wind, p, hub_pos, spin, elem_s, elem_ds, n_blades, n_q,
                          c_f, g_mat, w_f, axes, q_aero, q_tether, q_brake, out, elem_force):
    """generalized_forces with the frame kinematics and blade axes already computed."""
    q = x[:n_q]
    qd = x[n_q:]
    q_aero[:] = 0.0
    q_tether[:] = 0.0
    q_brake[:] = 0.0
    out[:] = 0.0
    status = ModelStatus.OK
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        q_brake[kp] = spin[i] * u[i]
        base = OUT_ROTOR + i * N_OUT_PER_ROTOR
        out[base + R_BRAKE_POWER] = -spin[i] * u[i] * qd[kp]
        if p[P_AERO_ON] != 0.0:
            passes = rotor_aero(i, q[2], qd, wind, c_f, g_mat, w_f, axes, p, hub_pos, spin,
                                elem_s, elem_ds, n_blades, q_aero, out, elem_force[i])
            if passes < 0:
                status = ModelStatus.INFLOW_NOT_CONVERGED
        else:
            out[base] = spin[i] * qd[kp]
    if p[P_AERO_ON] != 0.0 and p[P_DRAG_AREA] > 0.0:
        parasite_drag(q, qd, wind, p, q_aero)
    if p[P_TETHER_ON] != 0.0:
        tether_status = tether_force(q, p, q_tether, out)
        if tether_status != ModelStatus.OK:
            status = tether_status
    out[OUT_STATUS] = status.value
    return status


@njit(cache=True)
def _cholesky(m):
    """In-place lower Cholesky factor of the SPD matrix m; False if m is not SPD."""
    n = m.shape[0]
    for j in range(n):
        s = m[j, j]
        for k in range(j):
            s -= m[j, k] * m[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        m[j, j] = d
        for i in range(j + 1, n):
            s = m[i, j]
            for k in range(j):
                s -= m[i, k] * m[j, k]
            m[i, j] = s / d
    return True


@njit(cache=True)
def _cholesky_solve_in_place(factor, b):
    """b <- (L L^T)^-1 b for the lower Cholesky factor L."""
    n = factor.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= factor[i, k] * b[k]
        b[i] = s / factor[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= factor[k, i] * b[k]
        b[i] = s / factor[i, i]


@njit(cache=True)
def _eliminate(a_mat, rhs, pivot, cols, n_cols):
    """Gaussian elimination of coordinate `pivot` into cols[:n_cols] (a symmetric update)."""
    d = a_mat[pivot, pivot]
    for x in range(n_cols):
        ca = cols[x]
        factor = a_mat[pivot, ca] / d
        if factor == 0.0:
            continue
        rhs[ca] -= factor * rhs[pivot]
        for y in range(n_cols):
            a_mat[ca, cols[y]] -= factor * a_mat[pivot, cols[y]]


@njit(cache=True)
def arrow_solve(a_mat, rhs, n_rotors, n_blades):
    """Solves A y = rhs in place (rhs <- y, A overwritten) for the model's block-arrow A.

    A flap couples only to its rotor's psi and the frame; a psi only to its flaps and the frame.
    So the flaps are eliminated first (each a scalar pivot updating psi and frame), then each
    psi, leaving a 6 x 6 frame system: no fill-in, about a fifth of a dense Cholesky's work.
    Returns False if A is not positive definite.
    """
    nr = 1 + n_blades
    cols = np.empty(7, dtype=np.int64)
    for c in range(6):
        cols[c] = c
    for i in range(n_rotors):
        kp = 6 + i * nr
        cols[6] = kp
        for n in range(n_blades):
            if not a_mat[kp + 1 + n, kp + 1 + n] > 0.0:
                return False
            _eliminate(a_mat, rhs, kp + 1 + n, cols, 7)
        if not a_mat[kp, kp] > 0.0:
            return False
        _eliminate(a_mat, rhs, kp, cols, 6)
    frame = a_mat[:6, :6]
    if not _cholesky(frame):
        return False
    _cholesky_solve_in_place(frame, rhs[:6])
    for i in range(n_rotors):
        kp = 6 + i * nr
        s = rhs[kp]
        for c in range(6):
            s -= a_mat[kp, c] * rhs[c]
        rhs[kp] = s / a_mat[kp, kp]
        for n in range(n_blades):
            kt = kp + 1 + n
            s = rhs[kt] - a_mat[kt, kp] * rhs[kp]
            for c in range(6):
                s -= a_mat[kt, c] * rhs[c]
            rhs[kt] = s / a_mat[kt, kt]
    return True


@njit(cache=True)
def evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades, free,
             xdot, out):
    """Writes x_dot into `xdot` and the per-step outputs into `out`; returns a ModelStatus."""
    n_q = x.shape[0] // 2
    q = x[:n_q]
    qd = x[n_q:]
    a_mat = np.empty((n_q, n_q))
    b_vec = np.empty(n_q)
    q_aero = np.empty(n_q)
    q_tether = np.empty(n_q)
    q_brake = np.empty(n_q)
    elem_force = np.empty((hub_pos.shape[0], n_blades, 0, 3))  # element detail not wanted
    c_f, g_mat, w_f, al_f = frame_angular(q, qd)
    axes = all_blade_axes(c_f, q, hub_pos.shape[0], n_blades)
    mass_and_bias_at(qd, p, hub_pos, frame_inertia, n_blades, c_f, g_mat, w_f, al_f, axes, a_mat,
                     b_vec)
    status = generalized_forces_at(x, u, wind, p, hub_pos, spin, elem_s, elem_ds, n_blades, n_q,
                                   c_f, g_mat, w_f, axes, q_aero, q_tether, q_brake, out,
                                   elem_force)
    rhs = q_aero + q_tether + q_brake - b_vec
    for j in range(n_q):
        if free[j] == 0.0:
            a_mat[j, :] = 0.0
            a_mat[:, j] = 0.0
            a_mat[j, j] = 1.0
            rhs[j] = 0.0
    if not arrow_solve(a_mat, rhs, hub_pos.shape[0], n_blades):
        status = ModelStatus.MASS_MATRIX_NOT_POSITIVE_DEFINITE
        out[OUT_STATUS] = status.value
    for j in range(n_q):
        xdot[j] = qd[j] * free[j]
        xdot[n_q + j] = rhs[j]
    return status
