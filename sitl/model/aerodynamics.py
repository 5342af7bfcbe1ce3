"""Blade element momentum aerodynamics (compiled): section polar, Glauert inflow, blade loads.

Per element (Eq. rel_wind): the air velocity relative to the element, w = wind - v_element -
v_i z2, is resolved on the blade's chordwise axis y_b and normal z_b (radial flow neglected).
For the mirrored (lateral, sigma = -1) rotors the chordwise component changes sign before the
inflow angle phi = atan2(U_P, U_T) is formed, so both kinds of rotor see the same airfoil.
alpha = phi + theta_0. Lift is normal to w, drag along it.

Inflow [assumed]: one uniform induced velocity v_i per rotor along -z2, from Glauert's
T = 2 rho A v_i sqrt(V_par^2 + (V_perp - v_i)^2) solved together with the element thrust by
safeguarded Newton, seeded from the state alone so the result is a pure function of the state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import blade_axes, coordinate_index, cross, dot
from .packing import (N_OUT_PER_ROTOR, OUT_INFLOW_PASSES, OUT_ROTOR, P_CD0, P_CD1, P_CD2,
                      P_CHORD, P_CN_MAX, P_HUB_RADIUS, P_LIFT_SLOPE, P_PITCH, P_RHO, P_STALL,
                      P_STALL_WIDTH, P_TIP_RADIUS, R_AERO_POWER, R_HFORCE, R_INFLOW, R_MU,
                      R_OMEGA, R_THRUST, R_TORQUE)

INFLOW_TOLERANCE_M_S = 1e-10
INFLOW_MAX_PASSES = 40


@njit(cache=True)
def polar(alpha, p):
    """(C_l, C_d, dC_l/dalpha, dC_d/dalpha) of the section at alpha in (-pi, pi] [assumed].

    Attached flow (NACA 0012): C_l = a alpha, C_d = c0 + c1 alpha + c2 alpha^2. Past stall a flat
    plate: C_N = C_N,max sin(alpha), C_l = C_N cos(alpha), C_d = c0 + C_N sin(alpha). A C^2
    smootherstep in |alpha| over stall +- 2 widths blends the two, so the polar is smooth.
    """
    a = p[P_LIFT_SLOPE]
    cl_att = a * alpha
    cd_att = p[P_CD0] + p[P_CD1] * alpha + p[P_CD2] * alpha * alpha
    dcl_att = a
    dcd_att = p[P_CD1] + 2.0 * p[P_CD2] * alpha
    half = 2.0 * p[P_STALL_WIDTH]
    x = (abs(alpha) - (p[P_STALL] - half)) / (2.0 * half)
    if x <= 0.0:
        return cl_att, cd_att, dcl_att, dcd_att
    sa, ca = math.sin(alpha), math.cos(alpha)
    cn = p[P_CN_MAX] * sa
    cl_fp = cn * ca
    cd_fp = p[P_CD0] + cn * sa
    dcl_fp = p[P_CN_MAX] * (ca * ca - sa * sa)
    dcd_fp = 2.0 * p[P_CN_MAX] * sa * ca
    if x >= 1.0:
        return cl_fp, cd_fp, dcl_fp, dcd_fp
    s = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))  # weight of the flat plate
    ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / (2.0 * half) * (1.0 if alpha >= 0.0 else -1.0)
    cl = cl_att + s * (cl_fp - cl_att)
    cd = cd_att + s * (cd_fp - cd_att)
    dcl = dcl_att + s * (dcl_fp - dcl_att) + ds * (cl_fp - cl_att)
    dcd = dcd_att + s * (dcd_fp - dcd_att) + ds * (cd_fp - cd_att)
    return cl, cd, dcl, dcd


@njit(cache=True)
def wrap_angle(a):
    """a wrapped to (-pi, pi]."""
    while a > math.pi:
        a -= 2.0 * math.pi
    while a <= -math.pi:
        a += 2.0 * math.pi
    return a


@njit(cache=True)
def element_load(wy, wz, sigma, k_elem, p):
    """(F_y, F_z, dF_z/dw_z) on one element in blade axes; k_elem = rho c ds / 2.

    wy, wz: air velocity relative to the element on y_b, z_b (before mirroring).
    """
    wy_m = sigma * wy
    u2 = wy_m * wy_m + wz * wz
    if u2 == 0.0:
        return 0.0, 0.0, 0.0
    u = math.sqrt(u2)
    u_t = -wy_m
    phi = math.atan2(wz, u_t)
    alpha = wrap_angle(phi + p[P_PITCH])
    cl, cd, dcl, dcd = polar(alpha, p)
    fz = k_elem * u * (-cl * wy_m + cd * wz)
    fy = sigma * k_elem * u * (cl * wz + cd * wy_m)
    dphi = u_t / u2
    dfz = k_elem * ((wz / u) * (-cl * wy_m + cd * wz)
                    + u * (-dcl * dphi * wy_m + dcd * dphi * wz + cd))
    return fy, fz, dfz


@njit(cache=True)
def _thrust_pass(v, w0y, w0z, cos_theta, sigma, k_elem, n_blades, n_el, p):
    """Element thrust along z2 and its derivative with respect to the inflow v (N, N s/m)."""
    t = 0.0
    dt = 0.0
    for n in range(n_blades):
        ct = cos_theta[n]
        for e in range(n_el):
            fy, fz, dfz = element_load(w0y[n, e], w0z[n, e] - v * ct, sigma, k_elem[e], p)
            t += fz * ct
            dt -= dfz * ct * ct
    return t, dt


@njit(cache=True)
def _momentum_thrust(v, v_par, v_perp, rho_area):
    """Glauert's T(v) = 2 rho A v sqrt(V_par^2 + (V_perp - v)^2) and dT/dv."""
    s = math.sqrt(v_par * v_par + (v_perp - v) * (v_perp - v))
    if s == 0.0:
        return 0.0, 0.0
    return 2.0 * rho_area * v * s, 2.0 * rho_area * (s + v * (v - v_perp) / s)


