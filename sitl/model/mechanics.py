"""Mass matrix A(q) and velocity-product/gravity vector B(q, q_dot) of Eq. (kin_mat), compiled.

Lagrange's equations for rigid bodies whose velocities are linear in q_dot reduce to
    A_jk = sum_b m v_j . v_k + w_j . I w_k,      B_j = sum_b v_j . f_b + w_j . tau_b,
with (v_j, w_j) the partial velocity of body b's centre of mass and its partial angular velocity
for coordinate j, f_b = m (a_b,bias + g Z) and tau_b = I alpha_b,bias + w x I w (the accelerations
not involving q_ddot). Each coordinate is a joint: x_c, y_c, z_c translate everything; xi, beta,
chi turn everything about the axes x2, y1, Z through C; psi_i turns rotor i about z2 through its
hub; theta turns one blade about -y_a through its hinge. So the frame block collapses to the
composite mass, first moment and inertia about C, and each rotor and blade adds a few vectors.

Bodies [docs/model.md §2]: the frame (its arms' inertia about C), four hub discs spinning about z2,
and slender-rod blades from the flap hinge at r_h to the tip R.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import all_blade_axes, axis, blade_axes, coordinate_index, frame_angular
from .packing import P_BLADE_MASS, P_FRAME_MASS, P_G, P_HUB_MASS, P_HUB_RADIUS, P_TIP_RADIUS
from .vec3 import add, axpy, cross, dot, rows_times, rows_transpose_times, scale, sym_times


@njit(cache=True)
def _frame_inertia_times(c_f, i_body, v):
    """Frame inertia (inertial coordinates) times v."""
    return rows_transpose_times(c_f, rows_times(i_body, rows_times(c_f, v)))


@njit(cache=True)
def _disc_times(k, z2, v):
    """Hub disc inertia k (1 + z2 z2^T) times v; k = m r^2 / 4."""
    return axpy(scale(v, k), k * dot(z2, v), z2)


@njit(cache=True)
def _rod_times(k, e_b, v):
    """Slender-rod inertia k (1 - e_b e_b^T) times v; k = m L^2 / 12."""
    return axpy(scale(v, k), -k * dot(e_b, v), e_b)


@njit(cache=True)
def _add_parallel_axis(j, m, r):
    """j (xx, yy, zz, xy, xz, yz) + m (|r|^2 1 - r r^T)."""
    return (j[0] + m * (r[1] * r[1] + r[2] * r[2]), j[1] + m * (r[0] * r[0] + r[2] * r[2]),
            j[2] + m * (r[0] * r[0] + r[1] * r[1]), j[3] - m * r[0] * r[1],
            j[4] - m * r[0] * r[2], j[5] - m * r[1] * r[2])


@njit(cache=True)
def _add_axis_tensor(j, k, sign, a):
    """j + k (1 + sign a a^T) in (xx, yy, zz, xy, xz, yz) storage."""
    return (j[0] + k * (1.0 + sign * a[0] * a[0]), j[1] + k * (1.0 + sign * a[1] * a[1]),
            j[2] + k * (1.0 + sign * a[2] * a[2]), j[3] + k * sign * a[0] * a[1],
            j[4] + k * sign * a[0] * a[2], j[5] + k * sign * a[1] * a[2])


@njit(cache=True)
def _set_pair(a_mat, i, j, value):
    a_mat[i, j] = value
    a_mat[j, i] = value


@njit(cache=True)
def mass_and_bias(q, qd, p, hub_pos, frame_inertia, n_blades, a_mat, b_vec):
    """Fills A (n_q x n_q) and B (n_q) in place."""
    c_f, gax, w_f, al_f = frame_angular(q, qd)
    axes = all_blade_axes(c_f, q, hub_pos.shape[0], n_blades)
    mass_and_bias_at(qd, p, hub_pos, frame_inertia, n_blades, c_f, gax, w_f, al_f, axes, a_mat,
                     b_vec)


@njit(cache=True)
def mass_and_bias_at(qd, p, hub_pos, frame_inertia, n_blades, c_f, gax, w_f, al_f, axes, a_mat,
                     b_vec):
    """mass_and_bias with the frame kinematics and blade axes already computed."""
    a_mat[:, :] = 0.0
    g = p[P_G]
    z2 = c_f[2]
    fi = frame_inertia
    i_body = ((fi[0, 0], fi[0, 1], fi[0, 2]), (fi[1, 0], fi[1, 1], fi[1, 2]),
              (fi[2, 0], fi[2, 1], fi[2, 2]))

    # Frame: composite mass, first moment and inertia about C accumulate over all bodies.
    m_f = p[P_FRAME_MASS]
    ix = _frame_inertia_times(c_f, i_body, (1.0, 0.0, 0.0))
    iy = _frame_inertia_times(c_f, i_body, (0.0, 1.0, 0.0))
    iz = _frame_inertia_times(c_f, i_body, (0.0, 0.0, 1.0))
    comp_j = (ix[0], iy[1], iz[2], ix[1], ix[2], iy[2])
    mass = m_f
    first = (0.0, 0.0, 0.0)
    force = (0.0, 0.0, m_f * g)
    i_w = _frame_inertia_times(c_f, i_body, w_f)
    moment = add(_frame_inertia_times(c_f, i_body, al_f), cross(w_f, i_w))

    r_h = p[P_HUB_RADIUS]
    m_h, m_b = p[P_HUB_MASS], p[P_BLADE_MASS]
    blade_len = p[P_TIP_RADIUS] - r_h
    k_hub = m_h * r_h * r_h / 4.0
    k_rod = m_b * blade_len * blade_len / 12.0
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        rho1 = rows_transpose_times(c_f, (hub_pos[i, 0], hub_pos[i, 1], hub_pos[i, 2]))
        w_a = axpy(w_f, qd[kp], z2)
        al_a = axpy(al_f, qd[kp], cross(w_f, z2))
        acc1 = add(cross(al_f, rho1), cross(w_f, cross(w_f, rho1)))

        # Hub disc: centre on the psi axis, so only its inertia and rotation enter psi.
        mass += m_h
        first = axpy(first, m_h, rho1)
        comp_j = _add_parallel_axis(_add_axis_tensor(comp_j, k_hub, 1.0, z2), m_h, rho1)
        f_b = scale((acc1[0], acc1[1], acc1[2] + g), m_h)
        tau = add(_disc_times(k_hub, z2, al_a), cross(w_a, _disc_times(k_hub, z2, w_a)))
        force = add(force, f_b)
        moment = add(moment, add(cross(rho1, f_b), tau))
        p_psi = (0.0, 0.0, 0.0)
        k_psi = scale(z2, 2.0 * k_hub)
        a_psi = 2.0 * k_hub
        b_psi = dot(z2, tau)

        for n in range(n_blades):
            kt = kp + 1 + n
            e_a, y_a, e_b = axis(axes, i, n, 0), axis(axes, i, n, 1), axis(axes, i, n, 2)
            rho2 = scale(e_a, r_h)
            rho3 = scale(e_b, 0.5 * blade_len)
            w_b = axpy(w_a, -qd[kt], y_a)
            al_b = axpy(al_a, -qd[kt], cross(w_a, y_a))
            acc = add(acc1, add(cross(al_a, rho2), cross(w_a, cross(w_a, rho2))))
            acc = add(acc, add(cross(al_b, rho3), cross(w_b, cross(w_b, rho3))))
            rho = add(rho1, add(rho2, rho3))

            mass += m_b
            first = axpy(first, m_b, rho)
            comp_j = _add_parallel_axis(_add_axis_tensor(comp_j, k_rod, -1.0, e_b), m_b, rho)
            f_b = scale((acc[0], acc[1], acc[2] + g), m_b)
            tau = add(_rod_times(k_rod, e_b, al_b), cross(w_b, _rod_times(k_rod, e_b, w_b)))
            force = add(force, f_b)
            moment = add(moment, add(cross(rho, f_b), tau))

            v_psi = cross(z2, add(rho2, rho3))
            i_z = _rod_times(k_rod, e_b, z2)
            p_psi = axpy(p_psi, m_b, v_psi)
            k_psi = add(k_psi, axpy(i_z, m_b, cross(rho, v_psi)))
            a_psi += m_b * dot(v_psi, v_psi) + dot(z2, i_z)
            b_psi += dot(v_psi, f_b) + dot(z2, tau)

            a_th = scale(y_a, -1.0)
            v_th = cross(a_th, rho3)
            i_a = _rod_times(k_rod, e_b, a_th)
            k_th = axpy(i_a, m_b, cross(rho, v_th))
            for r in range(3):
                _set_pair(a_mat, kt, r, m_b * v_th[r])
                _set_pair(a_mat, kt, 3 + r, dot(gax[r], k_th))
            _set_pair(a_mat, kt, kp, m_b * dot(v_psi, v_th) + dot(z2, i_a))
            a_mat[kt, kt] = m_b * dot(v_th, v_th) + dot(a_th, i_a)
            b_vec[kt] = dot(v_th, f_b) + dot(a_th, tau)

        for r in range(3):
            _set_pair(a_mat, kp, r, p_psi[r])
            _set_pair(a_mat, kp, 3 + r, dot(gax[r], k_psi))
        a_mat[kp, kp] = a_psi
        b_vec[kp] = b_psi

    for r in range(3):
        a_mat[r, r] = mass
        b_vec[r] = force[r]
        b_vec[3 + r] = dot(gax[r], moment)
        lever = cross(gax[r], first)
        for c in range(3):
            _set_pair(a_mat, c, 3 + r, lever[c])
        j_g = sym_times(comp_j, gax[r])
        for c in range(r, 3):
            _set_pair(a_mat, 3 + c, 3 + r, dot(gax[c], j_g))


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
        rho1 = rows_transpose_times(c_f, (hub_pos[i, 0], hub_pos[i, 1], hub_pos[i, 2]))
        hub_z = q[2] + rho1[2]
        v += p[P_HUB_MASS] * g * hub_z
        for n in range(n_blades):
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * math.pi, q[kp + 1 + n])
            v += p[P_BLADE_MASS] * g * (hub_z + r_h * e_a[2] + half * e_b[2])
    return v


@njit(cache=True)
def momenta(q, qd, p, hub_pos, frame_inertia, n_blades):
    """(linear momentum, angular momentum about O) of all bodies, inertial coordinates."""
    c_f, gax, w_f, al_f = frame_angular(q, qd)
    z2 = c_f[2]
    fi = frame_inertia
    i_body = ((fi[0, 0], fi[0, 1], fi[0, 2]), (fi[1, 0], fi[1, 1], fi[1, 2]),
              (fi[2, 0], fi[2, 1], fi[2, 2]))
    r_c = (q[0], q[1], q[2])
    v_c = (qd[0], qd[1], qd[2])
    lin = scale(v_c, p[P_FRAME_MASS])
    ang = add(cross(r_c, lin), _frame_inertia_times(c_f, i_body, w_f))
    r_h = p[P_HUB_RADIUS]
    blade_len = p[P_TIP_RADIUS] - r_h
    m_h, m_b = p[P_HUB_MASS], p[P_BLADE_MASS]
    for i in range(hub_pos.shape[0]):
        kp = coordinate_index(i, n_blades)
        rho1 = rows_transpose_times(c_f, (hub_pos[i, 0], hub_pos[i, 1], hub_pos[i, 2]))
        w_a = axpy(w_f, qd[kp], z2)
        v_hub = add(v_c, cross(w_f, rho1))
        lin = axpy(lin, m_h, v_hub)
        ang = add(ang, scale(cross(add(r_c, rho1), v_hub), m_h))
        ang = add(ang, _disc_times(m_h * r_h * r_h / 4.0, z2, w_a))
        for n in range(n_blades):
            kt = kp + 1 + n
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * math.pi, q[kt])
            rho2 = scale(e_a, r_h)
            rho3 = scale(e_b, 0.5 * blade_len)
            w_b = axpy(w_a, -qd[kt], y_a)
            v = add(v_hub, add(cross(w_a, rho2), cross(w_b, rho3)))
            lin = axpy(lin, m_b, v)
            ang = add(ang, scale(cross(add(r_c, add(rho1, add(rho2, rho3))), v), m_b))
            ang = add(ang, _rod_times(m_b * blade_len * blade_len / 12.0, e_b, w_b))
    return np.array(lin), np.array(ang)
