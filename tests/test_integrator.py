"""The compiled RK4 path: fourth-order convergence, agreement with scipy's solve_ivp, purity,
and divergence reported with the time and the quantity."""

from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.model import DivergenceError, Model
from sitl.model.simulation import reference_solution, simulate
from sitl.model.states import representative_state

T_END = 2.0


@pytest.fixture(scope="module")
def reference(model):
    return reference_solution(model, representative_state(), T_END, t_eval=[T_END],
                              rtol=1e-10, atol=1e-10)


def _error(model, reference, dt):
    final = simulate(model, representative_state(), T_END, dt, sample_every=int(T_END / dt)).x[-1]
    return np.abs(final - reference.x[-1])[: layout.N_Q].max()


def test_compiled_rk4_agrees_with_solve_ivp(model, reference):
    assert _error(model, reference, 0.0025) < 1e-6


def test_rk4_converges_at_fourth_order(model, reference):
    coarse, fine = _error(model, reference, 0.02), _error(model, reference, 0.01)
    assert 8.0 < coarse / fine < 32.0  # 16 for an exact fourth-order method


def test_derivative_is_pure(model):
    x = representative_state()
    first = model.derivative(0.0, x, np.zeros(4), model.default_wind)
    model.derivative(0.0, x * 1.01, -np.ones(4), model.default_wind * 2)  # unrelated call
    again = model.derivative(5.0, x, np.zeros(4), model.default_wind)
    np.testing.assert_array_equal(first, again)


def test_runs_are_deterministic(model):
    x = representative_state()
    a = model.advance(x, 0.0, 0.005, 400, np.zeros(4), model.default_wind).x
    b = model.advance(x, 0.0, 0.005, 400, np.zeros(4), model.default_wind).x
    np.testing.assert_array_equal(a, b)


def test_non_finite_state_is_reported_with_its_name(model):
    x = representative_state()
    x[layout.N_Q + layout.BETA] = np.nan
    with pytest.raises(DivergenceError, match=r"t = 0.000 s: .*beta_dot"):
        model.advance(x, 0.0, 0.005, 10, np.zeros(4), model.default_wind)


def test_fall_to_the_ground_is_reported(params):
    """Without tether or lift, the vehicle falls: reported when z_c crosses zero."""
    model = Model(params, aero=False, tether=False)
    x = representative_state()
    x[layout.Z_C] = 20.0
    with pytest.raises(DivergenceError, match="on the ground") as err:
        model.advance(x, 0.0, 0.005, 1000, np.zeros(4), np.zeros(3))
    assert err.value.t == pytest.approx(np.sqrt(2 * 20.0 / 9.81), abs=0.01)
    assert err.value.state[layout.Z_C] >= 0.0  # the last healthy state is kept


def test_flap_limit_is_reported(params):
    tight = replace(params, limits=replace(params.limits, max_flap_deg=4.5))
    model = Model(tight)
    with pytest.raises(DivergenceError, match=r"theta_[ABDE]\d \[deg\]"):
        model.advance(representative_state(), 0.0, 0.005, 2000, np.zeros(4), model.default_wind)


def test_rotor_overspeed_is_reported(params):
    """Held in the wind, the rotors spin up toward 15 rad/s: past a 14 rad/s limit, that is."""
    low = replace(params, limits=replace(params.limits, max_rotor_speed_rad_per_s=14.0))
    free = np.ones(layout.N_Q)
    free[: layout.N_FRAME] = 0.0
    model = Model(low, tether=False, free=free)
    with pytest.raises(DivergenceError, match=r"rotor speed sigma\*psi_\d_dot"):
        model.advance(representative_state(), 0.0, 0.005, 4000, np.zeros(4), model.default_wind)


def test_simulate_samples_and_validates_the_horizon(model):
    traj = simulate(model, representative_state(), 0.5, 0.005, sample_every=10)
    assert traj.t.shape == (11,) and traj.x.shape == (11, 52)
    assert traj.t[-1] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="multiple of dt"):
        simulate(model, representative_state(), 0.503, 0.005)


def _fly_steps(model, forget: bool):
    """60 single steps as the SITL takes them: u changing every 2 or 3 steps (the control
    ticks), the wind once; forget=True clears the memo before each step."""
    x, wind = representative_state(), model.default_wind
    states = []
    for k in range(60):
        u = np.full(4, -0.1 - 0.01 * (k // 3 + (k % 5 == 2)))
        if k == 30:
            wind = wind * 1.2
        if forget:
            model._memo = None
        step = model.advance(x, k * 0.004, 0.004, 1, u, wind)
        x = step.x
        states.append(np.concatenate((step.x, step.outputs, step.x_dot)))
    return np.array(states)


def test_the_memo_of_the_last_evaluation_changes_no_bit(params):
    """Starting a step from the last step's final evaluation (same state, u and wind) saves
    one of five evaluations and must give bitwise the result of evaluating again."""
    np.testing.assert_array_equal(_fly_steps(Model(params), forget=False),
                                  _fly_steps(Model(params), forget=True))


def test_the_memo_is_used_exactly_when_state_u_and_wind_match(params):
    model = Model(params)
    x, u, wind = representative_state(), np.full(4, -0.2), model.default_wind
    first = model.advance(x, 0.0, 0.004, 1, u, wind)
    moved = first.x.copy()
    moved[0] += 1e-9
    for start, next_u, next_wind, used in ((first.x, u, wind, True),
                                           (first.x, u * 1.01, wind, False),
                                           (first.x, u, wind * 1.01, False),
                                           (moved, u, wind, False)):
        model._memo = None
        honest = model.advance(start, 0.004, 0.004, 1, next_u, next_wind).x
        model.advance(x, 0.0, 0.004, 1, u, wind)
        model._memo[3][:] = 0.0  # a poisoned first stage shows whether it was taken
        step = model.advance(start, 0.004, 0.004, 1, next_u, next_wind).x
        assert (not np.array_equal(step, honest)) == used
