"""Elastic catenary tether between a ground anchor O and the vehicle point C.

Frame: Z up, anchor at the origin on flat, frictionless ground.  The tether
(unstretched length L [m], weight per unit length w [N/m], axial stiffness
EA [N]) ends at C, which lies a horizontal distance l_p [m] from O at height
z_c [m].  The unknowns are the tension components at C: H [N] (horizontal,
>= 0) and V [N] (vertical, positive when the tether pulls C down).

Regimes (the :class:`CatenaryCode` returned by :func:`catenary_hv`), each
continuous with its neighbours:

* SUSPENDED (0)  -- the whole tether is in the air; the anchor-end vertical
  tension Vb = V - w L is >= 0.
* TOUCHDOWN (1)  -- a length L_g = L - V/w lies on the ground.
* SLACK_PILE (2) -- H = 0: the tether hangs vertically below C onto a slack
  heap on the ground (C close to the anchor, plenty of tether).
* VERTICAL (3)   -- l_p == 0 and the tether is fully lifted and stretched.

Negative codes are errors: ERROR_BELOW_GROUND (-1) vehicle below the ground,
ERROR_NOT_CONVERGED (-2) Newton did not converge, ERROR_INVALID_INPUT (-3).
The njit core never raises; the Python layer (:func:`solve_catenary`) turns
error codes into :class:`TetherError`.
"""

import math
from dataclasses import dataclass
from enum import IntEnum
from types import MappingProxyType

import numba
import numpy as np


class CatenaryCode(IntEnum):
    """What :func:`catenary_hv` found: a regime (>= 0) or why it failed (< 0).

    Numba compiles members to int64 constants, but casts them to float only
    through ``code.value`` (e.g. to store one in a float array).
    """

    SUSPENDED = 0
    TOUCHDOWN = 1
    SLACK_PILE = 2
    VERTICAL = 3
    ERROR_BELOW_GROUND = -1
    ERROR_NOT_CONVERGED = -2
    ERROR_INVALID_INPUT = -3


REGIME_NAMES = MappingProxyType({
    CatenaryCode.SUSPENDED: "suspended",
    CatenaryCode.TOUCHDOWN: "touchdown",
    CatenaryCode.SLACK_PILE: "slack pile",
    CatenaryCode.VERTICAL: "vertical",
    CatenaryCode.ERROR_BELOW_GROUND: "error: below ground",
    CatenaryCode.ERROR_NOT_CONVERGED: "error: not converged",
    CatenaryCode.ERROR_INVALID_INPUT: "error: invalid input",
})

# error_model="numpy": a stray division by zero yields inf/nan (caught by the
# convergence checks) instead of raising inside the simulator's hot loop.
_njit = numba.njit(cache=True, error_model="numpy")

MAX_NEWTON_ITERATIONS = 50
MAX_BACKTRACKS = 30
RESIDUAL_TOLERANCE_M = 1e-9
ROUNDING_FACTOR = 8.0 * 2.220446049250313e-16  # a few ulps
STEEP_LIFT_RATIO = 0.5  # V/H above which the shallow-lift seed is poor
NEAR_VERTICAL_RATIO = 0.05  # l_p / z_c below which H << V is assumed
DEEP_SAG_PARAMETER = 0.5  # w l_p / (2 H) above which the parabola seed is poor


# --------------------------------------------------------------------------
# Closed-form pieces
# --------------------------------------------------------------------------

@_njit
def hanging_length(z_c, w, EA):
    """Unstretched length [m] of tether hanging vertically from height z_c [m].

    Root of z_c = L_s + w L_s^2 / (2 EA), written without cancellation.
    """
    return 2.0 * z_c / (1.0 + math.sqrt(1.0 + 2.0 * z_c * w / EA))


@_njit
def _asinh_difference(H, a, b):
    """asinh(a/H) - asinh(b/H) for H > 0 and a >= b, without cancellation."""
    if b >= 0.0 or a <= 0.0:
        if a <= 0.0:  # asinh is odd: mirror into the positive half
            a, b = -b, -a
        Ta = math.hypot(H, a)
        Tb = math.hypot(H, b)
        # log((a + Ta) / (b + Tb)) with the ratio's excess over 1 in closed form
        excess = (a - b) * (1.0 + (a + b) / (Ta + Tb)) / (b + Tb)
        return math.log1p(excess)
    return math.asinh(a / H) - math.asinh(b / H)  # opposite signs: no cancellation


