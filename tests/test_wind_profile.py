"""Wind profiles: the formulas at the blade elements' heights, and the physics they imply.

Under a profile the wind differs from element to element (the rotors span several metres);
an equilibrium under a profile must equal the uniform-wind equilibrium at the speed the
profile gives at the rotors' height, since that is then the only difference.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.aerodynamics import wind_profile_factor
from sitl.model.equilibrium import solve_equilibrium
from sitl.model.model import Model
from sitl.model.packing import wind_vector
from sitl.model.params import ParameterError, VehicleParams, params_from_dict


def _profiled(**environment) -> VehicleParams:
    base = VehicleParams()
    return replace(base, environment=replace(base.environment, **environment))


def _tilted_state(z_c=900.0):
    x = np.zeros(layout.N_X)
    x[layout.Z_C] = z_c
    x[layout.BETA] = math.radians(20.0)  # a steep frame: elements spread over ~5 m of height
    x[layout.PSI] = [0.3, 1.1, -0.4, 2.0]
    x[layout.THETA.ravel()] = math.radians(4.0)
    x[layout.PSI_DOT] = layout.SPIN_SIGN * 15.0
    return x


@pytest.mark.parametrize("environment, formula", [
    ({"wind_profile": "power_law", "wind_reference_height_m": 10.0, "wind_shear_exponent": 0.2},
     lambda z: (z / 10.0) ** 0.2),
    ({"wind_profile": "log_law", "wind_reference_height_m": 10.0,
      "wind_roughness_length_m": 0.05},
     lambda z: math.log(z / 0.05) / math.log(10.0 / 0.05)),
    ({"wind_profile": "uniform"}, lambda z: 1.0),
])
def test_profile_factor_is_the_formula_at_every_element_height(environment, formula):
    model = Model(_profiled(**environment))
    z = model.element_positions(_tilted_state()[:layout.N_Q])[..., 2].ravel()
    assert z.max() - z.min() > 4.0
    got = [wind_profile_factor(h, model.packed.p) for h in z]
    np.testing.assert_allclose(got, [formula(h) for h in z], rtol=1e-14)


def test_shear_exponent_zero_is_the_uniform_wind_exactly(model):
    flat = Model(_profiled(wind_profile="power_law", wind_shear_exponent=0.0))
    x, u, wind = _tilted_state(), np.zeros(4), wind_vector(10.0, 0.0)
    np.testing.assert_array_equal(flat.derivative(0.0, x, u, wind),
                                  model.derivative(0.0, x, u, wind))


def test_each_element_feels_the_wind_at_its_own_height(model):
    """Reference height at rotor A's hub: its inflow and mu are the uniform ones, its loads not
    (the upper blade elements see more wind than the lower ones)."""
    x, u = _tilted_state(), np.zeros(4)
    beta, hub = x[layout.BETA], model.packed.hub_pos[0]  # hub A at (-l/2, 0, d) in the frame
    z_hub = x[layout.Z_C] - math.sin(beta) * hub[0] + math.cos(beta) * hub[2]
    sheared = Model(_profiled(wind_profile="power_law", wind_reference_height_m=z_hub,
                              wind_shear_exponent=0.3))
    wind = wind_vector(10.0, 0.0)
    uniform_out, sheared_out = model.outputs(x, u, wind), sheared.outputs(x, u, wind)
    assert sheared_out["A.mu"] == pytest.approx(uniform_out["A.mu"], rel=1e-6)
    assert abs(sheared_out["A.torque_nm"] - uniform_out["A.torque_nm"]) > 1e-3


def test_gust_is_added_on_top_of_the_profiled_mean():
    params = _profiled(wind_profile="power_law", wind_reference_height_m=10.0)
    model = Model(params)
    mean, gust = wind_vector(8.0, 30.0), np.array([0.5, -0.3, 0.2])
    at_900 = model.wind_at_height(900.0, np.concatenate([mean, gust]))
    np.testing.assert_allclose(at_900, mean * (900.0 / 10.0) ** (1.0 / 7.0) + gust, rtol=1e-14)


def test_choice_errors_name_the_field_and_the_allowed_values():
    with pytest.raises(ParameterError, match=r"\[environment\] wind_profile = 'cubic': expected "
                                             r"one of 'uniform', 'power_law', 'log_law'"):
        params_from_dict({"environment": {"wind_profile": "cubic"}})
    with pytest.raises(ParameterError, match="wind_profile"):
        _profiled(wind_profile="Power_Law")
    with pytest.raises(ParameterError, match="must exceed wind_roughness_length_m"):
        params_from_dict({"environment": {"wind_profile": "log_law",
                                          "wind_reference_height_m": 0.5,
                                          "wind_roughness_length_m": 1.0}})


@pytest.mark.slow
def test_equilibrium_under_a_profile_is_the_uniform_one_at_the_rotors_speed(params):
    """Power law from a 10 m mast, its speed chosen so that the profile gives 10 m/s at the
    uniform equilibrium's height: the two equilibria must agree. A small exponent keeps the
    shear across the vehicle (rotor A sits 1 m above rotor B at 5 deg) negligible, while the
    mast speed is 9 % below the speed aloft: a profile applied at the wrong height fails."""
    beta = 5.0
    uniform = solve_equilibrium(params, beta).steady
    alpha = 0.02
    mast_speed = 10.0 * (10.0 / uniform.z_ce_m) ** alpha
    profiled = _profiled(wind_profile="power_law", wind_reference_height_m=10.0,
                         wind_shear_exponent=alpha, wind_speed_m_per_s=mast_speed)
    steady = solve_equilibrium(profiled, beta).steady
    assert mast_speed < 9.2
    assert steady.z_ce_m == pytest.approx(uniform.z_ce_m, abs=0.3)
    assert steady.x_ce_m == pytest.approx(uniform.x_ce_m, abs=0.3)
    assert steady.tension_n == pytest.approx(uniform.tension_n, rel=1e-3)
    np.testing.assert_allclose(steady.mu, uniform.mu, atol=3e-4)
    # the brake Newton stops at 0.01 Nm of moment (trim.BRAKE_MOMENT_TOLERANCE_NM), and its
    # path differs (the profiled balance is warm-started): brakes agree to that resolution
    np.testing.assert_allclose(steady.u_nm, uniform.u_nm, atol=0.02)


def test_sim_wind_shear_is_a_sitl_parameter_within_its_range():
    from sitl.truth_stream import SimParameters
    table = SimParameters(10.0, 0.0, 1.0 / 7.0)
    assert "SIM_WIND_SHEAR" in table.names
    assert table.get("SIM_WIND_SHEAR") == pytest.approx(1.0 / 7.0)
    assert not table.set("SIM_WIND_SHEAR", 1.5)
    assert table.set("SIM_WIND_SHEAR", 0.3) and table.get("SIM_WIND_SHEAR") == 0.3
