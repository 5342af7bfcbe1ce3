"""Blade element momentum aerodynamics (compiled): section polar, Glauert inflow, blade loads.

Per element (Eq. rel_wind): the air velocity relative to the element, w = wind - v_element -
v_i z2, is resolved on the blade's chordwise axis y_b and normal z_b (radial flow neglected).
For the mirrored (lateral, sigma = -1) rotors the chordwise component changes sign before the
inflow angle phi = atan2(U_P, U_T) is formed, so both kinds of rotor see the same airfoil.
alpha = phi + theta_0. Lift is normal to w, drag along it.

Inflow [assumed]: one uniform induced velocity v_i per rotor along -z2, from Glauert's
T = 2 rho A v_i sqrt(V_par^2 + (V_perp - v_i)^2) solved together with the element thrust by
safeguarded Newton, seeded from the state alone so the result is a pure function of the state.
Option (`inflow_model = "drees"`, docs/fidelity.md): Drees' linear inflow, v_i times
1 + k_x (r/R) cos psi_w + k_y (r/R) sin psi_w at each element (psi_w the blade's azimuth from
downstream, in its sense of rotation), k_x = 4/3 (1 - cos chi - 1.8 mu^2) / sin chi, k_y = -2 mu,
chi the wake skew angle atan2(mu, |lambda|) with lambda the net inflow ratio (see
drees_coefficients), evaluated at the seed inflow so the weights too are a function of the state;
v_i stays the disc's mean (the linear terms average to zero), balanced by Glauert's relation.

Wind [paper: uniform]: `wind` is the mean wind at the reference height (3,), or that mean and a
gust (6,). Under a wind profile the mean is scaled by the profile's factor at the hub (for the
inflow and mu) and at every element's own height (for its loads); the gust is added unscaled.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .kinematics import axis, coordinate_index
from .packing import (
    N_OUT_PER_ROTOR,
    OUT_INFLOW_PASSES,
    OUT_ROTOR,
    P_CD0,
    P_CD1,
    P_CD2,
    P_CHORD,
    P_CN_MAX,
    P_DRAG_AREA,
    P_HUB_RADIUS,
    P_INFLOW_MODEL,
    P_LIFT_SLOPE,
    P_PITCH,
    P_RHO,
    P_STALL,
    P_STALL_WIDTH,
    P_TIP_LOSS,
    P_TIP_RADIUS,
    P_WIND_PROFILE,
    P_WIND_REF_HEIGHT,
    P_WIND_SHEAR,
    P_WIND_Z0,
    R_AERO_POWER,
    R_HFORCE,
    R_INFLOW,
    R_MU,
    R_OMEGA,
    R_THRUST,
    R_TORQUE,
    WindProfile,
)
from .vec3 import add, axpy, cross, dot, rows_transpose_times, scale, sub

INFLOW_TAYLOR_STEP_M_S = 0.01  # see solve_inflow
INFLOW_MAX_PASSES = 40
POWER_LAW_MIN_HEIGHT_M = 0.01  # the power law is evaluated at no lower height
_POWER_LAW = int(WindProfile.POWER_LAW)
_LOG_LAW = int(WindProfile.LOG_LAW)


@njit(cache=True)
def wind_profile_factor(z, p):
    """Mean wind speed at height z (m) over the speed at the reference height z_ref.

    power law: (z / z_ref)^alpha; log law: ln(z / z0) / ln(z_ref / z0), 0 at and below z0;
    uniform: 1.
    """
    kind = int(p[P_WIND_PROFILE])
    z_ref = p[P_WIND_REF_HEIGHT]
    if kind == _POWER_LAW:
        return (max(z, POWER_LAW_MIN_HEIGHT_M) / z_ref) ** p[P_WIND_SHEAR]
    if kind == _LOG_LAW:
        z0 = p[P_WIND_Z0]
        return math.log(max(z, z0) / z0) / math.log(z_ref / z0)
    return 1.0


@njit(cache=True)
def _wind_at_hub(wind, z_hub, p):
    """(wind at the hub, mean wind at the reference height, profile factor at the hub)."""
    mean = (wind[0], wind[1], wind[2])
    if wind.shape[0] == 3 and int(p[P_WIND_PROFILE]) == 0:
        return mean, mean, 1.0
    f_hub = wind_profile_factor(z_hub, p)
    at_hub = scale(mean, f_hub)
    if wind.shape[0] == 6:
        at_hub = add(at_hub, (wind[3], wind[4], wind[5]))
    return at_hub, mean, f_hub


@njit(cache=True)
def polar(alpha, p):
    """(C_l, C_d, dC_l/dalpha, dC_d/dalpha, d2C_l/dalpha2, d2C_d/dalpha2) at alpha in (-pi, pi].

    Attached flow (NACA 0012) [assumed]: C_l = a alpha, C_d = c0 + c1 alpha + c2 alpha^2. Past
    stall a flat plate: C_N = C_N,max sin(alpha), C_l = C_N cos(alpha), C_d = c0 + C_N sin(alpha).
    A C^2 smootherstep in |alpha| over stall +- 2 widths blends the two, so the polar is smooth.
    """
    a = p[P_LIFT_SLOPE]
    cl_a = a * alpha
    cd_a = p[P_CD0] + p[P_CD1] * alpha + p[P_CD2] * alpha * alpha
    dcl_a = a
    dcd_a = p[P_CD1] + 2.0 * p[P_CD2] * alpha
    d2cd_a = 2.0 * p[P_CD2]
    half = 2.0 * p[P_STALL_WIDTH]
    x = (abs(alpha) - (p[P_STALL] - half)) / (2.0 * half)
    if x <= 0.0:
        return cl_a, cd_a, dcl_a, dcd_a, 0.0, d2cd_a
    cn = p[P_CN_MAX]
    s2, c2 = math.sin(2.0 * alpha), math.cos(2.0 * alpha)
    cl_f = 0.5 * cn * s2
    cd_f = p[P_CD0] + 0.5 * cn * (1.0 - c2)
    dcl_f = cn * c2
    dcd_f = cn * s2
    d2cl_f = -2.0 * cn * s2
    d2cd_f = 2.0 * cn * c2
    if x >= 1.0:
        return cl_f, cd_f, dcl_f, dcd_f, d2cl_f, d2cd_f
    scale_x = 1.0 / (2.0 * half)
    w = x * x * x * (10.0 + x * (-15.0 + 6.0 * x))  # weight of the flat plate
    dw = 30.0 * x * x * (1.0 - x) * (1.0 - x) * scale_x * (1.0 if alpha >= 0.0 else -1.0)
    d2w = 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) * scale_x * scale_x
    cl = cl_a + w * (cl_f - cl_a)
    cd = cd_a + w * (cd_f - cd_a)
    dcl = dcl_a + w * (dcl_f - dcl_a) + dw * (cl_f - cl_a)
    dcd = dcd_a + w * (dcd_f - dcd_a) + dw * (cd_f - cd_a)
    d2cl = w * d2cl_f + 2.0 * dw * (dcl_f - dcl_a) + d2w * (cl_f - cl_a)
    d2cd = d2cd_a + w * (d2cd_f - d2cd_a) + 2.0 * dw * (dcd_f - dcd_a) + d2w * (cd_f - cd_a)
    return cl, cd, dcl, dcd, d2cl, d2cd


@njit(cache=True, fastmath=True)
def element_load(wy, wz, sigma, k_elem, lift_w, p):
    """(F_y, F_z, dF_y, dF_z, d2F_y, d2F_z) on one element in blade axes, derivatives in w_z.

    wy, wz: air velocity relative to the element on y_b, z_b (before mirroring);
    k_elem = rho c ds / 2; lift_w the share of the element's lift kept (tip loss: 1 inboard of
    the effective radius B R, 0 outboard). Lift is normal to (wy, wz), drag along it.
    """
    y = sigma * wy
    u2 = y * y + wz * wz
    if u2 == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    u = math.sqrt(u2)
    u_t = -y
    alpha = math.atan2(wz, u_t) + p[P_PITCH]
    if alpha > math.pi:
        alpha -= 2.0 * math.pi
    elif alpha <= -math.pi:
        alpha += 2.0 * math.pi
    cl, cd, dcl, dcd, d2cl, d2cd = polar(alpha, p)
    if lift_w != 1.0:
        cl, dcl, d2cl = lift_w * cl, lift_w * dcl, lift_w * d2cl
    # Derivatives along w_z of u, phi and the coefficients.
    inv_u2 = 1.0 / u2
    du = wz / u
    d2u = y * y / (u * u2)
    dphi = u_t * inv_u2
    d2phi = -2.0 * u_t * wz * inv_u2 * inv_u2
    cl1, cd1 = dcl * dphi, dcd * dphi
    cl2 = d2cl * dphi * dphi + dcl * d2phi
    cd2 = d2cd * dphi * dphi + dcd * d2phi
    normal = cd * wz - cl * y
    normal1 = cd1 * wz + cd - cl1 * y
    normal2 = cd2 * wz + 2.0 * cd1 - cl2 * y
    chord = cl * wz + cd * y
    chord1 = cl1 * wz + cl + cd1 * y
    chord2 = cl2 * wz + 2.0 * cl1 + cd2 * y
    ks = sigma * k_elem
    fz = k_elem * u * normal
    fy = ks * u * chord
    dfz = k_elem * (du * normal + u * normal1)
    dfy = ks * (du * chord + u * chord1)
    d2fz = k_elem * (d2u * normal + 2.0 * du * normal1 + u * normal2)
    d2fy = ks * (d2u * chord + 2.0 * du * chord1 + u * chord2)
    return fy, fz, dfy, dfz, d2fy, d2fz


@njit(cache=True)
def _element_pass(v, w0y, w0z, cos_theta, inflow_w, sigma, k_elem, lift_w, elem_s, n_blades,
                  p, sums, elem_f):
    """Loads at inflow v and their first two derivatives in v.

    inflow_w[n, e]: the element's share of v (1 everywhere for uniform inflow); the stored
    derivatives in w_z are weighted by it (once for the first, twice for the second), so that
    a step dv moves every element's w_z by -dv cos_theta inflow_w (see _shift_loads).

    Returns (T, dT/dv, d2T/dv2) of the thrust along z2. Fills sums[n, 0:12]: for each of
    (sum F_y, sum F_z, sum s F_y, sum s F_z) its value, then its first, then its second
    derivative in w_z; elem_f[n, e, 0:6] holds (F_y, F_z) and their derivatives per element
    unless elem_f has no element axis (shape (n_blades, 0, 6)): the hot path needs only sums.
    The pass that converges the inflow thus also delivers the loads.
    """
    keep = elem_f.shape[1] > 0
    t = dt = d2t = 0.0
    n_el = elem_s.shape[0]
    for n in range(n_blades):
        ct = cos_theta[n]
        acc = sums[n]
        acc[:] = 0.0
        for e in range(n_el):
            g = inflow_w[n, e]
            f = element_load(w0y[n, e], w0z[n, e] - v * ct * g, sigma, k_elem[e], lift_w[e], p)
            s = elem_s[e]
            for order in range(3):
                weight = 1.0 if order == 0 else (g if order == 1 else g * g)
                fy, fz = weight * f[2 * order], weight * f[2 * order + 1]
                if keep:
                    elem_f[n, e, 2 * order] = fy
                    elem_f[n, e, 2 * order + 1] = fz
                acc[4 * order] += fy
                acc[4 * order + 1] += fz
                acc[4 * order + 2] += s * fy
                acc[4 * order + 3] += s * fz
        t += acc[1] * ct
        dt -= acc[5] * ct * ct
        d2t += acc[9] * ct * ct * ct
    return t, dt, d2t


@njit(cache=True)
def _momentum_thrust(v, v_par, v_perp, rho_area):
    """Glauert's T(v) = 2 rho A v sqrt(V_par^2 + (V_perp - v)^2) and dT/dv."""
    s = math.sqrt(v_par * v_par + (v_perp - v) * (v_perp - v))
    if s == 0.0:
        return 0.0, 0.0
    return 2.0 * rho_area * v * s, 2.0 * rho_area * (s + v * (v - v_perp) / s)