@_njit
def _suspended_equations(H, V, l_p, z_c, L, w, EA):
    """Residuals [m] and compliance [m/N] of the fully suspended regime.

    Returns (r_l, r_z, dl_dH, dl_dV, dz_dV); dz_dH equals dl_dV.
    """
    Vb = V - w * L
    T = math.hypot(H, V)
    Tb = math.hypot(H, Vb)
    asinh_diff = _asinh_difference(H, V, Vb)
    l_model = H * asinh_diff / w + H * L / EA
    # (T - Tb) / w rewritten as L (V + Vb) / (T + Tb), exact for any H >= 0
    z_model = L * (V + Vb) / (T + Tb) + (V * L - 0.5 * w * L * L) / EA
    dl_dH = (asinh_diff - V / T + Vb / Tb) / w + L / EA
    dl_dV = (H / T - H / Tb) / w
    dz_dV = (V / T - Vb / Tb) / w + L / EA
    return l_model - l_p, z_model - z_c, dl_dH, dl_dV, dz_dV


@_njit
def _touchdown_equations(H, V, l_p, z_c, L, w, EA):
    """Residuals [m] and compliance [m/N] of the touchdown regime.

    Uses l_p = L + H L/EA + (H asinh(V/H) - V)/w, algebraically equal to
    L_g (1 + H/EA) + (H/w) asinh(V/H) + H V/(w EA) with L_g = L - V/w.
    Returns (r_l, r_z, dl_dH, dl_dV, dz_dV); dz_dH equals dl_dV.
    """
    T = math.hypot(H, V)
    asinh_ratio = math.asinh(V / H)
    l_model = L + H * L / EA + (H * asinh_ratio - V) / w
    # (T - H) / w written as V^2 / (w (T + H)): no cancellation for small V/H
    z_model = V * V / (w * (T + H)) + V * V / (2.0 * w * EA)
    dl_dH = (asinh_ratio - V / T) / w + L / EA
    dl_dV = -V * V / (w * T * (T + H))
    dz_dV = V / (w * T) + V / (w * EA)
    return l_model - l_p, z_model - z_c, dl_dH, dl_dV, dz_dV


@_njit
def _regime_equations(regime, H, V, l_p, z_c, L, w, EA):
    if regime == CatenaryCode.SUSPENDED:
        return _suspended_equations(H, V, l_p, z_c, L, w, EA)
    return _touchdown_equations(H, V, l_p, z_c, L, w, EA)


@_njit
def _classify(l_p, z_c, L, w, EA):
    """Regime code for a valid geometry, decided in closed form."""
    L_s = hanging_length(z_c, w, EA)
    if L_s <= L and l_p <= L - L_s:
        return CatenaryCode.SLACK_PILE
    if l_p == 0.0:
        return CatenaryCode.VERTICAL
    # On the suspended/touchdown boundary Vb = 0 (V = w L).  There
    # z_c = (sqrt(H^2 + w^2 L^2) - H)/w + w L^2/(2 EA) gives H_b in closed
    # form; suspended iff l_p reaches at least the boundary span l_b(H_b).
    a = z_c - 0.5 * w * L * L / EA
    if a >= L:
        return CatenaryCode.SUSPENDED
    if a <= 0.0:
        return CatenaryCode.TOUCHDOWN
    u = 2.0 * a * L / ((L - a) * (L + a))  # = w L / H_b, overflow-free
    l_boundary = L * (math.asinh(u) / u + w * L / (u * EA))
    if l_p >= l_boundary:
        return CatenaryCode.SUSPENDED
    return CatenaryCode.TOUCHDOWN


# --------------------------------------------------------------------------
# Seeds (functions of the inputs only)
# --------------------------------------------------------------------------