@njit(cache=True)
def solve_inflow(w0y, w0z, cos_theta, sigma, k_elem, n_blades, n_el, v_par, v_perp, p):
    """Uniform induced velocity v_i (m/s) and the number of element passes it took.

    g(v) = T_elements(v) - T_momentum(v) decreases through its root; Newton steps are kept
    inside the bracket the iterates have found, bisecting when a step would leave it.
    Returns a negative pass count if it did not converge.
    """
    rho_area = p[P_RHO] * math.pi * p[P_TIP_RADIUS] ** 2
    if rho_area == 0.0:
        return 0.0, 0
    lo, hi = -math.inf, math.inf
    v = 0.0
    for it in range(1, INFLOW_MAX_PASSES + 1):
        t, dt = _thrust_pass(v, w0y, w0z, cos_theta, sigma, k_elem, n_blades, n_el, p)
        tm, dtm = _momentum_thrust(v, v_par, v_perp, rho_area)
        g = t - tm
        dg = dt - dtm
        if g > 0.0:
            lo = v
        else:
            hi = v
        step = -g / dg if dg < 0.0 else math.inf
        v_new = v + step
        if not (lo < v_new < hi):
            if math.isfinite(lo) and math.isfinite(hi):
                v_new = 0.5 * (lo + hi)
            else:
                scale = 1.0 + 2.0 * abs(v)
                v_new = v + scale if g > 0.0 else v - scale
        if abs(v_new - v) < INFLOW_TOLERANCE_M_S * (1.0 + abs(v)):
            return v, it
        v = v_new
    return v, -INFLOW_MAX_PASSES