@njit(cache=True)
def _momentum_root(t0, dt0, d2t0, v0, v_par, v_perp, rho_area):
    """Root v of t0 + dt0 (v - v0) + d2t0 (v - v0)^2 / 2 = T_momentum(v), by Newton from v0.

    The element thrust enters as its Taylor model at v0; the cheap momentum side is exact.
    Returns NaN if the model has no decreasing root near v0.
    """
    v = v0
    for _ in range(30):
        dv = v - v0
        tm, dtm = _momentum_thrust(v, v_par, v_perp, rho_area)
        h = t0 + dv * (dt0 + 0.5 * d2t0 * dv) - tm
        dh = dt0 + d2t0 * dv - dtm
        if not dh < 0.0:
            return math.nan
        step = h / dh
        v -= step
        if abs(step) < 1e-13 * (1.0 + abs(v)):
            return v
    return v


@njit(cache=True)
def seed_inflow(omega, v_par, v_perp, n_blades, p):
    """A state-only first guess of v_i: classical uniform-inflow rotor theory.

    C_T = (sigma a / 2) [theta_0 (1/3 + mu^2/2) + lambda/2] with lambda = (V_perp - v)/(Omega R),
    solved with Glauert's momentum relation. Typically within a few percent of the BEMT value.
    """
    tip = p[P_TIP_RADIUS]
    rho_area = p[P_RHO] * math.pi * tip * tip
    tip_speed = abs(omega) * tip
    if tip_speed < 1.0 or rho_area == 0.0:
        return 0.0
    solidity = n_blades * p[P_CHORD] / (math.pi * tip)
    mu = v_par / tip_speed
    k = 0.5 * rho_area * p[P_LIFT_SLOPE] * solidity * tip_speed * tip_speed
    t_a = k * (p[P_PITCH] * (1.0 / 3.0 + 0.5 * mu * mu) + 0.5 * v_perp / tip_speed)
    v = _momentum_root(t_a, -0.5 * k / tip_speed, 0.0, 0.0, v_par, v_perp, rho_area)
    return v if math.isfinite(v) else 0.0


