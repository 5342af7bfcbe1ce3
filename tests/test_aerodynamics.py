"""Blade-element aerodynamics: the polar, the inflow solution, and the signs of autorotation."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.aerodynamics import element_load, polar
from sitl.model.kinematics import blade_axes, frame_rotation
from sitl.model.model import Model
from sitl.model.packing import (
    N_OUT_PER_ROTOR,
    P_CHORD,
    P_HUB_RADIUS,
    P_RHO,
    R_INFLOW,
    R_THRUST,
    pack,
)
from sitl.model.params import VehicleParams
from sitl.model.states import random_states, representative_state


@pytest.fixture(scope="module")
def p(params):
    return pack(params).p


def test_polar_attached_range_is_the_naca0012_fit(p):
    for alpha in np.radians([-6.0, -1.0, 0.0, 2.0, 7.0]):
        cl, cd = polar(alpha, p)[:2]
        assert cl == pytest.approx(5.73 * alpha, abs=1e-12)
        assert cd == pytest.approx(0.0087 - 0.0216 * alpha + 0.400 * alpha**2, abs=1e-12)


def test_polar_is_smooth_over_the_full_circle(p):
    alphas = np.linspace(-math.pi + 1e-9, math.pi, 20001)
    values = np.array([polar(a, p)[:4] for a in alphas])
    assert np.all(np.isfinite(values))
    # No step anywhere, stall and reverse flow included: every change between neighbouring
    # samples is explained by the slope (a jump of even 0.01 would show).
    step = alphas[1] - alphas[0]
    jumps = np.abs(np.diff(values[:, :2], axis=0))
    slopes = np.maximum(np.abs(values[1:, 2:]), np.abs(values[:-1, 2:]))
    assert np.all(jumps <= 1.01 * slopes * step + 1e-9)
    # The analytic first and second slopes match finite differences everywhere.
    h = 1e-6
    for a in np.linspace(-3.1, 3.1, 311):
        fd = (np.array(polar(a + h, p)) - np.array(polar(a - h, p))) / (2 * h)
        np.testing.assert_allclose(polar(a, p)[2:], fd[:4], atol=2e-4)


def test_flat_plate_past_stall_and_in_reverse_flow(p):
    cl, cd = polar(math.radians(90.0), p)[:2]
    assert abs(cl) < 1e-9 and cd == pytest.approx(1.98 + 0.0087)
    cl, cd = polar(math.radians(179.0), p)[:2]
    assert abs(cl) < 0.05 and cd < 0.05  # edge-on again, trailing edge first


def test_element_load_derivative_matches_finite_difference(p):
    for wy, wz in [(-40.0, 1.0), (-10.0, 3.0), (5.0, 1.0), (-3.0, -4.0)]:
        for sigma in (1.0, -1.0):
            k = 0.02
            plus = np.array(element_load(sigma * wy, wz + 1e-5, sigma, k, 1.0, p))
            minus = np.array(element_load(sigma * wy, wz - 1e-5, sigma, k, 1.0, p))
            fd = (plus[:4] - minus[:4]) / 2e-5
            np.testing.assert_allclose(element_load(sigma * wy, wz, sigma, k, 1.0, p)[2:], fd,
                                       rtol=1e-5, atol=1e-9)


def test_mirrored_element_sees_the_same_airfoil(p):
    fy, fz = element_load(-40.0, 1.0, 1.0, 0.02, 1.0, p)[:2]
    fy_m, fz_m = element_load(40.0, 1.0, -1.0, 0.02, 1.0, p)[:2]
    assert fz_m == pytest.approx(fz) and fy_m == pytest.approx(-fy)
    assert fz > 0.0  # upflow through a turning blade lifts it


@pytest.mark.parametrize("inflow_model", ["uniform", "drees"])
def test_inflow_satisfies_glauert_momentum(model, inflow_model):
    """The disc's mean induced velocity balances Glauert's momentum thrust, whatever its
    distribution over the disc (Drees' linear terms average to zero)."""
    if inflow_model != "uniform":
        base = VehicleParams()
        model = Model(replace(base, rotor=replace(base.rotor, inflow_model=inflow_model)))
    x = representative_state()
    out = model.evaluate(x, np.zeros(4), model.default_wind)[1]
    rho_area = 1.225 * math.pi * 3.048**2
    z2 = np.array([math.sin(x[layout.BETA]), 0.0, math.cos(x[layout.BETA])])
    rel = model.default_wind  # the frame is at rest
    v_perp = rel @ z2
    v_par = np.linalg.norm(rel - v_perp * z2)
    for i in range(4):
        thrust = out[i * N_OUT_PER_ROTOR + R_THRUST]
        v_i = out[i * N_OUT_PER_ROTOR + R_INFLOW]
        momentum = 2 * rho_area * v_i * math.hypot(v_par, v_perp - v_i)
        assert thrust > 100.0 and v_i > 0.0
        assert thrust == pytest.approx(momentum, rel=1e-8)


def _inflow_problem(model, x, rotor):
    """The arrays rotor_aero hands to solve_inflow, rebuilt in Python for one rotor."""
    k = model.packed
    q, qd = x[: layout.N_Q], x[layout.N_Q:]
    c_f = np.array(frame_rotation(*q[3:6]))
    hub_v = np.cross(_omega_frame(q, qd), c_f.T @ k.hub_pos[rotor])
    rel = model.default_wind - qd[:3] - hub_v
    kp = layout.PSI[rotor]
    w_a = _omega_frame(q, qd) + qd[kp] * c_f[2]
    w0y, w0z, cos_t = np.zeros((4, 10)), np.zeros((4, 10)), np.zeros(4)
    for n in range(4):
        e_a, y_a, e_b, z_b = (np.array(v) for v in blade_axes(tuple(map(tuple, c_f)),
                                                              q[kp] + n * math.pi / 2,
                                                              q[kp + 1 + n]))
        cos_t[n] = math.cos(q[kp + 1 + n])
        w_b = w_a - qd[kp + 1 + n] * y_a
        base = rel - np.cross(w_a, k.p[P_HUB_RADIUS] * e_a)
        for e, s in enumerate(k.elem_s):
            w0 = base - s * np.cross(w_b, e_b)
            w0y[n, e], w0z[n, e] = w0 @ y_a, w0 @ z_b
    v_perp = rel @ c_f[2]
    v_par = np.linalg.norm(rel - v_perp * c_f[2])
    k_elem = 0.5 * k.p[P_RHO] * k.p[P_CHORD] * k.elem_ds
    return w0y, w0z, cos_t, k.spin[rotor], k_elem, k.elem_s, v_par, v_perp, k.p


def _omega_frame(q, qd):
    c_f = np.array(frame_rotation(*q[3:6]))
    y1 = np.array([-math.sin(q[5]), math.cos(q[5]), 0.0])
    return qd[3] * c_f[0] + qd[4] * y1 + qd[5] * np.array([0.0, 0.0, 1.0])


def test_one_pass_inflow_equals_the_fully_converged_one(model, rng):
    """The Taylor-shifted loads of a single pass match loads iterated to machine precision."""
    from sitl.model.aerodynamics import seed_inflow, solve_inflow

    for x in random_states(rng, 6, angle_rad=0.15, rate_rad_s=0.2):
        x[layout.POSITION] = [800.0, 0.0, 400.0]
        for rotor in range(4):
            w0y, w0z, ct, sigma, k_elem, s, v_par, v_perp, p = _inflow_problem(model, x, rotor)
            seed = seed_inflow(x[layout.N_Q + layout.PSI[rotor]], v_par, v_perp, 4, p)
            # uniform inflow, and a Drees-like one (each element its own share of v_i)
            for inflow_w in (np.ones((4, len(s))), 1.0 + 0.4 * rng.uniform(-1, 1, (4, len(s)))):
                results = []
                for taylor_step in (0.01, 1e-12):
                    sums, elem_f = np.empty((4, 12)), np.empty((4, 10, 6))
                    v, passes = solve_inflow(w0y, w0z, ct, inflow_w, sigma, k_elem,
                                             np.ones(len(s)), s, 4, seed, v_par, v_perp, p,
                                             sums, elem_f, taylor_step)
                    results.append((v, passes, sums[:, :4].copy()))
                (v1, passes1, loads1), (v2, passes2, loads2) = results
                assert passes2 > passes1 >= 1
                assert v1 == pytest.approx(v2, abs=1e-8)
                assert np.abs(loads1 - loads2).max() <= 1e-7 * np.abs(loads2).max()


def _held_frame_model(params):
    free = np.ones(layout.N_Q)
    free[: layout.N_FRAME] = 0.0
    return Model(params, tether=False, free=free)


def _mirror_of_rotor_a(x):
    """Rotor D (sigma = -1) in the X-Z mirror image of rotor A's state."""
    x = x.copy()
    for offset in (0, layout.N_Q):
        x[offset + layout.PSI[2]] = -x[offset + layout.PSI[0]]
        for m in range(4):
            x[offset + layout.THETA[2, m]] = x[offset + layout.THETA[0, (-m) % 4]]
    return x


def _settle(model, omega0, seconds=60.0):
    x = representative_state(model.params, rotor_speed_rad_s=omega0)
    x[layout.POSITION] = [0.0, 0.0, 300.0]
    return model.advance(x, 0.0, 0.005, int(seconds / 0.005), np.zeros(4), model.default_wind)


def test_held_rotor_autorotates_its_own_way_and_lifts(params):
    """Frame held at beta = 5 deg in 10 m/s wind: from below and from above, every rotor settles
    at one autorotation speed, turning its own way (sigma_i), lifting."""
    model = _held_frame_model(params)
    slow, fast = _settle(model, 11.0, seconds=90.0), _settle(model, 20.0)
    omega_slow, omega_fast = layout.rotor_speeds(slow.x), layout.rotor_speeds(fast.x)
    assert np.all(omega_slow > 14.0) and np.all(omega_fast < 16.5)  # it moved toward each other
    np.testing.assert_allclose(omega_slow, omega_fast, rtol=0.01)
    np.testing.assert_array_equal(np.sign(slow.x[layout.N_Q + layout.PSI]), layout.SPIN_SIGN)
    for i in range(4):
        assert fast.outputs[i * N_OUT_PER_ROTOR + R_THRUST] > 200.0


def test_stalled_rotor_winds_down(params):
    """Released far below its autorotation speed (mu > 0.4), a rotor does not start itself."""
    model = _held_frame_model(params)
    result = _settle(model, 8.0, seconds=20.0)
    assert np.all(layout.rotor_speeds(result.x) < 8.0)


def test_mirrored_rotors_lift_equally_at_mirrored_states(params, rng):
    model = _held_frame_model(params)
    x = representative_state(params)
    x[layout.THETA[0]] = np.radians([3.0, 5.5, 4.0, 2.0])
    x[layout.N_Q + layout.THETA[0]] = [0.3, -0.1, 0.2, 0.05]
    x[layout.PSI[0]] = 0.4
    xm = _mirror_of_rotor_a(x)
    out = model.evaluate(xm, np.zeros(4), model.default_wind)[1]
    a = out[0:N_OUT_PER_ROTOR]
    d = out[2 * N_OUT_PER_ROTOR: 3 * N_OUT_PER_ROTOR]
    np.testing.assert_allclose(d, a, rtol=1e-10, atol=1e-9)
    # The flaps differ blade to blade, so a wrong blade mapping would show.
    xr = xm.copy()
    xr[layout.PSI[2]] += 0.3
    d2 = model.evaluate(xr, np.zeros(4), model.default_wind)[1][2 * N_OUT_PER_ROTOR + R_THRUST]
    assert abs(d2 - d[R_THRUST]) > 1e-3


def test_no_wind_no_motion_no_force(model):
    x = representative_state(rotor_speed_rad_s=0.0, coning_deg=0.0)
    parts = model.generalized_forces(x, np.zeros(4), np.zeros(3))
    assert np.all(parts["aero"] == 0.0)