@_njit
def _positive_cubic_root(c3, c2, c0, upper):
    """Positive root of c3 x^3 + c2 x^2 - c0 (c3, c0 > 0), Newton from above.

    ``upper`` must bound the root from above in the convex part of the cubic,
    so the iteration decreases monotonically onto the root.
    """
    x = upper
    for _ in range(30):
        f = (c3 * x + c2) * x * x - c0
        step = f / ((3.0 * c3 * x + 2.0 * c2) * x)
        x -= step
        if abs(step) <= 1e-6 * x:
            break
    return x


@_njit
def _suspended_seed(l_p, z_c, L, w, EA):
    """(H, V) estimate for the suspended regime.

    Default: a stretched, inclined parabola.  Sag lengthens the chord D by
    w^2 l_p^4 / (24 H^2 D); stretch under the chord tension H D / l_p
    lengthens the tether by L H D / (l_p EA).  Equating gives
    (L k) H^3 + (L - D) H^2 - c = 0 with k = D / (l_p EA).  Nearly vertical
    and deeply sagging tethers get their own estimates.
    """
    if l_p < NEAR_VERTICAL_RATIO * z_c:
        # the near-vertical model needs any slack to fit in a kink at the
        # anchor: the height deficit must dwarf the parabolic l_p^2 / (2 L)
        deficit = L + 0.5 * w * L * L / EA - z_c
        if deficit <= 0.0 or l_p * l_p < 0.2 * L * deficit:
            return _near_vertical_seed(l_p, z_c, L, w, EA)
    D = math.hypot(l_p, z_c)
    k = D / (l_p * EA)
    c = w * w * l_p ** 4 / (24.0 * D)
    Lk = L * k
    cubic_scale = (c / Lk) ** (1.0 / 3.0)
    if L > D:
        upper = min(math.sqrt(c / (L - D)), cubic_scale)
    else:
        upper = (D - L) / Lk + cubic_scale
    H = _positive_cubic_root(Lk, L - D, c, upper)
    V = H * z_c / l_p + 0.5 * w * L
    if w * l_p > 2.0 * DEEP_SAG_PARAMETER * H:
        return _deep_sag_seed(l_p, z_c, L, w, EA, H, V)
    return H, V


@_njit
def _near_vertical_seed(l_p, z_c, L, w, EA):
    """(H, V) estimate for a nearly vertical suspended tether (H << V).

    Only the anchor end may bend.  With u = Vb + sqrt(H^2 + Vb^2) > 0 and
    T ~ V, the regime's equations reduce to
      l_p = H [log(1 + 2 w L / u) / w + L / EA]
      z_c - L_hang = Vb L / EA - H^2 k (1/u + 1/(2 V)),  k = L / (V + Vb),
    with L_hang = L + w L^2 / (2 EA).  H depends only logarithmically on u,
    so alternating the two converges quickly.
    """
    L_EA = L / EA
    excess = z_c - L - 0.5 * w * L * L_EA  # height above the hanging length
    Vb = max(excess / L_EA, 0.0)
    u = 2.0 * Vb if Vb > 0.0 else w * L
    H = 0.0
    for _ in range(4):
        V = w * L + Vb
        H = l_p / (math.log1p(2.0 * w * L / u) / w + L_EA)
        k = L / (V + Vb)
        # quadratic (L_EA/2) u^2 - b u - c = 0 for u > 0, cancellation-free
        b = excess + H * H * k / (2.0 * V)
        c = H * H * (0.5 * L_EA + k)
        root = math.sqrt(b * b + 2.0 * L_EA * c)
        u = (b + root) / L_EA if b > 0.0 else 2.0 * c / (root - b)
        Vb = 0.5 * (u - H * H / u)
    return H, w * L + Vb


