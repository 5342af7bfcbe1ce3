"""Tests for sitl.model.tether, the elastic catenary tether model.

Independent references: MoorPy's catenary solver, and the regime equations
written out naively (exactly as in the model's specification) below.
"""

import math
import random
import struct

import numba
import numpy as np
import pytest
from moorpy.Catenary import catenary as moorpy_catenary

from sitl.model import tether
from sitl.model.tether import (
    REGIME_NAMES,
    CatenaryCode,
    CatenarySolution,
    TetherError,
    catenary_geometry,
    catenary_hv,
    catenary_jacobian,
    catenary_profile,
    force_on_vehicle,
    solve_catenary,
)

# Paper defaults
L = 1000.0  # m
W = 0.022 * 9.81  # N/m
EA = 4.17e6  # N
PARAMS = (L, W, EA)


def polar(chord_over_length, elevation_deg):
    """(l_p, z_c) of a chord of length chord_over_length * L at an elevation."""
    chord = chord_over_length * L
    angle = math.radians(elevation_deg)
    return chord * math.cos(angle), chord * math.sin(angle)


# --------------------------------------------------------------------------
# Naive reference equations (the specification, no numerical rewriting)
# --------------------------------------------------------------------------

def naive_suspended(H, V):
    Vb = V - W * L
    l_p = (H / W) * (math.asinh(V / H) - math.asinh(Vb / H)) + H * L / EA
    z_c = (math.sqrt(H * H + V * V) - math.sqrt(H * H + Vb * Vb)) / W \
        + (V * L - W * L * L / 2.0) / EA
    return l_p, z_c


def naive_touchdown(H, V):
    L_g = L - V / W
    l_p = L_g * (1.0 + H / EA) + (H / W) * math.asinh(V / H) + H * (V / W) / EA
    z_c = (H / W) * (math.sqrt(1.0 + (V / H) ** 2) - 1.0) + V * V / (2.0 * W * EA)
    return l_p, z_c


NAIVE = {CatenaryCode.SUSPENDED: naive_suspended, CatenaryCode.TOUCHDOWN: naive_touchdown}


# --------------------------------------------------------------------------
# Agreement with MoorPy
# --------------------------------------------------------------------------

MOORPY_PROFILE_TO_REGIME = {1: CatenaryCode.SUSPENDED, 2: CatenaryCode.TOUCHDOWN,
                            4: CatenaryCode.SLACK_PILE}

# heavy slack (slack pile, touchdown) through nearly taut to stretched
MOORPY_GRID = [
    polar(factor, elevation)
    for elevation in (3.0, 10.0, 20.0, 35.0, 50.0, 65.0, 80.0)
    for factor in (0.6, 0.9, 0.97, 0.99, 0.999, 1.0, 1.0005, 1.002, 1.01, 1.03)
]


def moorpy_hv(l_p, z_c, guess=(0.0, 0.0)):
    """(H, V, profile type, fBH, fBV, fAH, fAV) from MoorPy for this tether.

    MoorPy returns the forces exerted by the line on its ends: on the
    fairlead B (our C) fBH = -H, fBV = -V; on the anchor fAH = +H, fAV = +Vb.
    """
    fAH, fAV, fBH, fBV, info = moorpy_catenary(
        l_p, z_c, L, EA, W, CB=0, Tol=1e-10, MaxIter=200,
        HF0=guess[0], VF0=guess[1])
    return -fBH, -fBV, info["ProfileType"], fBH, fBV, fAH, fAV


@pytest.mark.parametrize("l_p, z_c", MOORPY_GRID)
def test_matches_moorpy(l_p, z_c):
    H, V, code = catenary_hv(l_p, z_c, *PARAMS)
    H_ref, V_ref, profile, fBH, fBV, fAH, fAV = moorpy_hv(l_p, z_c)
    if profile < 0:
        # At chord == L MoorPy's default guess can fail and it falls back to
        # a straight-spring approximation; re-solve from a distant guess.
        H_ref, V_ref, profile, fBH, fBV, fAH, fAV = moorpy_hv(
            l_p, z_c, guess=(2.0 * H, 2.0 * V))
    assert profile in MOORPY_PROFILE_TO_REGIME, "MoorPy did not really solve"
    assert code == MOORPY_PROFILE_TO_REGIME[profile]
    if code == CatenaryCode.SLACK_PILE:
        assert H == 0.0 and H_ref == 0.0
    else:
        assert H == pytest.approx(H_ref, rel=1e-6)
    assert V == pytest.approx(V_ref, rel=1e-6)
    # sign conventions: our force on C is MoorPy's force on its end B
    Fx, Fy, Fz = force_on_vehicle(l_p, 0.0, H, V)
    assert (Fx, Fy, Fz) == pytest.approx((fBH, 0.0, fBV), rel=1e-6, abs=1e-9)
    anchor_vertical = solve_catenary(l_p, z_c, *PARAMS).anchor_vertical_tension_n
    assert fAH == pytest.approx(-fBH)
    assert anchor_vertical == pytest.approx(fAV, rel=1e-6, abs=1e-6)