@njit(cache=True)
def drees_coefficients(v_par, v_perp, v, tip_speed):
    """(k_x, k_y) of Drees' linear inflow at induced velocity v: k_x = 4/3 (1 - cos chi -
    1.8 mu^2) / sin chi, k_y = -2 mu, with the wake skew angle chi = atan2(mu, |lambda|),
    lambda = (v - V_perp) / (Omega R) the net inflow ratio. Drees fitted helicopters, whose
    net flow goes down through the disc; an autorotating rotor's goes up, and its wake skews
    from the disc's normal on the wake's side: |lambda| measures the skew from that side, so
    chi stays in [0, 90] deg and k_x finite (0 at mu = 0). Needs mu > 0."""
    mu = v_par / tip_speed
    chi = math.atan2(mu, abs(v - v_perp) / tip_speed)
    return 4.0 / 3.0 * (1.0 - math.cos(chi) - 1.8 * mu * mu) / math.sin(chi), -2.0 * mu


@njit(cache=True)
def _shift_loads(dv, cos_theta, n_blades, sums, elem_f):
    """Carries the last pass's loads to v + dv by their second-order Taylor series."""
    for n in range(n_blades):
        dwz = -dv * cos_theta[n]
        half_sq = 0.5 * dwz * dwz
        for j in range(4):
            sums[n, j] += dwz * sums[n, 4 + j] + half_sq * sums[n, 8 + j]
        for e in range(elem_f.shape[1]):
            for j in range(2):
                elem_f[n, e, j] += dwz * elem_f[n, e, 2 + j] + half_sq * elem_f[n, e, 4 + j]