@_njit
def _deep_sag_seed(l_p, z_c, L, w, EA, H_guess, V_guess):
    """(H, V) estimate from the inextensible catenary, for deep sag.

    A catenary of arc length S over span l_p and rise z_c satisfies
    sqrt(S^2 - z_c^2) / l_p = sinh(y) / y with y = w l_p / (2 H), and then
    V = (w/2)(S + z_c coth y).  S is L stretched by the guessed mid tension.
    """
    mid_tension = math.hypot(H_guess, V_guess - 0.5 * w * L)
    S = L * (1.0 + mid_tension / EA)
    if S <= math.hypot(l_p, z_c):
        return H_guess, V_guess
    rho = math.sqrt((S - z_c) * (S + z_c)) / l_p
    if rho < 3.0:
        y = math.sqrt(6.0 * (rho - 1.0))
    else:
        y = math.log(2.0 * rho) + math.log(math.log(2.0 * rho))
    for _ in range(3):  # Newton on log(sinh(y) / y) = log(rho)
        y -= (math.log(math.sinh(y) / y) - math.log(rho)) / (1.0 / math.tanh(y) - 1.0 / y)
    return 0.5 * w * l_p / y, 0.5 * w * (S + z_c / math.tanh(y))


@_njit
def _touchdown_seed(l_p, z_c, L, w, EA):
    """(H, V) estimate for the touchdown regime (shallow-lift limit).

    With the lifted arc's angle t small, L - l_p + L H/EA ~ (H/w) t^3/6 and
    z_c ~ (H/w) t^2/2, a cubic in q = sqrt(H).
    """
    c0 = (2.0 * z_c * w) ** 1.5 / (6.0 * w)
    c3 = L / EA
    c1 = L - l_p
    # c3 q^3 + c1 q - c0 = 0 is convex for q > 0: Newton from an upper bound
    q = (c0 / c3) ** (1.0 / 3.0)
    if c1 > 0.0:
        q = min(q, c0 / c1)
    else:
        q += math.sqrt(-c1 / c3)
    for _ in range(30):
        f = (c3 * q * q + c1) * q - c0
        step = f / (3.0 * c3 * q * q + c1)
        q -= step
        if abs(step) <= 1e-6 * q:
            break
    H = q * q
    V = math.sqrt(2.0 * z_c * w * H)
    if V > STEEP_LIFT_RATIO * H:
        H, V = _steep_touchdown_seed(l_p, z_c, L, w, EA, H)
    return H, min(V, w * L)


@_njit
def _steep_touchdown_seed(l_p, z_c, L, w, EA, H_guess):
    """(H, V) estimate from the inextensible lifted arc, for steep lifts.

    An arc rising at angle atan(sinh t) at C satisfies
    (L_stretched - l_p) / z_c = r(t) = (sinh t - t) / (cosh t - 1), which is
    close to tanh(t/3); for large t, 1 - r ~ 2 (t - 1) exp(-t) refines it.
    """
    r = (L - l_p + L * H_guess / EA) / z_c
    r = min(max(r, 1e-6), 1.0 - 1e-15)
    t = 3.0 * math.atanh(r)
    if t > 3.0:
        for _ in range(2):
            t = math.log(2.0 * (t - 1.0) / (1.0 - r))
    # z_c = (H/w)(cosh t - 1) + (H sinh t)^2 / (2 w EA): quadratic in H
    A = math.sinh(t) ** 2 / (2.0 * w * EA)
    B = 2.0 * math.sinh(0.5 * t) ** 2 / w
    H = 2.0 * z_c / (B + math.sqrt(B * B + 4.0 * A * z_c))
    return H, H * math.sinh(t)


# --------------------------------------------------------------------------
# Newton solver
# --------------------------------------------------------------------------

@_njit
def _tolerances(regime, l_p, z_c, L):
    """Residual tolerances [m] on (l_p, z_c).

    RESIDUAL_TOLERANCE_M for tether-sized values, relative for small ones
    (so a near-vertical span or a barely lifted tether is still resolved),
    never below the round-off of the regime's equations.
    """
    tol_l = RESIDUAL_TOLERANCE_M * min(1.0, l_p / L)
    tol_z = RESIDUAL_TOLERANCE_M * min(1.0, z_c / L)
    # the touchdown span is a sum of terms of size L
    span_scale = l_p + L if regime == CatenaryCode.TOUCHDOWN else l_p
    return (max(tol_l, ROUNDING_FACTOR * span_scale),
            max(tol_z, ROUNDING_FACTOR * z_c))


