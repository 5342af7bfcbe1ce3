"""Equilibria: result fields, statuses, and agreement with closed-loop flight from the offline
runner (the steady-state solver must land where the paper's controller settles)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from analysis.paper import MU_VALID_RANGE
from gcs_tools.offline import SIGNALS, run_offline
from gcs_tools.scenario import scenario_from_dict
from sitl.model.equilibrium import (
    CONVERGED,
    INFEASIBLE,
    NOT_CONVERGED,
    PROFILE_POINTS,
    solve_equilibria,
)
from sitl.model.trim import trim


@pytest.fixture(scope="module")
def by_length(params):
    return solve_equilibria(params, 4.5, [500.0, 1000.0, 1500.0])


def test_converged_point_reports_every_quantity(by_length, params):
    e = by_length[1]
    assert e.status == CONVERGED and e.converged and e.reason == ""
    s = e.steady
    assert s.tether_regime == "suspended" and s.tether_clear and s.lift_margin_n > 0.0
    for field in (s.mu, s.omega_rad_s, s.u_nm, s.thrust_n):
        assert field.shape == (4,) and np.all(np.isfinite(field))
    low, high = MU_VALID_RANGE
    assert np.all((low < s.mu) & (s.mu < high))
    assert np.all((s.u_nm >= -1.0) & (s.u_nm <= 0.0)) and s.u_nm[0] < 0.0
    assert np.all(np.abs(s.moment_residual_nm) < 0.05) and abs(s.side_force_n) < 1.0
    assert s.tension_n == pytest.approx(math.hypot(s.tether_horizontal_n, s.tether_vertical_n))
    w = params.tether.linear_density_kg_per_m * params.environment.gravity_m_per_s2
    assert s.lift_margin_n == pytest.approx(s.tether_vertical_n - w * 1000.0)
    # the profile runs from the anchor to C
    assert s.profile_z_m.shape == (PROFILE_POINTS,)
    assert s.profile_horizontal_m[0] == 0.0 and s.profile_z_m[0] == 0.0
    assert s.profile_horizontal_m[-1] == pytest.approx(s.x_ce_m, rel=1e-9)
    assert s.profile_z_m[-1] == pytest.approx(s.z_ce_m, rel=1e-9)


def test_same_as_trim(by_length, params):
    t = trim(params, 4.5)
    s = by_length[1].steady
    assert s.z_ce_m == pytest.approx(t.x[2], rel=1e-12)
    assert s.x_ce_m == pytest.approx(t.x[0], rel=1e-12)
    np.testing.assert_array_equal(s.u_nm, t.brakes_nm)


def test_tether_length_moves_position_not_loads(by_length):
    z = [e.steady.z_ce_m for e in by_length]
    x = [e.steady.x_ce_m for e in by_length]
    assert z[0] < z[1] < z[2] and x[0] < x[1] < x[2]
    assert by_length[0].steady.tension_n == pytest.approx(by_length[2].steady.tension_n, rel=1e-9)
    np.testing.assert_array_equal(by_length[0].steady.mu, by_length[2].steady.mu)


def test_tiny_wind_is_infeasible_with_a_reason(params):
    calm = replace(params, environment=replace(params.environment, wind_speed_m_per_s=0.0))
    e = solve_equilibria(calm, 5.0, [1000.0])[0]
    assert e.status == INFEASIBLE and e.steady is None and "needs wind" in e.reason
    weak = replace(params, environment=replace(params.environment, wind_speed_m_per_s=1.0))
    e = solve_equilibria(weak, 5.0, [1000.0])[0]
    assert e.status == INFEASIBLE and e.steady is None and e.reason


def test_unbalanced_moment_is_not_converged(params):
    # At 20 deg the upwind brake saturates before the pitching moment is balanced.
    e = solve_equilibria(params, 20.0, [1000.0])[0]
    assert e.status == NOT_CONVERGED and e.steady is None
    assert "moment" in e.reason and "Nm" in e.reason


@pytest.mark.slow
def test_equilibrium_is_where_closed_loop_flight_stays(params):
    """Release the vehicle at the 5-deg equilibrium under the paper's controller (offline
    runner, 300 s): a wrong position, tension or brake would set it moving within seconds
    (the tether is stiff, the vehicle 72 kg). The averages over the last 50 s sit on the
    solver's numbers. (Flying to it from the 4.5-deg equilibrium instead takes ~2000 s, time
    constant ~350 s; docs/equilibria.md records that run: it lands within 0.2 m.)"""
    e = solve_equilibria(params, 5.0)[0].steady
    scenario = scenario_from_dict({"name": "hold", "duration_s": 300.0,
                                   "initial": {"beta_ref_deg": 5.0},
                                   "simulation": {"record_interval_s": 0.1}}, SIGNALS)
    run = run_offline(scenario)
    assert run.divergence is None
    ts = run.timeseries
    last = ts["t_s"] >= 250.0
    assert np.mean(ts["z_c_m"][last]) == pytest.approx(e.z_ce_m, abs=0.2)
    assert np.mean(ts["x_c_m"][last]) == pytest.approx(e.x_ce_m, abs=0.2)
    assert np.abs(ts["y_c_m"]).max() < 0.1
    assert np.mean(ts["tension_n"][last]) == pytest.approx(e.tension_n, rel=0.002)
    for k, rotor in enumerate("ABDE"):
        assert np.mean(ts[f"mu_{rotor}"][last]) == pytest.approx(e.mu[k], abs=2e-4)
        assert np.mean(ts[f"omega_{rotor}_rad_s"][last]) == pytest.approx(e.omega_rad_s[k],
                                                                          abs=0.01)
    assert np.mean(ts["u1_nm"][last]) == pytest.approx(e.u_nm[0], abs=0.02)
    assert np.mean(ts["u3_nm"][last]) == pytest.approx(e.u_nm[2], abs=0.01)
