"""Independent symbolic check of the compiled multibody mechanics (A(q) and B(q, q_dot)).

`sitl.model.mechanics.mass_and_bias` builds the mass matrix A and the velocity-product + gravity
vector B of  A q_ddot + B = Q  from hand-written Jacobians, angular velocities and velocity-
product accelerations (the "J^T M J" form). A sign slip in any of those, or in how the hub offset,
the hinge offset or the flap rotation enter, would still give a symmetric, positive-definite A and
a plausible-looking B, so the simulation would run and simply be wrong.

This module derives the same quantities a completely different way: with sympy it writes the
Lagrangian L = T - V of a REDUCED vehicle (the frame, one hub, one blade;
q = [x_c, y_c, z_c, xi, beta, chi, psi, theta]) directly from the model's stated conventions —
passive rotations C_f = R_x(xi) R_y(beta) R_z(chi), C_a = R_z(psi) C_f, C_b = R_y(-theta) C_a,
body angular velocities from  omega~ = -C_dot C^T,  centre-of-mass velocities by differentiating
positions — and then forms
    A_ij = d2T / dqd_i dqd_j,     B_i = sum_j (d2L / dqd_i dq_j) qd_j - dL/dq_i.
Nothing from the numeric kinematics is imported for the symbolic side. Agreement is required at
random states to rtol 1e-9, for the default rotor-D geometry and for a made-up asymmetric hub
position / masses / SPD frame inertia / gravity (so compensating sign errors cannot cancel).

The derivation carries a flap-sign symbol s (C_b = R_y(-s theta) C_a; s = 1 is the model's
convention), so the negative control — the same comparison with the flap sign flipped, the hub
position mirrored, or gravity reversed — costs no second derivation and proves the check has teeth.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sitl.model.model import Model
from sitl.model.packing import (
    P_BLADE_MASS,
    P_FRAME_MASS,
    P_G,
    P_HUB_MASS,
    P_HUB_RADIUS,
    P_TIP_RADIUS,
    pack,
)
from sitl.model.params import VehicleParams

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

RTOL = 1e-9
B_ATOL = 1e-9
N_STATES = 24
N_Q = 8


# --------------------------------------------------------------------------------------------
# Symbolic side: written from the conventions only.
# --------------------------------------------------------------------------------------------
def _rx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), sp.sin(a)], [0, -sp.sin(a), sp.cos(a)]])


def _ry(a):
    return sp.Matrix([[sp.cos(a), 0, -sp.sin(a)], [0, 1, 0], [sp.sin(a), 0, sp.cos(a)]])


def _rz(a):
    return sp.Matrix([[sp.cos(a), sp.sin(a), 0], [-sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def _derive():
    """Returns (f_A, f_B): lambdified A and B as functions of (q, qd, params, s)."""
    q = sp.symbols("x_c y_c z_c xi beta chi psi theta", real=True)
    qd = sp.symbols("xd_c yd_c zd_c xid betad chid psid thetad", real=True)
    x_c, y_c, z_c, xi, beta, chi, psi, theta = q
    m_f, m_h, m_b, r_h, l_b, g = sp.symbols("m_f m_h m_b r_h L_b g", real=True)
    i_sym = sp.symbols("I_xx I_xy I_xz I_yy I_yz I_zz", real=True)
    i_f = sp.Matrix([[i_sym[0], i_sym[1], i_sym[2]],
                     [i_sym[1], i_sym[3], i_sym[4]],
                     [i_sym[2], i_sym[4], i_sym[5]]])
    hub = sp.Matrix(sp.symbols("p_x p_y p_z", real=True))
    s = sp.Symbol("s", real=True)  # flap sign: 1 = the model's convention

    c_f = _rx(xi) * _ry(beta) * _rz(chi)  # inertial -> frame; rows x2, y2, z2
    c_a = _rz(psi) * c_f  # azimuth frame of blade n = 0
    c_b = _ry(-s * theta) * c_a  # blade frame (paper's R_{-theta,y})

    def time_derivative(expr):
        return sum((sp.diff(expr, qi) * qdi for qi, qdi in zip(q, qd)), sp.S.Zero)

    def body_omega(c):
        """omega in body coordinates from omega~ = -C_dot C^T (C: inertial -> body)."""
        w = -c.applyfunc(time_derivative) * c.T
        return sp.Matrix([w[2, 1], w[0, 2], w[1, 0]])

    r_frame = sp.Matrix([x_c, y_c, z_c])
    r_hub = r_frame + c_f.T * hub
    r_hinge = r_hub + r_h * c_a[0, :].T
    r_blade = r_hinge + (l_b / 2) * c_b[0, :].T
    bodies = [
        (m_f, r_frame, c_f, i_f),
        (m_h, r_hub, c_a, sp.diag(m_h * r_h**2 / 4, m_h * r_h**2 / 4, m_h * r_h**2 / 2)),
        (m_b, r_blade, c_b, sp.diag(0, m_b * l_b**2 / 12, m_b * l_b**2 / 12)),
    ]
    kinetic = sp.S.Zero
    potential = sp.S.Zero
    for mass, r_com, c_body, inertia in bodies:
        v = r_com.applyfunc(time_derivative)
        w = body_omega(c_body)
        kinetic += mass * (v.T * v)[0] / 2 + (w.T * inertia * w)[0] / 2
        potential += mass * g * r_com[2]
    lagrangian = kinetic - potential

    dl_dqd = [sp.diff(lagrangian, a) for a in qd]
    a_mat = sp.Matrix(N_Q, N_Q, lambda i, j: sp.diff(dl_dqd[i], qd[j]))
    b_vec = sp.Matrix([sum((sp.diff(dl_dqd[i], q[j]) * qd[j] for j in range(N_Q)), sp.S.Zero)
                       - sp.diff(lagrangian, q[i]) for i in range(N_Q)])

    args = [*q, *qd, m_f, m_h, m_b, r_h, l_b, g, *i_sym, *hub, s]
    return sp.lambdify(args, a_mat, modules="numpy", cse=True), \
        sp.lambdify(args, b_vec, modules="numpy", cse=True)


@pytest.fixture(scope="module")
def symbolic():
    return _derive()


# --------------------------------------------------------------------------------------------
# Numeric side: the code under test, and the parameter sets.
# --------------------------------------------------------------------------------------------
def _reduced(hub_pos, *, mass_scale=(1.0, 1.0, 1.0), hub_radius=None, tip_radius=None,
             gravity=None, frame_inertia=None):
    full = pack(VehicleParams())
    p = full.p.copy()
    p[P_FRAME_MASS] *= mass_scale[0]
    p[P_HUB_MASS] *= mass_scale[1]
    p[P_BLADE_MASS] *= mass_scale[2]
    if hub_radius is not None:
        p[P_HUB_RADIUS] = hub_radius
    if tip_radius is not None:
        p[P_TIP_RADIUS] = tip_radius
    if gravity is not None:
        p[P_G] = gravity
    inertia = full.frame_inertia.copy() if frame_inertia is None else np.array(frame_inertia)
    return full._replace(p=p, hub_pos=np.array(hub_pos, dtype=float).reshape(1, 3),
                         spin=full.spin[2:3].copy(), frame_inertia=inertia, n_blades=1,
                         free=np.ones(N_Q))


def _random_spd(rng):
    m = rng.normal(size=(3, 3))
    return m @ m.T + 0.5 * np.eye(3)


def _cases():
    full = pack(VehicleParams())
    rng = np.random.default_rng(20260)
    return {
        "rotor_D_default": _reduced(full.hub_pos[2]),
        "asymmetric_made_up": _reduced([1.3, -0.7, 0.2], mass_scale=(0.37, 2.3, 1.7),
                                       hub_radius=0.41, tip_radius=2.2, gravity=7.3,
                                       frame_inertia=_random_spd(rng)),
    }


CASES = _cases()


def _sym_params(packed, *, hub_sign=1.0, gravity_sign=1.0):
    p, i_f, hub = packed.p, packed.frame_inertia, packed.hub_pos[0]
    return [p[P_FRAME_MASS], p[P_HUB_MASS], p[P_BLADE_MASS], p[P_HUB_RADIUS],
            p[P_TIP_RADIUS] - p[P_HUB_RADIUS], gravity_sign * p[P_G],
            i_f[0, 0], i_f[0, 1], i_f[0, 2], i_f[1, 1], i_f[1, 2], i_f[2, 2],
            *(hub_sign * hub)]


def _states(seed, n=N_STATES):
    """Random (q, qd): positions +-5 m, xi/beta/chi/theta +-1 rad, psi over a full turn,
    linear velocities +-5 m/s, angular rates +-3 rad/s."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-1, 1, 3),
                            [rng.uniform(-np.pi, np.pi)], [rng.uniform(-1, 1)]])
        qd = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-3, 3, 5)])
        out.append((q, qd))
    return out