@_njit
def _step_limit(regime, H, V, dH, dV, weight):
    """Largest step fraction (<= 1) that cuts H by at most 90 %.

    In the suspended regime a positive anchor tension Vb = V - weight is
    guarded the same way: near the vertical both enter through log(V/Vb)
    and H/Vb, and a full Newton step overshoots through zero.
    """
    step = 1.0
    if H + dH < 0.1 * H:
        step = 0.9 * H / (-dH)
    Vb = V - weight
    if regime == CatenaryCode.SUSPENDED and Vb > 0.0 and Vb + step * dV < 0.1 * Vb:
        step = 0.9 * Vb / (-dV)
    return step


@_njit
def _newton_step(r_l, r_z, a, b, d):
    """Solve [[a, b], [b, d]] (dH, dV) = -(r_l, r_z); zeros if singular."""
    det = a * d - b * b
    if not (det != 0.0 and math.isfinite(det)):
        return 0.0, 0.0, False
    return -(d * r_l - b * r_z) / det, -(a * r_z - b * r_l) / det, True


@_njit
def _newton(regime, H, V, l_p, z_c, L, w, EA):
    """Damped Newton on (H, V); returns (H, V, iterations, converged).

    Globalised by Deuflhard's natural monotonicity test: a damped step is
    accepted when the next Newton correction, taken with the current
    Jacobian, is smaller than this one (in a norm relative to H and V).
    Unlike a residual merit this is invariant to how badly l_p and z_c are
    scaled against each other (a nearly vertical, nearly taut tether moves
    micrometres for newtons of tension).  A step that shrinks the
    tolerance-scaled residual is accepted too, which lets the last steps
    resolve tiny l_p or z_c once corrections reach round-off.  H stays > 0.
    """
    tol_l, tol_z = _tolerances(regime, l_p, z_c, L)
    force_floor = 1e-300 + 1e-12 * w * L  # keeps the norm defined at V = 0
    r_l, r_z, a, b, d = _regime_equations(regime, H, V, l_p, z_c, L, w, EA)
    iteration = 0
    for iteration in range(MAX_NEWTON_ITERATIONS + 1):
        # a residual cannot be resolved below the effect of rounding H, V
        tl = max(tol_l, ROUNDING_FACTOR * (abs(a) * H + abs(b * V)))
        tz = max(tol_z, ROUNDING_FACTOR * (abs(b) * H + abs(d * V)))
        scaled_error = max(abs(r_l) / tl, abs(r_z) / tz)
        if scaled_error <= 1.0:
            return H, V, iteration, True
        if iteration == MAX_NEWTON_ITERATIONS:
            break
        dH, dV, ok = _newton_step(r_l, r_z, a, b, d)
        if not ok:
            break
        step = _step_limit(regime, H, V, dH, dV, w * L)
        scale_H = H
        scale_V = max(abs(V), force_floor)
        correction = math.hypot(dH / scale_H, dV / scale_V)
        accepted = False
        for _ in range(MAX_BACKTRACKS):
            H_new = H + step * dH
            V_new = V + step * dV
            rn_l, rn_z, an, bn, dn = _regime_equations(
                regime, H_new, V_new, l_p, z_c, L, w, EA)
            if math.isfinite(rn_l) and math.isfinite(rn_z):
                sH, sV, _ = _newton_step(rn_l, rn_z, a, b, d)  # old Jacobian
                if (math.hypot(sH / scale_H, sV / scale_V)
                        < (1.0 - 0.25 * step) * correction
                        or max(abs(rn_l) / tl, abs(rn_z) / tz) < scaled_error):
                    accepted = True
                    break
            step *= 0.5
        if not accepted:
            break
        H, V = H_new, V_new
        r_l, r_z, a, b, d = rn_l, rn_z, an, bn, dn
    # Stalled at round-off: still fine if within the absolute tolerance.
    converged = (abs(r_l) <= max(tol_l, RESIDUAL_TOLERANCE_M)
                 and abs(r_z) <= max(tol_z, RESIDUAL_TOLERANCE_M))
    return H, V, iteration, converged


@_njit
def _inputs_valid(l_p, z_c, L, w, EA):
    return (math.isfinite(l_p) and math.isfinite(z_c) and math.isfinite(L)
            and math.isfinite(w) and math.isfinite(EA)
            and l_p >= 0.0 and L > 0.0 and w > 0.0 and EA > 0.0)


