"""Rotation chain and rigid-body kinematics (compiled): the paper's Eq. (rot_mat) and (rot_seq).

All vectors here are inertial coordinates unless a name says otherwise. C_f = R_xi,x R_beta,y
R_chi,z maps inertial to frame coordinates; its rows are the frame axes x2, y2, z2. Blade n of a
rotor sits at azimuth psi + n pi/2 about z2 and flaps by -theta about the azimuth frame's y axis,
so its span axis is e_b = cos(theta) e_a + sin(theta) z2 (theta > 0 flaps up).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .vec3 import axpy, cross, rows_transpose_times, scale


@njit(cache=True)
def frame_rotation(xi, beta, chi):
    """C_f as a tuple of rows (x2, y2, z2): the frame axes in inertial coordinates."""
    cx, sx = math.cos(xi), math.sin(xi)
    cb, sb = math.cos(beta), math.sin(beta)
    cc, sc = math.cos(chi), math.sin(chi)
    return ((cb * cc, cb * sc, -sb),
            (-cx * sc + sx * sb * cc, cx * cc + sx * sb * sc, sx * cb),
            (sx * sc + cx * sb * cc, -sx * cc + cx * sb * sc, cx * cb))


@njit(cache=True)
def frame_angular(q, qd):
    """Frame attitude kinematics.

    Returns (C_f, G, omega_f, alpha_f): G = (x2, y1, Z) are the inertial axes of the xi, beta and
    chi rotations, so omega_f = xi_dot x2 + beta_dot y1 + chi_dot Z; alpha_f is the part of the
    angular acceleration free of second derivatives (the velocity product).
    """
    c_f = frame_rotation(q[3], q[4], q[5])
    cc, sc = math.cos(q[5]), math.sin(q[5])
    y1 = (-sc, cc, 0.0)
    g = (c_f[0], y1, (0.0, 0.0, 1.0))
    omega = axpy((0.0, 0.0, qd[5]), qd[3], c_f[0])
    omega = axpy(omega, qd[4], y1)
    z_cross_y1 = (-cc, -sc, 0.0)
    alpha = axpy(scale(z_cross_y1, qd[4] * qd[5]), qd[3], cross(omega, c_f[0]))
    return c_f, g, omega, alpha


@njit(cache=True)
def rotation_and_body_rate(q, qd):
    """C_f (rows x2, y2, z2) and omega_f in frame axes, as one (12,) array: C_f row by row, then
    the rate (the truth record's attitude; one array is one boxing, nested tuples are many)."""
    c_f, _, omega, _ = frame_angular(q, qd)
    c = np.array(c_f)
    out = np.empty(12)
    out[:9] = c.ravel()
    out[9:] = c @ np.array(omega)  # as numpy's matmul: the same bits as the uncompiled path
    return out


@njit(cache=True)
def blade_axes(c_f, azimuth, theta):
    """(e_a, y_a, e_b, z_b): azimuth direction, its in-plane normal, blade span and blade normal."""
    ca, sa = math.cos(azimuth), math.sin(azimuth)
    ct, st = math.cos(theta), math.sin(theta)
    e_a = axpy(scale(c_f[0], ca), sa, c_f[1])
    y_a = axpy(scale(c_f[0], -sa), ca, c_f[1])
    e_b = axpy(scale(e_a, ct), st, c_f[2])
    z_b = axpy(scale(e_a, -st), ct, c_f[2])
    return e_a, y_a, e_b, z_b


@njit(cache=True)
def all_blade_axes(c_f, q, n_rotors, n_blades):
    """(n_rotors, n_blades, 4, 3): e_a, y_a, e_b, z_b of every blade (see blade_axes).

    One sine and cosine per rotor azimuth: blade n sits a whole number of quarter turns on.
    """
    axes = np.empty((n_rotors, n_blades, 4, 3))
    for i in range(n_rotors):
        kp = coordinate_index(i, n_blades)
        ca, sa = math.cos(q[kp]), math.sin(q[kp])
        for n in range(n_blades):
            turns = n % 4
            if turns == 0:
                c, s = ca, sa
            elif turns == 1:
                c, s = -sa, ca
            elif turns == 2:
                c, s = -ca, -sa
            else:
                c, s = sa, -ca
            ct, st = math.cos(q[kp + 1 + n]), math.sin(q[kp + 1 + n])
            for r in range(3):
                e_a = c * c_f[0][r] + s * c_f[1][r]
                axes[i, n, 0, r] = e_a
                axes[i, n, 1, r] = -s * c_f[0][r] + c * c_f[1][r]
                axes[i, n, 2, r] = ct * e_a + st * c_f[2][r]
                axes[i, n, 3, r] = -st * e_a + ct * c_f[2][r]
    return axes


@njit(cache=True)
def axis(axes, i, n, k):
    """Axis k (0 e_a, 1 y_a, 2 e_b, 3 z_b) of blade n of rotor i, as a tuple."""
    return (axes[i, n, k, 0], axes[i, n, k, 1], axes[i, n, k, 2])


@njit(cache=True)
def coordinate_index(rotor, n_blades):
    """Index of rotor `rotor`'s azimuth psi in q; its blades' flaps follow it."""
    return 6 + rotor * (1 + n_blades)


@njit(cache=True)
def element_positions(q, hub_pos, hinge_radius, elem_s, n_blades):
    """Inertial positions (n_rotors, n_blades, n_el, 3) of every blade element's mid-point."""
    c_f = frame_rotation(q[3], q[4], q[5])
    n_rot, n_el = hub_pos.shape[0], elem_s.shape[0]
    out = np.empty((n_rot, n_blades, n_el, 3))
    for i in range(n_rot):
        k = coordinate_index(i, n_blades)
        rho = rows_transpose_times(c_f, (hub_pos[i, 0], hub_pos[i, 1], hub_pos[i, 2]))
        for n in range(n_blades):
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[k] + n * 0.5 * math.pi, q[k + 1 + n])
            hinge = axpy(rho, hinge_radius, e_a)
            for e in range(n_el):
                for r in range(3):
                    out[i, n, e, r] = q[r] + hinge[r] + elem_s[e] * e_b[r]
    return out
