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


@njit(cache=True)
def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def frame_rotation(xi, beta, chi):
    """C_f (3x3): inertial -> frame coordinates; rows are x2, y2, z2 in inertial coordinates."""
    cx, sx = math.cos(xi), math.sin(xi)
    cb, sb = math.cos(beta), math.sin(beta)
    cc, sc = math.cos(chi), math.sin(chi)
    c = np.empty((3, 3))
    c[0, 0], c[0, 1], c[0, 2] = cb * cc, cb * sc, -sb
    c[1, 0], c[1, 1], c[1, 2] = -cx * sc + sx * sb * cc, cx * cc + sx * sb * sc, sx * cb
    c[2, 0], c[2, 1], c[2, 2] = sx * sc + cx * sb * cc, -sx * cc + cx * sb * sc, cx * cb
    return c


@njit(cache=True)
def frame_angular(q, qd):
    """Frame attitude kinematics.

    Returns (C_f, G, omega_f, alpha_f): G's columns are the inertial axes of the xi, beta, chi
    rotations (x2, y1, Z), so omega_f = G @ [xi_dot, beta_dot, chi_dot]; alpha_f is the part of
    the angular acceleration that does not involve second derivatives (the velocity product).
    """
    c_f = frame_rotation(q[3], q[4], q[5])
    cc, sc = math.cos(q[5]), math.sin(q[5])
    g = np.empty((3, 3))
    g[:, 0] = c_f[0]
    g[0, 1], g[1, 1], g[2, 1] = -sc, cc, 0.0
    g[0, 2], g[1, 2], g[2, 2] = 0.0, 0.0, 1.0
    omega = g[:, 0] * qd[3] + g[:, 1] * qd[4] + g[:, 2] * qd[5]
    z_cross_y1 = np.array([-cc, -sc, 0.0])
    alpha = z_cross_y1 * (qd[4] * qd[5]) + cross(omega, g[:, 0]) * qd[3]
    return c_f, g, omega, alpha


@njit(cache=True)
def blade_axes(c_f, azimuth, theta):
    """(e_a, y_a, e_b, z_b): azimuth direction, its in-plane normal, blade span and blade normal."""
    ca, sa = math.cos(azimuth), math.sin(azimuth)
    ct, st = math.cos(theta), math.sin(theta)
    e_a = ca * c_f[0] + sa * c_f[1]
    y_a = -sa * c_f[0] + ca * c_f[1]
    e_b = ct * e_a + st * c_f[2]
    z_b = -st * e_a + ct * c_f[2]
    return e_a, y_a, e_b, z_b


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
        hub = q[0:3] + c_f.T @ hub_pos[i]
        for n in range(n_blades):
            e_a, y_a, e_b, z_b = blade_axes(c_f, q[k] + n * 0.5 * math.pi, q[k + 1 + n])
            for e in range(n_el):
                out[i, n, e] = hub + hinge_radius * e_a + elem_s[e] * e_b
    return out