# --------------------------------------------------------------------------
# Residuals and Jacobian
# --------------------------------------------------------------------------

REGIME_STATES = [
    # touchdown: heavy slack to lightly lifted
    ((900.0, 300.0), CatenaryCode.TOUCHDOWN),
    ((990.0, 100.0), CatenaryCode.TOUCHDOWN),
    ((999.0, 10.0), CatenaryCode.TOUCHDOWN),
    ((1000.5, 0.5), CatenaryCode.TOUCHDOWN),
    # suspended: slack, typical flight, stretched
    ((400.0, 900.0), CatenaryCode.SUSPENDED),
    (polar(0.9995, 30.0), CatenaryCode.SUSPENDED),
    (polar(1.001, 20.0), CatenaryCode.SUSPENDED),
    (polar(1.01, 60.0), CatenaryCode.SUSPENDED),
    ((17.4, 999.5), CatenaryCode.SUSPENDED),
]


@pytest.mark.parametrize("geometry, expected_code", REGIME_STATES)
def test_solution_satisfies_regime_equations(geometry, expected_code):
    l_p, z_c = geometry
    H, V, code = catenary_hv(l_p, z_c, *PARAMS)
    assert code == expected_code
    model_l, model_z = catenary_geometry(H, V, *PARAMS, code)
    assert abs(model_l - l_p) < 1e-9 and abs(model_z - z_c) < 1e-9
    # the naive specification equations too, up to their own round-off
    naive_l, naive_z = NAIVE[code](H, V)
    assert naive_l == pytest.approx(l_p, abs=1e-8)
    assert naive_z == pytest.approx(z_c, abs=1e-8)


def test_slack_pile_and_vertical_satisfy_their_equations():
    H, V, code = catenary_hv(600.0, 100.0, *PARAMS)
    assert code == CatenaryCode.SLACK_PILE and H == 0.0
    L_s = V / W
    assert L_s + W * L_s ** 2 / (2.0 * EA) == pytest.approx(100.0, abs=1e-12)
    assert 600.0 <= L - L_s

    H, V, code = catenary_hv(0.0, 1000.5, *PARAMS)
    assert code == CatenaryCode.VERTICAL and H == 0.0
    assert L + (V * L - W * L * L / 2.0) / EA == pytest.approx(1000.5, abs=1e-12)