@njit(cache=True)
def rotor_aero(i, q, qd, wind, c_f, w_f, p, hub_pos, spin, elem_s, elem_ds, n_blades,
               gen_force, out, elem_force):
    """Adds rotor i's aerodynamic generalized forces to gen_force; fills its outputs.

    elem_force (n_blades, n_el, 3) receives the inertial force on every element.
    """
    kp = coordinate_index(i, n_blades)
    sigma = spin[i]
    r_h = p[P_HUB_RADIUS]
    n_el = elem_s.shape[0]
    z2 = c_f[2]
    rho1 = c_f.T @ hub_pos[i]
    v_hub = qd[0:3] + cross(w_f, rho1)
    w_a = w_f + qd[kp] * z2
    rel_hub = wind - v_hub
    v_perp = dot(rel_hub, z2)
    in_plane = rel_hub - v_perp * z2
    v_par = math.sqrt(dot(in_plane, in_plane))

    k_elem = 0.5 * p[P_RHO] * p[P_CHORD] * elem_ds
    w0y = np.empty((n_blades, n_el))
    w0z = np.empty((n_blades, n_el))
    cos_theta = np.empty(n_blades)
    axes = np.empty((n_blades, 4, 3))
    for n in range(n_blades):
        kt = kp + 1 + n
        e_a, y_a, e_b, z_b = blade_axes(c_f, q[kp] + n * 0.5 * math.pi, q[kt])
        axes[n, 0], axes[n, 1], axes[n, 2], axes[n, 3] = e_a, y_a, e_b, z_b
        cos_theta[n] = math.cos(q[kt])
        w_b = w_a - qd[kt] * y_a
        v_hinge = v_hub + cross(w_a, r_h * e_a)
        base = wind - v_hinge
        spin_part = cross(w_b, e_b)  # element velocity = v_hinge + s * (w_b x e_b)
        for e in range(n_el):
            w0 = base - elem_s[e] * spin_part
            w0y[n, e] = dot(w0, y_a)
            w0z[n, e] = dot(w0, z_b)

    v_i, passes = solve_inflow(w0y, w0z, cos_theta, sigma, k_elem, n_blades, n_el,
                               v_par, v_perp, p)
    out[OUT_INFLOW_PASSES] += abs(passes)

    total_force = np.zeros(3)
    shaft_torque = 0.0
    for n in range(n_blades):
        e_a, y_a, e_b, z_b = axes[n, 0], axes[n, 1], axes[n, 2], axes[n, 3]
        fy_sum = fz_sum = sfy_sum = sfz_sum = 0.0
        for e in range(n_el):
            fy, fz, _ = element_load(w0y[n, e], w0z[n, e] - v_i * cos_theta[n], sigma,
                                     k_elem[e], p)
            elem_force[n, e] = fy * y_a + fz * z_b
            fy_sum += fy
            fz_sum += fz
            sfy_sum += elem_s[e] * fy
            sfz_sum += elem_s[e] * fz
        force = fy_sum * y_a + fz_sum * z_b
        moment = sfy_sum * z_b - sfz_sum * y_a  # about the hinge
        arm = rho1 + r_h * e_a
        moment_c = cross(arm, force) + moment  # about C
        gen_force[0:3] += force
        gen_force[3] += dot(c_f[0], moment_c)
        gen_force[4] += -math.sin(q[5]) * moment_c[0] + math.cos(q[5]) * moment_c[1]
        gen_force[5] += moment_c[2]
        tau = dot(z2, cross(r_h * e_a, force) + moment)
        gen_force[kp] += tau
        gen_force[kp + 1 + n] += sfz_sum
        total_force += force
        shaft_torque += tau

    thrust = dot(total_force, z2)
    base_out = OUT_ROTOR + i * N_OUT_PER_ROTOR
    out[base_out + R_OMEGA] = sigma * qd[kp]
    out[base_out + R_THRUST] = thrust
    out[base_out + R_TORQUE] = sigma * shaft_torque
    out[base_out + R_HFORCE] = dot(total_force, in_plane) / v_par if v_par > 0.0 else 0.0
    omega_abs = abs(qd[kp])
    out[base_out + R_MU] = v_par / (omega_abs * p[P_TIP_RADIUS]) if omega_abs > 1e-9 else math.inf
    out[base_out + R_INFLOW] = v_i
    out[base_out + R_AERO_POWER] = shaft_torque * qd[kp]
    return passes
