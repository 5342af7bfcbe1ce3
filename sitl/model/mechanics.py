"""Mass matrix A(q) and velocity-product/gravity vector B(q, q_dot) of Eq. (kin_mat), compiled.

Lagrange's equations for rigid bodies whose velocities are linear in q_dot reduce to
    A = sum_b m J_v^T J_v + J_w^T I J_w,
    B = sum_b m J_v^T (J_v_dot q_dot) + J_w^T (I (J_w_dot q_dot) + w x I w) + m g J_v[z]^T,
with J_v the Jacobian of the body's centre of mass velocity and J_w of its angular velocity
(both in inertial coordinates). Each body touches only a few coordinates: the frame (6), a hub
(frame + psi_i), a blade (frame + psi_i + its own theta). Bodies: the frame (arms, MODEL.md §2),
four hub discs and the slender-rod blades from the flap hinge at r_h to the tip.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .kinematics import blade_axes, coordinate_index, cross, dot, frame_angular
from .packing import P_BLADE_MASS, P_FRAME_MASS, P_G, P_HUB_MASS, P_HUB_RADIUS, P_TIP_RADIUS

MAX_BODY_COLUMNS = 8


@njit(cache=True)
def _add_body(a_mat, b_vec, cols, ncol, jv, jw, mass, inertia, a_bias, alpha_bias, omega, g):
    """Adds one body's share to A and B (only the listed columns are non-zero)."""
    i_omega = inertia @ omega
    h = inertia @ alpha_bias + cross(omega, i_omega)
    for a in range(ncol):
        ca = cols[a]
        b_vec[ca] += (mass * (jv[0, a] * a_bias[0] + jv[1, a] * a_bias[1] + jv[2, a] * a_bias[2])
                      + jw[0, a] * h[0] + jw[1, a] * h[1] + jw[2, a] * h[2] + mass * g * jv[2, a])
        ij = inertia @ jw[:, a]
        for b in range(a, ncol):
            val = (mass * (jv[0, a] * jv[0, b] + jv[1, a] * jv[1, b] + jv[2, a] * jv[2, b])
                   + jw[0, b] * ij[0] + jw[1, b] * ij[1] + jw[2, b] * ij[2])
            a_mat[ca, cols[b]] += val
            if b != a:
                a_mat[cols[b], ca] += val


@njit(cache=True)
def _set_frame_columns(jv, jw, cols, g_mat, rho):
    """Columns 0..5 of a body whose point sits at rho (from C) on the frame's rotation chain."""
    for c in range(6):
        cols[c] = c
        for r in range(3):
            jv[r, c] = 0.0
            jw[r, c] = 0.0
    for r in range(3):
        jv[r, r] = 1.0
    for k in range(3):
        jv[:, 3 + k] = cross(g_mat[:, k], rho)
        jw[:, 3 + k] = g_mat[:, k]