@njit(cache=True)
def solve_inflow(w0y, w0z, cos_theta, inflow_w, sigma, k_elem, lift_w, elem_s, n_blades, v_seed,
                 v_par, v_perp, p, sums, elem_f, taylor_step):
    """Uniform induced velocity v_i (m/s) and the number of element passes it took.

    g(v) = T_elements(v) - T_momentum(v) decreases through its root. A pass gives the element
    thrust and its first two derivatives in v; the momentum relation is then solved exactly
    against that quadratic model. When the resulting step is below `taylor_step` the loads of
    the pass are carried to the root by their own second-order Taylor series: the error is third
    order, (step / element speed)^3 relative, below 1e-9 for the default 0.01 m/s, and one pass
    per rotor usually suffices from the state-only seed. Otherwise the step is taken (kept inside
    the bracket found so far, bisecting when it would leave it) and another pass made. Returns a
    negative pass count if it did not converge.
    """
    rho_area = p[P_RHO] * math.pi * p[P_TIP_RADIUS] ** 2
    lo, hi = -math.inf, math.inf
    v = v_seed
    for it in range(1, INFLOW_MAX_PASSES + 1):
        t, dt, d2t = _element_pass(v, w0y, w0z, cos_theta, inflow_w, sigma, k_elem, lift_w,
                                   elem_s, n_blades, p, sums, elem_f)
        if rho_area == 0.0:
            return 0.0, it
        g = t - _momentum_thrust(v, v_par, v_perp, rho_area)[0]
        if g == 0.0:
            return v, it
        if g > 0.0:
            lo = v
        else:
            hi = v
        v_new = _momentum_root(t, dt, d2t, v, v_par, v_perp, rho_area)
        if lo <= v_new <= hi:
            if abs(v_new - v) <= taylor_step:
                _shift_loads(v_new - v, cos_theta, n_blades, sums, elem_f)
                return v_new, it
        elif math.isfinite(lo) and math.isfinite(hi):
            v_new = 0.5 * (lo + hi)
        else:
            v_new = v + (1.0 + 2.0 * abs(v)) * (1.0 if g > 0.0 else -1.0)
        v = v_new
    return v, -INFLOW_MAX_PASSES


