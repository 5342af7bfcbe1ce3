"""The multibody mechanics: A symmetric positive definite, energy and momentum conserved,
every generalized force equal to the virtual work of its physical force (finite differences)."""

from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.model import Model
from sitl.model.states import random_states


def test_mass_matrix_symmetric_positive_definite(free_model, rng):
    for x in random_states(rng, 50, angle_rad=1.0):
        a_mat = free_model.mass_matrix(x[: layout.N_Q])
        assert np.abs(a_mat - a_mat.T).max() <= 1e-12 * np.abs(a_mat).max()
        assert np.linalg.eigvalsh(a_mat).min() > 0.0


def test_mass_matrix_equals_kinetic_energy_hessian(free_model, rng):
    """T = 1/2 qd^T A qd, with T summed body by body through the momenta (independent path)."""
    x = random_states(rng, 1)[0]
    q, qd = x[: layout.N_Q], x[layout.N_Q:]
    kinetic = free_model.energy(x)[0]
    assert kinetic == pytest.approx(0.5 * qd @ free_model.mass_matrix(q) @ qd, rel=1e-13)
    # Linear momentum is A's translation rows times qd.
    linear, _ = free_model.momenta(x)
    np.testing.assert_allclose(linear, free_model.mass_matrix(q)[:3] @ qd, rtol=1e-12, atol=1e-9)


def _gentle_state(rng):
    """Spinning rotors, small frame rates, high enough to fall freely for 10 s."""
    x = random_states(rng, 1, angle_rad=0.1, rate_rad_s=0.05)[0]
    x[layout.Z_C] = 1000.0
    return x


def test_energy_conserved_without_forces(free_model, rng):
    x0 = _gentle_state(rng)
    e0 = sum(free_model.energy(x0))
    x = x0
    for _ in range(10):
        x = free_model.advance(x, 0.0, 0.002, 500, np.zeros(4), np.zeros(3)).x  # 10 s in all
        assert sum(free_model.energy(x)) == pytest.approx(e0, rel=1e-9)
    # The run really exercised the flaps and the frame: something moved.
    assert np.abs(x[layout.THETA] - x0[layout.THETA]).max() > 1e-3


def test_braking_dissipates_energy(free_model, rng):
    x0 = _gentle_state(rng)
    e0 = sum(free_model.energy(x0))
    x = free_model.advance(x0, 0.0, 0.002, 1000, -np.ones(4), np.zeros(3)).x
    omega0 = layout.rotor_speeds(x0)
    omega = layout.rotor_speeds(x)
    assert np.all(omega < omega0)
    assert sum(free_model.energy(x)) < e0 - 100.0


@pytest.mark.parametrize("brake", [0.0, -1.0])
def test_momentum_conserved_without_gravity(params, rng, brake):
    """Brakes act between hub and frame, so they conserve momentum too."""
    weightless = replace(params, environment=replace(params.environment, gravity_m_per_s2=0.0))
    model = Model(weightless, aero=False, tether=False)
    x0 = _gentle_state(rng)
    lin0, ang0 = model.momenta(x0)
    x = model.advance(x0, 0.0, 0.002, 4000, np.full(4, brake), np.zeros(3)).x
    lin, ang = model.momenta(x)
    np.testing.assert_allclose(lin, lin0, atol=1e-6 * (1 + np.abs(lin0).max()))
    np.testing.assert_allclose(ang, ang0, atol=1e-7 * np.abs(ang0).max())


def _numeric_gradient(fun, q, h=1e-6):
    grad = np.zeros((len(q),) + np.shape(fun(q)))
    for j in range(len(q)):
        dq = np.zeros(len(q))
        dq[j] = h
        grad[j] = (fun(q + dq) - fun(q - dq)) / (2 * h)
    return grad


def test_gravity_is_gradient_of_potential(free_model, rng):
    """At zero velocity B is the gravity term dV/dq."""
    q = random_states(rng, 1, angle_rad=1.0)[0][: layout.N_Q]
    grad = _numeric_gradient(lambda qq: free_model.energy(np.r_[qq, np.zeros(layout.N_Q)])[1], q)
    np.testing.assert_allclose(free_model.bias(q, np.zeros(layout.N_Q)), grad,
                               atol=1e-6 * np.abs(grad).max())


def test_aerodynamic_forces_do_their_virtual_work(model, rng):
    """Q_aero[j] = sum over elements of F_e . d(position_e)/dq_j."""
    x = random_states(rng, 1, angle_rad=0.3)[0]
    parts = model.generalized_forces(x, np.zeros(4), np.array([10.0, 2.0, -1.0]))
    forces = parts["element_forces"]
    q = x[: layout.N_Q]
    d_pos = _numeric_gradient(model.element_positions, q)  # (n_q, rotors, blades, elements, 3)
    virtual = np.einsum("jrbek,rbek->j", d_pos, forces)
    assert np.abs(parts["aero"]).max() > 10.0
    np.testing.assert_allclose(parts["aero"], virtual, atol=1e-6 * np.abs(virtual).max())


def test_brake_torque_is_a_hub_frame_torque_pair(model, rng):
    """sigma_i u_i on psi_i is the virtual work of +tau on the hub and -tau on the frame."""
    x = random_states(rng, 1)[0]
    u = np.array([-0.3, -0.7, -0.2, -1.0])
    brake = model.generalized_forces(x, u, np.zeros(3))["brake"]
    expected = np.zeros(layout.N_Q)
    expected[layout.PSI] = layout.SPIN_SIGN * u
    np.testing.assert_array_equal(brake, expected)


def test_tether_force_acts_at_c(model):
    """The tether pulls C toward the anchor and down, and nothing else."""
    from sitl.model.states import representative_state

    x = representative_state()
    tether = model.generalized_forces(x, np.zeros(4), np.zeros(3))["tether"]
    assert tether[0] < 0.0 and tether[2] < 0.0 and tether[1] == 0.0
    assert np.all(tether[3:] == 0.0)


def test_block_arrow_solve_matches_dense_solve(free_model, rng):
    from sitl.model.derivative import arrow_solve

    for x in random_states(rng, 10, angle_rad=1.0):
        a_mat = free_model.mass_matrix(x[: layout.N_Q])
        rhs = rng.normal(size=layout.N_Q)
        y = rhs.copy()
        assert arrow_solve(a_mat.copy(), y, layout.N_ROTORS, layout.BLADES_PER_ROTOR)
        np.testing.assert_allclose(y, np.linalg.solve(a_mat, rhs), rtol=1e-9, atol=1e-12)
    # Outside its block structure only the frame and its own rotor may couple.
    a_mat = free_model.mass_matrix(random_states(rng, 1)[0][: layout.N_Q])
    a_block = a_mat[layout.psi_index(0):layout.psi_index(1), layout.psi_index(1):]
    assert np.all(a_block == 0.0)
    indefinite = -np.eye(layout.N_Q)
    assert not arrow_solve(indefinite, np.ones(layout.N_Q), 4, 4)