@_njit
def catenary_hv_iterations(l_p, z_c, length_m, weight_per_length_n_per_m,
                           axial_stiffness_n):
    """As :func:`catenary_hv`, plus the number of Newton iterations used."""
    L = length_m
    w = weight_per_length_n_per_m
    EA = axial_stiffness_n
    if not _inputs_valid(l_p, z_c, L, w, EA):
        return 0.0, 0.0, CatenaryCode.ERROR_INVALID_INPUT, 0
    if z_c < 0.0:
        return 0.0, 0.0, CatenaryCode.ERROR_BELOW_GROUND, 0
    regime = _classify(l_p, z_c, L, w, EA)
    if regime == CatenaryCode.SLACK_PILE:
        return 0.0, w * hanging_length(z_c, w, EA), CatenaryCode.SLACK_PILE, 0
    if regime == CatenaryCode.VERTICAL:
        return 0.0, 0.5 * w * L + EA * (z_c - L) / L, CatenaryCode.VERTICAL, 0
    if regime == CatenaryCode.TOUCHDOWN and z_c == 0.0:
        return EA * (l_p - L) / L, 0.0, CatenaryCode.TOUCHDOWN, 0  # taut along the ground
    if regime == CatenaryCode.SUSPENDED:
        H, V = _suspended_seed(l_p, z_c, L, w, EA)
    else:
        H, V = _touchdown_seed(l_p, z_c, L, w, EA)
    if not (H > 0.0 and H < math.inf and math.isfinite(V)):
        H, V = w * L, w * L  # should not happen; Newton can recover from it
    H, V, iterations, converged = _newton(regime, H, V, l_p, z_c, L, w, EA)
    if not converged:
        return 0.0, 0.0, CatenaryCode.ERROR_NOT_CONVERGED, iterations
    return H, V, regime, iterations


@_njit
def catenary_hv(l_p, z_c, length_m, weight_per_length_n_per_m,
                axial_stiffness_n):
    """Tension components (H [N], V [N], regime code) at the vehicle end C.

    l_p: horizontal anchor-to-C distance [m]; z_c: height of C [m];
    length_m: unstretched tether length [m]; weight_per_length_n_per_m [N/m];
    axial_stiffness_n: EA [N].  Pure: the Newton seed depends on the inputs
    only.  Error codes are negative (see module docstring) and come with
    H = V = 0, never NaN.
    """
    H, V, code, _ = catenary_hv_iterations(
        l_p, z_c, length_m, weight_per_length_n_per_m, axial_stiffness_n)
    return H, V, code


# --------------------------------------------------------------------------
# Forward model, compliance and force (njit, usable from other njit code)
# --------------------------------------------------------------------------

@_njit
def catenary_geometry(H, V, length_m, weight_per_length_n_per_m,
                      axial_stiffness_n, code):
    """Forward model: (l_p [m], z_c [m]) reached with tensions H, V [N] at C.

    For the slack pile the span is not determined by the forces; the largest
    consistent span, L - V/w (the touchdown limit), is returned.  Error codes
    give NaN.
    """
    L = length_m
    w = weight_per_length_n_per_m
    EA = axial_stiffness_n
    if code == CatenaryCode.SUSPENDED or code == CatenaryCode.VERTICAL:
        if H == 0.0:
            return 0.0, L + (V * L - 0.5 * w * L * L) / EA
        r_l, r_z, _, _, _ = _suspended_equations(H, V, 0.0, 0.0, L, w, EA)
        return r_l, r_z
    if code == CatenaryCode.TOUCHDOWN and H > 0.0:
        r_l, r_z, _, _, _ = _touchdown_equations(H, V, 0.0, 0.0, L, w, EA)
        return r_l, r_z
    if code == CatenaryCode.SLACK_PILE or code == CatenaryCode.TOUCHDOWN:
        # H == 0: the tether hangs from C
        return L - V / w, V / w + V * V / (2.0 * w * EA)
    return math.nan, math.nan


