"""Closed loop from trim (offline runner): the paper's controller holds the attitude."""

import numpy as np
import pytest

from gcs_tools.offline import SIGNALS, run_offline
from gcs_tools.scenario import scenario_from_dict


@pytest.fixture(scope="module")
def run():
    scenario = scenario_from_dict({"name": "hold", "duration_s": 300.0,
                                   "initial": {"beta_ref_deg": 4.5},
                                   "simulation": {"record_interval_s": 0.05}}, SIGNALS)
    return run_offline(scenario)


@pytest.mark.slow
def test_holds_beta_from_trim(run):
    assert run.divergence is None
    error = run.timeseries["beta_error_deg"]
    assert np.abs(error).max() < 0.05


def test_roll_and_yaw_stay_small(run):
    assert np.abs(run.timeseries["xi_deg"]).max() < 0.5
    assert np.abs(run.timeseries["chi_deg"]).max() < 0.5


def test_torques_stay_within_limits_and_brake_rotor_1(run):
    u = np.array([run.timeseries[f"u{i}_nm"] for i in range(1, 5)])
    assert u.min() >= -1.0 and u.max() <= 0.0
    assert u[0].mean() < -0.1


def test_vehicle_stays_near_its_trim(run):
    ts = run.timeseries
    assert abs(ts["z_c_m"][-1] - ts["z_c_m"][0]) < 5.0
    assert abs(ts["y_c_m"]).max() < 2.0