@njit(cache=True)
def tip_loss_weights(elem_s, p):
    """Per element, the share of its span inboard of Prandtl's effective radius B R (the lift
    outboard is lost); all ones without tip loss (B = 1)."""
    n_el = elem_s.shape[0]
    weights = np.ones(n_el)
    b_radius = p[P_TIP_LOSS] * p[P_TIP_RADIUS]
    if p[P_TIP_LOSS] >= 1.0:
        return weights
    width = 2.0 * elem_s[0]  # equal elements from the hinge
    for e in range(n_el):
        inner = p[P_HUB_RADIUS] + elem_s[e] - 0.5 * width
        weights[e] = min(1.0, max(0.0, (b_radius - inner) / width))
    return weights


@njit(cache=True)
def parasite_drag(q, qd, wind, p, gen_force):
    """Adds the frame and hub drag 0.5 rho C_D S |w| w at C (w: the air relative to C) to
    gen_force[0:3]; C is where the force acts, so it has no moment."""
    mean = (wind[0], wind[1], wind[2])
    air = scale(mean, wind_profile_factor(q[2], p))
    if wind.shape[0] == 6:
        air = add(air, (wind[3], wind[4], wind[5]))
    w = sub(air, (qd[0], qd[1], qd[2]))
    k = 0.5 * p[P_RHO] * p[P_DRAG_AREA] * math.sqrt(dot(w, w))
    for r in range(3):
        gen_force[r] += k * w[r]


@njit(cache=True)
def _add_shear(w0y, w0z, mean_wind, f_hub, z_hinge, e_b, y_a, z_b, elem_s, p):
    """Adds to one blade's element winds the profile's mean wind at the element's own height
    less the hub's (which rel_hub already holds)."""
    my, mz = dot(mean_wind, y_a), dot(mean_wind, z_b)
    for e in range(elem_s.shape[0]):
        df = wind_profile_factor(z_hinge + elem_s[e] * e_b[2], p) - f_hub
        w0y[e] += df * my
        w0z[e] += df * mz