@pytest.mark.parametrize("geometry, expected_code", REGIME_STATES)
def test_jacobian_matches_central_differences(geometry, expected_code):
    H, V, code = catenary_hv(*geometry, *PARAMS)
    dl_dH, dl_dV, dz_dH, dz_dV = catenary_jacobian(H, V, *PARAMS, code)
    naive = NAIVE[code]
    hH, hV = 1e-5 * H, 1e-5 * V
    (lHp, zHp), (lHm, zHm) = naive(H + hH, V), naive(H - hH, V)
    (lVp, zVp), (lVm, zVm) = naive(H, V + hV), naive(H, V - hV)
    fd = np.array([[(lHp - lHm) / (2 * hH), (lVp - lVm) / (2 * hV)],
                   [(zHp - zHm) / (2 * hH), (zVp - zVm) / (2 * hV)]])
    analytic = np.array([[dl_dH, dl_dV], [dz_dH, dz_dV]])
    np.testing.assert_allclose(analytic, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def test_vertical_jacobian_is_the_small_H_limit():
    H, V, code = catenary_hv(0.0, 1000.5, *PARAMS)
    assert code == CatenaryCode.VERTICAL
    dl_dH, dl_dV, dz_dH, dz_dV = catenary_jacobian(H, V, *PARAMS, code)
    h = 1e-6
    near = catenary_jacobian(h, V, *PARAMS, CatenaryCode.SUSPENDED)
    assert dl_dH == pytest.approx(near[0], rel=1e-6)
    assert dz_dV == pytest.approx(L / EA, rel=1e-12)
    assert dl_dV == 0.0 and dz_dH == 0.0


# --------------------------------------------------------------------------
# Hard cases
# --------------------------------------------------------------------------

def test_near_taut_tension_is_dominated_by_stretch():
    l_p, z_c = polar(1.005, 40.0)
    solution = solve_catenary(l_p, z_c, *PARAMS)
    assert solution.regime == "suspended"
    spring_tension = EA * 0.005
    assert solution.tension_n == pytest.approx(spring_tension, rel=0.01)
    # pulled almost along the chord; the weight tilts it by ~ w L / (2 T)
    chord_angle_from_vertical = math.radians(50.0)
    tilt = chord_angle_from_vertical - solution.angle_from_vertical_rad
    assert 0.0 < tilt < W * L / spring_tension


@pytest.mark.parametrize("z_c", [1000.5, 1003.0])
def test_near_vertical_is_continuous_with_vertical(z_c):
    H0, V0, code0 = catenary_hv(0.0, z_c, *PARAMS)
    H1, V1, code1 = catenary_hv(1e-6, z_c, *PARAMS)
    assert (code0, code1) == (CatenaryCode.VERTICAL, CatenaryCode.SUSPENDED)
    assert H0 == 0.0
    assert V1 == pytest.approx(V0, rel=1e-9)
    # small-H limit of the span equation: l_p = H [log(V/Vb)/w + L/EA]
    Vb = V0 - W * L
    assert H1 == pytest.approx(1e-6 / (math.log(V0 / Vb) / W + L / EA), rel=1e-6)
    model_l, _ = catenary_geometry(H1, V1, *PARAMS, code1)
    assert model_l == pytest.approx(1e-6, rel=1e-8)


def test_near_vertical_slack_is_a_pile_and_stays_finite():
    for l_p in (0.0, 1e-6):
        H, V, code = catenary_hv(l_p, 999.0, *PARAMS)
        assert code == CatenaryCode.SLACK_PILE and H == 0.0
        assert V == pytest.approx(W * tether.hanging_length(999.0, W, EA))
    # just above the hanging length the tether lifts off the pile
    L_hang = L + W * L * L / (2.0 * EA)
    for z_c in (L_hang - 1e-3, L_hang + 1e-6, L_hang + 1e-3):
        H, V, code = catenary_hv(1e-6, z_c, *PARAMS)
        assert code >= 0 and math.isfinite(H) and math.isfinite(V)


def test_slack_pile_boundary_is_continuous():
    z_c = 100.0
    L_s = tether.hanging_length(z_c, W, EA)
    l_edge = L - L_s
    H_pile, V_pile, code_pile = catenary_hv(l_edge, z_c, *PARAMS)
    assert code_pile == CatenaryCode.SLACK_PILE
    previous_H = math.inf
    for offset in (1e-2, 1e-4, 1e-6):
        H, V, code = catenary_hv(l_edge + offset, z_c, *PARAMS)
        assert code == CatenaryCode.TOUCHDOWN
        assert 0.0 < H < previous_H  # H -> 0 as the pile is approached
        assert V == pytest.approx(V_pile, rel=10 * offset)
        previous_H = H
    assert previous_H < 1e-3


def test_heavy_slack_touchdown_lies_mostly_on_the_ground():
    solution = solve_catenary(780.0, 250.0, *PARAMS)
    assert solution.regime == "touchdown"
    assert solution.grounded_length_m > 600.0
    assert solution.anchor_vertical_tension_n == 0.0
    assert 0.0 < solution.horizontal_tension_n < W * L


def test_touchdown_boundary_is_continuous():
    # a state with Vb = 0 exactly, from the suspended equations
    H_b = 500.0
    V_b = W * L
    l_b, z_b = naive_suspended(H_b, V_b)
    jumps = []
    for side, expected_code in ((1.0, CatenaryCode.SUSPENDED), (-1.0, CatenaryCode.TOUCHDOWN)):
        H, V, code = catenary_hv(l_b + side * 1e-7, z_b, *PARAMS)
        assert code == expected_code
        jumps.append((H - H_b, V - V_b))
    (dH_up, dV_up), (dH_down, dV_down) = jumps
    # both sides approach the boundary state; no jump in H or V
    assert abs(dH_up) < 1e-2 and abs(dH_down) < 1e-2
    assert abs(dV_up) < 1e-2 and abs(dV_down) < 1e-2
    # and the slope across the boundary is one-sided consistent
    assert dH_up > 0.0 > dH_down


def test_ground_level_vehicle():
    H, V, code = catenary_hv(1001.0, 0.0, *PARAMS)
    assert code == CatenaryCode.TOUCHDOWN and V == 0.0
    assert H == pytest.approx(EA * 1.0 / L, rel=1e-12)
    H_up, V_up, code_up = catenary_hv(1001.0, 1e-6, *PARAMS)
    assert code_up == CatenaryCode.TOUCHDOWN
    assert H_up == pytest.approx(H, rel=1e-6)
    # shallow lift: z_c ~ V^2 / (2 w) (1/H + 1/EA), so V grows like sqrt(z_c)
    assert V_up == pytest.approx(math.sqrt(2.0 * W * 1e-6 / (1 / H + 1 / EA)),
                                 rel=1e-6)
    H, V, code = catenary_hv(500.0, 0.0, *PARAMS)
    assert (H, V, code) == (0.0, 0.0, CatenaryCode.SLACK_PILE)
    assert solve_catenary(500.0, 0.0, *PARAMS).grounded_length_m == L


def test_below_ground_raises_naming_z_c():
    H, V, code = catenary_hv(900.0, -3.2, *PARAMS)
    assert (H, V, code) == (0.0, 0.0, CatenaryCode.ERROR_BELOW_GROUND)
    with pytest.raises(TetherError, match=r"z_c = -3\.2 m .*below the ground"):
        solve_catenary(900.0, -3.2, *PARAMS)


@pytest.mark.parametrize("position", range(5))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_raises(position, bad):
    args = [900.0, 300.0, L, W, EA]
    args[position] = bad
    H, V, code = catenary_hv(*args)
    assert code == CatenaryCode.ERROR_INVALID_INPUT and H == 0.0 and V == 0.0
    with pytest.raises(TetherError, match="not finite"):
        solve_catenary(*args)


@pytest.mark.parametrize("position, name", [(2, "length L"),
                                            (3, "weight per length w"),
                                            (4, "axial stiffness EA")])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_parameter_raises(position, name, bad):
    args = [900.0, 300.0, L, W, EA]
    args[position] = bad
    with pytest.raises(TetherError, match=f"{name} = {bad:g} .*must be > 0"):
        solve_catenary(*args)


def test_negative_span_raises():
    with pytest.raises(TetherError, match="l_p = -1 m"):
        solve_catenary(-1.0, 300.0, *PARAMS)


def test_non_convergence_raises(monkeypatch):
    monkeypatch.setattr(tether, "catenary_hv",
                        lambda *args: (0.0, 0.0, CatenaryCode.ERROR_NOT_CONVERGED))
    with pytest.raises(TetherError, match="did not converge"):
        solve_catenary(900.0, 300.0, *PARAMS)


# --------------------------------------------------------------------------
# Purity, stiffness symmetry, profile, Python layer
# --------------------------------------------------------------------------

def _bits(values):
    return struct.pack(f"{len(values)}d", *values)


def test_outputs_are_bitwise_independent_of_call_order():
    cases = [geometry for geometry, _ in REGIME_STATES] + MOORPY_GRID[:20]
    first = {case: _bits(catenary_hv(*case, *PARAMS)) for case in cases}
    shuffled = list(cases)
    random.Random(1).shuffle(shuffled)
    for case in shuffled:
        catenary_hv(case[1], case[0], *PARAMS)  # unrelated call in between
        assert _bits(catenary_hv(*case, *PARAMS)) == first[case]


def _force_stiffness(l_p, z_c, h=1e-3):
    """d(Fx, Fz)/d(l_p, z_c) [N/m] of the force on C, by central differences."""
    def force(length, z):
        H, V, code = catenary_hv(length, z, *PARAMS)
        assert code >= 0
        return np.array([-H, -V])
    return np.column_stack([
        (force(l_p + h, z_c) - force(l_p - h, z_c)) / (2 * h),
        (force(l_p, z_c + h) - force(l_p, z_c - h)) / (2 * h),
    ]), catenary_hv(l_p, z_c, *PARAMS)[2]


@pytest.mark.parametrize("geometry, expected_code", REGIME_STATES[:8])
def test_force_stiffness_is_symmetric(geometry, expected_code):
    K, code = _force_stiffness(*geometry)
    assert code == expected_code
    assert K[0, 1] == pytest.approx(K[1, 0], rel=1e-5, abs=1e-6 * np.abs(K).max())
    # and it is minus the inverse of the analytic compliance
    H, V, _ = catenary_hv(*geometry, *PARAMS)
    dl_dH, dl_dV, dz_dH, dz_dV = catenary_jacobian(H, V, *PARAMS, code)
    K_analytic = -np.linalg.inv(np.array([[dl_dH, dl_dV], [dz_dH, dz_dV]]))
    np.testing.assert_allclose(K, K_analytic, rtol=1e-4, atol=1e-5 * np.abs(K).max())


@pytest.mark.parametrize("l_p, z_c", [(900.0, 300.0), (600.0, 100.0),
                                      polar(1.001, 30.0), (0.0, 1000.5),
                                      (1001.0, 0.0)])
def test_profile_runs_from_anchor_to_vehicle(l_p, z_c):
    x, z = catenary_profile(l_p, z_c, *PARAMS, n_points=50)
    assert x.shape == z.shape == (50,)
    assert (x[0], z[0]) == (0.0, 0.0)
    assert x[-1] == pytest.approx(l_p, abs=1e-8)
    assert z[-1] == pytest.approx(z_c, abs=1e-8)
    assert np.all(np.diff(x) >= 0.0) and np.all(z >= 0.0)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(z))