def _compare(symbolic, packed, *, seed=1, flap_sign=1.0, hub_sign=1.0, gravity_sign=1.0,
             zero_velocity=False):
    """Max over random states of (|dA|/max|A|, |dB|/(max|B| + atol)), numeric vs symbolic."""
    f_a, f_b = symbolic
    model = Model(packed=packed)
    assert model.n_q == N_Q
    params = _sym_params(packed, hub_sign=hub_sign, gravity_sign=gravity_sign)
    err_a = err_b = 0.0
    for q, qd in _states(seed):
        if zero_velocity:
            qd = np.zeros(N_Q)
        a_num = model.mass_matrix(q)
        b_num = model.bias(q, qd)
        a_sym = np.asarray(f_a(*q, *qd, *params, flap_sign), dtype=float)
        b_sym = np.asarray(f_b(*q, *qd, *params, flap_sign), dtype=float).ravel()
        assert a_num.shape == (N_Q, N_Q) and b_num.shape == (N_Q,)
        assert np.all(np.isfinite(a_num)) and np.all(np.isfinite(b_num))
        err_a = max(err_a, np.max(np.abs(a_num - a_sym)) / np.max(np.abs(a_sym)))
        err_b = max(err_b, np.max(np.abs(b_num - b_sym)) / (np.max(np.abs(b_sym)) + B_ATOL))
    return err_a, err_b