@njit(cache=True)
def rotor_aero(i, z_c, qd, wind, c_f, gax, w_f, axes, p, hub_pos, spin, elem_s, elem_ds,
               n_blades, gen_force, out, elem_force):
    """Adds rotor i's aerodynamic generalized forces to gen_force; fills its outputs.

    z_c: the height of C (the wind profile's argument, with each element's offset from C).
    elem_force (n_blades, n_el, 3) receives the inertial force on every element (pass an empty
    element axis to skip that work). Loads are
    summed per blade (force and moment about the hinge) before projection, which is exact.
    """
    kp = coordinate_index(i, n_blades)
    sigma = spin[i]
    r_h = p[P_HUB_RADIUS]
    n_el = elem_s.shape[0]
    z2 = c_f[2]
    rho1 = rows_transpose_times(c_f, (hub_pos[i, 0], hub_pos[i, 1], hub_pos[i, 2]))
    v_hub = add((qd[0], qd[1], qd[2]), cross(w_f, rho1))
    w_a = axpy(w_f, qd[kp], z2)
    hub_wind, mean_wind, f_hub = _wind_at_hub(wind, z_c + rho1[2], p)
    profiled = int(p[P_WIND_PROFILE]) != 0
    rel_hub = sub(hub_wind, v_hub)
    v_perp = dot(rel_hub, z2)
    in_plane = axpy(rel_hub, -v_perp, z2)
    v_par = math.sqrt(dot(in_plane, in_plane))

    k_elem = 0.5 * p[P_RHO] * p[P_CHORD] * elem_ds
    v_seed = seed_inflow(qd[kp], v_par, v_perp, n_blades, p)
    inflow_w = np.ones((n_blades, n_el))
    drees = p[P_INFLOW_MODEL] != 0.0 and v_par > 0.0 and abs(qd[kp]) > 1e-9
    if drees:
        k_x, k_y = drees_coefficients(v_par, v_perp, v_seed, abs(qd[kp]) * p[P_TIP_RADIUS])
        downstream = scale(in_plane, 1.0 / v_par)  # where the air goes past the hub
        spin_axis = scale(z2, 1.0 if qd[kp] > 0.0 else -1.0)
    w0y = np.empty((n_blades, n_el))
    w0z = np.empty((n_blades, n_el))
    cos_theta = np.empty(n_blades)
    for n in range(n_blades):
        kt = kp + 1 + n
        e_a, y_a, e_b, z_b = axis(axes, i, n, 0), axis(axes, i, n, 1), axis(axes, i, n, 2), \
            axis(axes, i, n, 3)
        cos_theta[n] = dot(z_b, z2)
        w_b = axpy(w_a, -qd[kt], y_a)
        base = sub(rel_hub, cross(w_a, scale(e_a, r_h)))  # air relative to the hinge
        spin_part = cross(w_b, e_b)  # element velocity = hinge velocity + s (w_b x e_b)
        by, bz = dot(base, y_a), dot(base, z_b)
        sy, sz = dot(spin_part, y_a), dot(spin_part, z_b)
        for e in range(n_el):
            w0y[n, e] = by - elem_s[e] * sy
            w0z[n, e] = bz - elem_s[e] * sz
        if profiled:
            _add_shear(w0y[n], w0z[n], mean_wind, f_hub, z_c + rho1[2] + r_h * e_a[2], e_b,
                       y_a, z_b, elem_s, p)
        if drees:
            cos_psi = dot(e_a, downstream)
            sin_psi = dot(cross(downstream, e_a), spin_axis)
            for e in range(n_el):
                radius = (r_h + elem_s[e]) / p[P_TIP_RADIUS]
                inflow_w[n, e] = 1.0 + radius * (k_x * cos_psi + k_y * sin_psi)

    sums = np.empty((n_blades, 12))
    elem_f = np.empty((n_blades, elem_force.shape[1], 6))
    v_i, passes = solve_inflow(w0y, w0z, cos_theta, inflow_w, sigma, k_elem,
                               tip_loss_weights(elem_s, p), elem_s, n_blades, v_seed,
                               v_par, v_perp, p, sums, elem_f, INFLOW_TAYLOR_STEP_M_S)
    out[OUT_INFLOW_PASSES] += abs(passes)

    total_force = (0.0, 0.0, 0.0)
    shaft_torque = 0.0
    moment_sum = (0.0, 0.0, 0.0)
    for n in range(n_blades):
        e_a, y_a, z_b = axis(axes, i, n, 0), axis(axes, i, n, 1), axis(axes, i, n, 3)
        fy_sum, fz_sum, sfy_sum, sfz_sum = sums[n, 0], sums[n, 1], sums[n, 2], sums[n, 3]
        for e in range(elem_force.shape[1]):
            for r in range(3):
                elem_force[n, e, r] = elem_f[n, e, 0] * y_a[r] + elem_f[n, e, 1] * z_b[r]
        force = axpy(scale(y_a, fy_sum), fz_sum, z_b)
        moment = axpy(scale(z_b, sfy_sum), -sfz_sum, y_a)  # about the hinge
        hinge_moment = add(cross(scale(e_a, r_h), force), moment)  # about the hub centre
        tau = dot(z2, hinge_moment)
        gen_force[kp] += tau
        gen_force[kp + 1 + n] += sfz_sum
        total_force = add(total_force, force)
        moment_sum = add(moment_sum, add(cross(rho1, force), hinge_moment))
        shaft_torque += tau
    for r in range(3):
        gen_force[r] += total_force[r]
        gen_force[3 + r] += dot(gax[r], moment_sum)

    base_out = OUT_ROTOR + i * N_OUT_PER_ROTOR
    out[base_out + R_OMEGA] = sigma * qd[kp]
    out[base_out + R_THRUST] = dot(total_force, z2)
    out[base_out + R_TORQUE] = sigma * shaft_torque
    out[base_out + R_HFORCE] = dot(total_force, in_plane) / v_par if v_par > 0.0 else 0.0
    omega_abs = abs(qd[kp])
    out[base_out + R_MU] = v_par / (omega_abs * p[P_TIP_RADIUS]) if omega_abs > 1e-9 else math.inf
    out[base_out + R_INFLOW] = v_i
    out[base_out + R_AERO_POWER] = shaft_torque * qd[kp]
    return passes