def test_profile_includes_the_grounded_part():
    solution = solve_catenary(900.0, 300.0, *PARAMS)
    x, z = catenary_profile(900.0, 300.0, *PARAMS, n_points=101)
    on_ground = np.arange(101) * L / 100 <= solution.grounded_length_m
    assert on_ground.sum() > 30
    assert np.all(z[on_ground] == 0.0) and np.all(z[~on_ground] > 0.0)
    with pytest.raises(TetherError, match="n_points"):
        catenary_profile(900.0, 300.0, *PARAMS, n_points=1)


def test_force_on_vehicle_points_at_the_anchor():
    Fx, Fy, Fz = force_on_vehicle(300.0, -400.0, 10.0, 7.0)
    assert (Fx, Fy, Fz) == pytest.approx((-6.0, 8.0, -7.0))
    assert force_on_vehicle(0.0, 0.0, 10.0, 7.0) == (0.0, 0.0, -7.0)


def test_solution_fields_are_consistent():
    solution = solve_catenary(*polar(1.001, 30.0), *PARAMS)
    assert isinstance(solution, CatenarySolution)
    H, V = solution.horizontal_tension_n, solution.vertical_tension_n
    assert solution.tension_n == pytest.approx(math.hypot(H, V))
    assert solution.angle_from_vertical_rad == pytest.approx(math.atan2(H, V))
    assert solution.anchor_vertical_tension_n == pytest.approx(V - W * L)
    assert solution.grounded_length_m == 0.0
    with pytest.raises(AttributeError):
        solution.regime = "vertical"
    assert solve_catenary(0.0, 1000.5, *PARAMS).regime == "vertical"
    assert solve_catenary(600.0, 100.0, *PARAMS).regime == "slack pile"


def test_regime_names_cover_all_codes_and_are_read_only():
    for code in CatenaryCode:  # the four regimes and the three errors
        assert isinstance(REGIME_NAMES[code], str)
    with pytest.raises(TypeError):
        REGIME_NAMES[0] = "changed"


def test_core_is_callable_from_njit_code():
    @numba.njit
    def tension_at(l_p, z_c):
        H, V, code = catenary_hv(l_p, z_c, L, W, EA)
        Fx, Fy, Fz = force_on_vehicle(l_p, 0.0, H, V)
        return math.hypot(Fx, Fz), code

    tension, code = tension_at(900.0, 300.0)
    assert code == CatenaryCode.TOUCHDOWN
    assert tension == pytest.approx(solve_catenary(900.0, 300.0, *PARAMS).tension_n)