@_njit
def catenary_jacobian(H, V, length_m, weight_per_length_n_per_m,
                      axial_stiffness_n, code):
    """Compliance d(l_p, z_c)/d(H, V) [m/N] at a solution of regime ``code``.

    Returns (dl_dH, dl_dV, dz_dH, dz_dV); the matrix is symmetric.  Where the
    horizontal stiffness vanishes (H = 0 with tether on the ground) dl_dH is
    +inf.  Error codes give NaN.
    """
    L = length_m
    w = weight_per_length_n_per_m
    EA = axial_stiffness_n
    if code == CatenaryCode.SUSPENDED or code == CatenaryCode.VERTICAL:
        _, _, dl_dH, dl_dV, dz_dV = _suspended_equations(H, V, 0.0, 0.0, L, w, EA)
        return dl_dH, dl_dV, dl_dV, dz_dV
    if code == CatenaryCode.TOUCHDOWN and H > 0.0:
        _, _, dl_dH, dl_dV, dz_dV = _touchdown_equations(H, V, 0.0, 0.0, L, w, EA)
        return dl_dH, dl_dV, dl_dV, dz_dV
    if code == CatenaryCode.SLACK_PILE or code == CatenaryCode.TOUCHDOWN:
        # the H -> 0+ limit of touchdown
        return math.inf, -1.0 / w, -1.0 / w, (1.0 + V / EA) / w
    return math.nan, math.nan, math.nan, math.nan


@_njit
def force_on_vehicle(x_c, y_c, H, V):
    """Tether force (Fx, Fy, Fz) [N] on C at (x_c, y_c) [m] from the anchor.

    The tether pulls C horizontally towards the anchor with magnitude H and
    down with V; at l_p == 0 the horizontal part is zero.
    """
    l_p = math.hypot(x_c, y_c)
    if l_p == 0.0:
        return 0.0, 0.0, -V
    return -H * x_c / l_p, -H * y_c / l_p, -V


@_njit
def _fill_profile(H, V, l_p, L, w, EA, code, s, x_out, z_out):
    """Shape of the tether at unstretched arc lengths s [m] from the anchor."""
    grounded = 0.0
    if code == CatenaryCode.TOUCHDOWN or code == CatenaryCode.SLACK_PILE:
        grounded = L - V / w
    for i in range(s.size):
        if s[i] <= grounded:
            # Slack pile: straight out to below C, the excess heaped there.
            x_out[i] = min(s[i], l_p) if H == 0.0 else s[i] * (1.0 + H / EA)
            z_out[i] = 0.0
            continue
        s_air = s[i] - grounded  # arc length of the lifted part below s[i]
        V_start = V - w * L + w * grounded  # vertical tension where it lifts
        V_here = V_start + w * s_air
        if H == 0.0:
            x_out[i] = l_p
        else:
            x_out[i] = (grounded * (1.0 + H / EA)
                        + H * _asinh_difference(H, V_here, V_start) / w
                        + H * s_air / EA)
        T_here = math.hypot(H, V_here)
        T_start = math.hypot(H, V_start)
        # (T_here - T_start)/w without cancellation, plus elastic stretch
        z_out[i] = (s_air * (V_here + V_start) / (T_here + T_start)
                    + (V_start * s_air + 0.5 * w * s_air * s_air) / EA)


# --------------------------------------------------------------------------
# Python layer
# --------------------------------------------------------------------------

class TetherError(ValueError):
    """Invalid tether geometry or parameters, or a failed catenary solve."""


@dataclass(frozen=True)
class CatenarySolution:
    """Static tether state at the vehicle end C (forces in N, angles in rad).

    The force of the tether on C is -H horizontally (towards the anchor) and
    -V vertically; see :func:`force_on_vehicle`.
    """

    horizontal_tension_n: float
    vertical_tension_n: float
    tension_n: float
    angle_from_vertical_rad: float
    anchor_vertical_tension_n: float
    grounded_length_m: float  # unstretched length lying on the ground
    regime: str


