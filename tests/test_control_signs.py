"""Open-loop braking signs on the full free-flying model (docs/model.md §1-§2): they are what makes
the paper's control law stabilising. Each test compares a braked run with an unbraked one."""

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.states import representative_state

SECONDS = 3.0


@pytest.fixture(scope="module")
def runs(model):
    x0 = representative_state()

    def run(u):
        return model.advance(x0, 0.0, 0.005, int(SECONDS / 0.005), np.asarray(u, float),
                             model.default_wind).x

    base = run(np.zeros(4))
    return base, run


def _attitude_change_deg(runs, u):
    base, run = runs
    return np.degrees(run(u)[layout.ATTITUDE] - base[layout.ATTITUDE])  # (d xi, d beta, d chi)


def test_braking_rotor_1_lowers_beta(runs):
    assert _attitude_change_deg(runs, [-1, 0, 0, 0])[1] < -0.05


def test_braking_rotor_2_raises_beta(runs):
    assert _attitude_change_deg(runs, [0, -1, 0, 0])[1] > 0.05


def test_braking_rotor_3_lowers_xi(runs):
    assert _attitude_change_deg(runs, [0, 0, -1, 0])[0] < -0.05


def test_braking_rotor_4_raises_xi(runs):
    assert _attitude_change_deg(runs, [0, 0, 0, -1])[0] > 0.05


def test_braking_longitudinal_rotors_yaws_positive(runs):
    assert _attitude_change_deg(runs, [-0.5, -0.5, 0, 0])[2] > 0.05


def test_braking_lateral_rotors_yaws_negative(runs):
    assert _attitude_change_deg(runs, [0, 0, -0.5, -0.5])[2] < -0.05


def test_braked_rotor_slows(runs):
    base, run = runs
    slowed = layout.rotor_speeds(run([-1, 0, 0, 0])) - layout.rotor_speeds(base)
    assert slowed[0] < -0.03 and np.all(np.abs(slowed[1:]) < np.abs(slowed[0]))