@njit(cache=True)
def mass_and_bias(q, qd, p, hub_pos, frame_inertia, n_blades, a_mat, b_vec):
    """Fills A (n_q x n_q) and B (n_q) in place (both zeroed first)."""
    a_mat[:, :] = 0.0
    b_vec[:] = 0.0
    g = p[P_G]
    c_f, g_mat, w_f, al_f = frame_angular(q, qd)
    jv = np.zeros((3, MAX_BODY_COLUMNS))
    jw = np.zeros((3, MAX_BODY_COLUMNS))
    cols = np.zeros(MAX_BODY_COLUMNS, dtype=np.int64)
    zero = np.zeros(3)

    _set_frame_columns(jv, jw, cols, g_mat, zero)
    _add_body(a_mat, b_vec, cols, 6, jv, jw, p[P_FRAME_MASS], c_f.T @ frame_inertia @ c_f,
              zero, al_f, w_f, g)

    r_h = p[P_HUB_RADIUS]
    m_h = p[P_HUB_MASS]
    m_b = p[P_BLADE_MASS]
    blade_len = p[P_TIP_RADIUS] - r_h
    k_hub = m_h * r_h * r_h / 4.0
    k_blade = m_b * blade_len * blade_len / 12.0
    eye = np.eye(3)
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        z2 = c_f[2]
        rho1 = c_f.T @ hub_pos[i]
        w_a = w_f + qd[kp] * z2
        al_a = al_f + qd[kp] * cross(w_f, z2)
        acc1 = cross(al_f, rho1) + cross(w_f, cross(w_f, rho1))

        _set_frame_columns(jv, jw, cols, g_mat, rho1)
        cols[6] = kp
        jv[:, 6] = 0.0
        jw[:, 6] = z2
        _add_body(a_mat, b_vec, cols, 7, jv, jw, m_h, k_hub * (eye + np.outer(z2, z2)),
                  acc1, al_a, w_a, g)

        for n in range(n_blades):
            kt = kp + 1 + n
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * np.pi, q[kt])
            rho2 = r_h * e_a
            rho3 = 0.5 * blade_len * e_b
            w_b = w_a - qd[kt] * y_a
            al_b = al_a - qd[kt] * cross(w_a, y_a)
            acc = (acc1 + cross(al_a, rho2) + cross(w_a, cross(w_a, rho2))
                   + cross(al_b, rho3) + cross(w_b, cross(w_b, rho3)))
            _set_frame_columns(jv, jw, cols, g_mat, rho1 + rho2 + rho3)
            cols[6] = kp
            jv[:, 6] = cross(z2, rho2 + rho3)
            jw[:, 6] = z2
            cols[7] = kt
            jv[:, 7] = cross(-y_a, rho3)
            jw[:, 7] = -y_a
            _add_body(a_mat, b_vec, cols, 8, jv, jw, m_b, k_blade * (eye - np.outer(e_b, e_b)),
                      acc, al_b, w_b, g)


@njit(cache=True)
def potential_energy(q, p, hub_pos, n_blades):
    """Gravitational potential sum m g z of every body (J); the tether is not included."""
    c_f = frame_angular(q, np.zeros_like(q))[0]
    g = p[P_G]
    r_h = p[P_HUB_RADIUS]
    half = 0.5 * (p[P_TIP_RADIUS] - r_h)
    v = p[P_FRAME_MASS] * g * q[2]
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        hub_z = q[2] + dot(c_f[:, 2], hub_pos[i])
        v += p[P_HUB_MASS] * g * hub_z
        for n in range(n_blades):
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * np.pi, q[kp + 1 + n])
            v += p[P_BLADE_MASS] * g * (hub_z + r_h * e_a[2] + half * e_b[2])
    return v


@njit(cache=True)
def momenta(q, qd, p, hub_pos, frame_inertia, n_blades):
    """(linear momentum, angular momentum about O), inertial coordinates, of all bodies."""
    c_f, g_mat, w_f, al_f = frame_angular(q, qd)
    lin = p[P_FRAME_MASS] * qd[0:3]
    ang = cross(q[0:3], lin) + c_f.T @ frame_inertia @ c_f @ w_f
    r_h = p[P_HUB_RADIUS]
    blade_len = p[P_TIP_RADIUS] - r_h
    m_h, m_b = p[P_HUB_MASS], p[P_BLADE_MASS]
    eye = np.eye(3)
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        z2 = c_f[2]
        rho1 = c_f.T @ hub_pos[i]
        w_a = w_f + qd[kp] * z2
        v_hub = qd[0:3] + cross(w_f, rho1)
        lin = lin + m_h * v_hub
        ang = ang + m_h * cross(q[0:3] + rho1, v_hub)
        ang = ang + (m_h * r_h * r_h / 4.0) * (eye + np.outer(z2, z2)) @ w_a
        for n in range(n_blades):
            kt = kp + 1 + n
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * np.pi, q[kt])
            rho2 = r_h * e_a
            rho3 = 0.5 * blade_len * e_b
            w_b = w_a - qd[kt] * y_a
            v = v_hub + cross(w_a, rho2) + cross(w_b, rho3)
            lin = lin + m_b * v
            ang = ang + m_b * cross(q[0:3] + rho1 + rho2 + rho3, v)
            ang = ang + (m_b * blade_len * blade_len / 12.0) * (eye - np.outer(e_b, e_b)) @ w_b
    return lin, ang