def _invalid_input_message(l_p_m, z_c_m, length_m, weight_per_length_n_per_m,
                           axial_stiffness_n):
    quantities = (
        ("horizontal distance l_p", l_p_m, "m", ">= 0"),
        ("vehicle height z_c", z_c_m, "m", ">= 0"),
        ("length L", length_m, "m", "> 0"),
        ("weight per length w", weight_per_length_n_per_m, "N/m", "> 0"),
        ("axial stiffness EA", axial_stiffness_n, "N", "> 0"),
    )
    for name, value, unit, allowed in quantities:
        if not math.isfinite(value):
            return f"tether: {name} = {value} {unit} is not finite (must be finite and {allowed})"
    for name, value, unit, allowed in quantities:
        if (allowed == "> 0" and value <= 0.0) or (allowed == ">= 0" and value < 0.0):
            return f"tether: {name} = {value:g} {unit} is out of range (must be {allowed})"
    return "tether: invalid input"


def _raise_for_code(code, l_p_m, z_c_m, length_m, weight_per_length_n_per_m,
                    axial_stiffness_n):
    if code == CatenaryCode.ERROR_BELOW_GROUND:
        raise TetherError(f"tether: vehicle height z_c = {z_c_m:g} m is below "
                          "the ground (must be >= 0)")
    if code == CatenaryCode.ERROR_INVALID_INPUT:
        raise TetherError(_invalid_input_message(
            l_p_m, z_c_m, length_m, weight_per_length_n_per_m, axial_stiffness_n))
    if code == CatenaryCode.ERROR_NOT_CONVERGED:
        raise TetherError(
            f"tether: catenary Newton solve did not converge for l_p = {l_p_m:g} m, "
            f"z_c = {z_c_m:g} m (L = {length_m:g} m, w = {weight_per_length_n_per_m:g} "
            f"N/m, EA = {axial_stiffness_n:g} N)")


def _as_float(value):
    """float(value), with anything unconvertible mapped to NaN (-> invalid)."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _checked_hv(l_p_m, z_c_m, length_m, weight_per_length_n_per_m,
                axial_stiffness_n):
    args = tuple(_as_float(v) for v in (l_p_m, z_c_m, length_m,
                                        weight_per_length_n_per_m,
                                        axial_stiffness_n))
    H, V, code = catenary_hv(*args)
    if code < 0:
        _raise_for_code(code, *args)
    return H, V, code, args


def solve_catenary(l_p_m, z_c_m, length_m, weight_per_length_n_per_m,
                   axial_stiffness_n):
    """Solve the elastic catenary; see the module docstring for the regimes.

    l_p_m: horizontal anchor-to-C distance [m]; z_c_m: height of C [m];
    length_m: unstretched length [m]; weight_per_length_n_per_m [N/m];
    axial_stiffness_n: EA [N].  Raises TetherError on invalid input, a
    vehicle below the ground, or non-convergence.
    """
    H, V, code, (_, _, L, w, _) = _checked_hv(
        l_p_m, z_c_m, length_m, weight_per_length_n_per_m, axial_stiffness_n)
    on_ground = code == CatenaryCode.TOUCHDOWN or code == CatenaryCode.SLACK_PILE
    return CatenarySolution(
        horizontal_tension_n=H,
        vertical_tension_n=V,
        tension_n=math.hypot(H, V),
        angle_from_vertical_rad=math.atan2(H, V),
        anchor_vertical_tension_n=0.0 if on_ground else V - w * L,
        grounded_length_m=L - V / w if on_ground else 0.0,
        regime=REGIME_NAMES[code],
    )


def catenary_profile(l_p_m, z_c_m, length_m, weight_per_length_n_per_m,
                     axial_stiffness_n, n_points=100):
    """Tether shape for plotting: arrays (s_horizontal_m, z_m), anchor to C.

    Points are evenly spaced in unstretched arc length and include the part
    lying on the ground.  Raises TetherError like :func:`solve_catenary`.
    """
    if int(n_points) < 2:
        raise TetherError(f"tether: n_points = {n_points} is too small (must be >= 2)")
    H, V, code, (l_p, _, L, w, EA) = _checked_hv(
        l_p_m, z_c_m, length_m, weight_per_length_n_per_m, axial_stiffness_n)
    s = np.linspace(0.0, L, int(n_points))
    x = np.empty_like(s)
    z = np.empty_like(s)
    _fill_profile(H, V, l_p, L, w, EA, code, s, x, z)
    return x, z
