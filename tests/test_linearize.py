"""The linear model at the periodic equilibrium (analysis/linearize.py).

The multiblade transform is checked exactly on its own; the averaged model against the
nonlinear model on a brake pulse (the issue's goal: within 10 % of the peak); the closed loop
uses the flight controller's own default gains.
"""

import math
from dataclasses import fields

import numpy as np
import pytest

from analysis import linearize as lin
from flight_controller.attitude import AttitudeGains
from sitl.model import layout


def _random_state(rng):
    x = np.zeros(layout.N_X)
    x[layout.PSI] = rng.uniform(-50.0, 50.0, 4)
    x[layout.THETA.ravel()] = rng.normal(0.05, 0.03, 16)
    x[layout.PSI_DOT] = layout.SPIN_SIGN * rng.uniform(10.0, 20.0, 4)
    x[layout.N_Q + layout.THETA.ravel()] = rng.normal(0.0, 0.3, 16)
    return x


def test_multiblade_coordinates_rebuild_the_flaps(rng):
    x = _random_state(rng)
    for i in range(layout.N_ROTORS):
        beta, _ = lin._multiblade(x, i)
        azimuths = x[layout.PSI[i]] + 0.5 * math.pi * np.arange(4)
        rebuilt = (beta[0] + beta[1] * np.cos(azimuths) + beta[2] * np.sin(azimuths)
                   + beta[3] * (-1.0) ** np.arange(4))
        np.testing.assert_allclose(rebuilt, x[layout.THETA[i]], atol=1e-14)


def test_transform_is_the_derivative_of_the_multiblade_map(rng):
    """T = dx/dz: moving a multiblade state by h moves x by T h, to second order."""
    x = _random_state(rng)
    t_mat = lin.transform(x)

    def z_of(state):
        z = state.copy()
        for i in range(layout.N_ROTORS):
            beta, beta_dot = lin._multiblade(state, i)
            z[layout.THETA[i]], z[layout.N_Q + layout.THETA[i]] = beta, beta_dot
        return z

    dx = 1e-6 * rng.normal(size=layout.N_X)
    np.testing.assert_allclose(z_of(x + dx) - z_of(x), np.linalg.solve(t_mat, dx),
                               atol=1e-10)


def test_paper_gains_are_the_flight_controllers_defaults():
    ours, theirs = lin.PaperGains(), AttitudeGains()
    for f in fields(ours):
        assert getattr(ours, f.name) == getattr(theirs, f.name), f.name


@pytest.fixture(scope="module")
def at_five_degrees(params):
    start = lin.operating_point(params, 5.0)
    model, full = lin.averaged_model(params, start)
    return start, model, full


@pytest.mark.slow
def test_linear_model_follows_the_nonlinear_one_on_a_brake_pulse(params, at_five_degrees):
    start, model, _ = at_five_degrees
    check = lin.pulse_comparison(params, start, model, horizon_s=20.0)
    assert check.max_error_percent <= 10.0, check.worst_output
    beta = model.output_names.index("beta")
    assert check.nonlinear[:, beta].min() < -1e-4  # braking rotor A pitches the nose down


def test_rotor_azimuths_drop_out_of_the_averaged_model(at_five_degrees):
    _, _, full = at_five_degrees
    assert np.abs(full[:, layout.PSI]).max() < 1e-2 * np.abs(full).max()


def test_paper_gains_damp_a_one_minute_oscillation(at_five_degrees):
    """The closed-loop yaw-step oscillation (period ~60 s in flight) is a mode of the model."""
    _, model, _ = at_five_degrees
    a_cl, names = lin.closed_loop(model)
    slow = [m for m in lin.modes(a_cl, names) if 40.0 < m.period_s < 80.0]
    assert any(m.damping_ratio > 0.0 and "yaw" in m.name for m in slow), slow
    assert np.linalg.eigvals(a_cl).real.max() < 0.0


def test_saved_model_loads_into_python_control(tmp_path, at_five_degrees):
    control = pytest.importorskip("control")
    _, model, _ = at_five_degrees
    model.save(tmp_path / "m.npz")
    data = np.load(tmp_path / "m.npz")
    sys = control.ss(data["A"], data["B"], data["C"], data["D"],
                     states=list(data["state_names"]), inputs=list(data["input_names"]),
                     outputs=list(data["output_names"]))
    assert sys.nstates == len(model.state_names) == 48
    np.testing.assert_allclose(np.sort_complex(sys.poles()),
                               np.sort_complex(np.linalg.eigvals(model.a)), rtol=1e-9)
