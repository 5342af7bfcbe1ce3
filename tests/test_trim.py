"""Trim: rotors in periodic autorotation, moments balanced by brakes, tether balancing the rest."""

from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.params import VehicleParams
from sitl.model.tether import solve_catenary
from sitl.model.trim import TrimError, trim


@pytest.fixture(scope="module")
def trimmed():
    return trim(VehicleParams(), 4.5)


def test_rotors_autorotate_their_own_way(trimmed):
    assert np.all(trimmed.rotor_speed_rad_s > 10.0)
    np.testing.assert_array_equal(np.sign(trimmed.x[layout.N_Q + layout.PSI]), layout.SPIN_SIGN)


def test_brakes_balance_pitch_and_yaw(trimmed):
    assert np.all(np.abs(trimmed.mean_moment_nm) < 0.1)
    assert np.all((trimmed.brakes_nm >= -1.0) & (trimmed.brakes_nm <= 0.0))
    assert trimmed.brakes_nm[0] < -0.05  # the upwind rotor holds beta, as in the paper
    assert trimmed.brakes_nm[2] == trimmed.brakes_nm[3] < 0.0  # lateral pair holds yaw


def test_tether_balances_the_force(trimmed, params):
    x = trimmed.x
    assert x[layout.BETA] == pytest.approx(np.radians(4.5))
    assert np.all(x[layout.N_Q: layout.N_Q + layout.N_FRAME] == 0.0)
    w = params.tether.linear_density_kg_per_m * params.environment.gravity_m_per_s2
    sol = solve_catenary(np.hypot(x[0], x[1]), x[2], params.tether.length_m, w,
                         params.tether.axial_stiffness_n)
    assert sol.horizontal_tension_n == pytest.approx(trimmed.tether_horizontal_n, rel=1e-6)
    assert sol.vertical_tension_n == pytest.approx(trimmed.tether_vertical_n, rel=1e-6)
    assert sol.regime == "suspended"


def test_no_wind_is_refused(params):
    calm = replace(params, environment=replace(params.environment, wind_speed_m_per_s=0.0))
    with pytest.raises(TrimError, match="needs wind"):
        trim(calm, 4.5)


def test_too_little_wind_to_lift_is_refused(params):
    weak = replace(params, environment=replace(params.environment, wind_speed_m_per_s=3.0))
    with pytest.raises(TrimError, match="cannot lift"):
        trim(weak, 4.5)