# --------------------------------------------------------------------------------------------
# Tests
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", list(CASES))
def test_mass_matrix_matches_symbolic_lagrangian(symbolic, case):
    err_a, _ = _compare(symbolic, CASES[case], seed=11)
    assert err_a <= RTOL, f"{case}: max |A_num - A_sym| / max|A_sym| = {err_a:.3e}"


@pytest.mark.parametrize("case", list(CASES))
def test_bias_matches_symbolic_lagrangian(symbolic, case):
    _, err_b = _compare(symbolic, CASES[case], seed=12)
    assert err_b <= RTOL, f"{case}: max |B_num - B_sym| / max|B_sym| = {err_b:.3e}"


@pytest.mark.parametrize("case", list(CASES))
def test_gravity_part_of_bias_matches(symbolic, case):
    """B(q, 0) is the gravity term alone: isolates V from the velocity products."""
    _, err_b = _compare(symbolic, CASES[case], seed=13, zero_velocity=True)
    assert err_b <= RTOL, f"{case}: gravity-only B mismatch {err_b:.3e}"


def test_symbolic_side_sanity(symbolic):
    """The symbolic A itself: symmetric, positive definite, translational block = total mass."""
    packed = CASES["asymmetric_made_up"]
    params = _sym_params(packed)
    p = packed.p
    total = p[P_FRAME_MASS] + p[P_HUB_MASS] + p[P_BLADE_MASS]
    for q, qd in _states(14, n=5):
        a_sym = np.asarray(symbolic[0](*q, *qd, *params, 1.0), dtype=float)
        np.testing.assert_allclose(a_sym, a_sym.T, rtol=0, atol=1e-12 * np.abs(a_sym).max())
        assert np.linalg.eigvalsh(a_sym).min() > 0
        np.testing.assert_allclose(a_sym[:3, :3], total * np.eye(3), atol=1e-12 * total)


def _assert_mismatch(symbolic, packed, **perturbation):
    """The comparison must FAIL, by far more than the tolerance, for a perturbed symbolic model."""
    err_a, err_b = _compare(symbolic, packed, seed=15, **perturbation)
    assert max(err_a, err_b) > 1e3 * RTOL, (
        f"perturbation {perturbation} went unnoticed: err_A = {err_a:.3e}, err_B = {err_b:.3e}")
    return err_a, err_b


@pytest.mark.parametrize("case", list(CASES))
def test_negative_controls_are_detected(symbolic, case):
    packed = CASES[case]
    err_a, err_b = _assert_mismatch(symbolic, packed, flap_sign=-1.0)  # theta flaps down
    assert err_a > 1e3 * RTOL and err_b > 1e3 * RTOL
    err_a, err_b = _assert_mismatch(symbolic, packed, hub_sign=-1.0)  # hub mirrored through C
    assert err_a > 1e3 * RTOL and err_b > 1e3 * RTOL
    err_a, err_b = _assert_mismatch(symbolic, packed, gravity_sign=-1.0)  # gravity reversed
    assert err_a <= RTOL < 1e3 * RTOL < err_b  # gravity does not enter A
