"""Guided flight offline (the offline runner flies the flight controller's own autopilot):
scenarios/altitude_step.toml's and altitude_wind_step.toml's checks hold, and the responses
are what docs/guided_flight.md reports."""

from __future__ import annotations

import pytest

from gcs_tools.verdict import step_metrics
from tests.run_tools import check_results, flown_offline
from tests.sitl_harness import ROOT


def _flown(name: str):
    return flown_offline(ROOT / "scenarios" / f"{name}.toml")


def _failed_checks(scenario, run) -> list:
    assert run.divergence is None
    results = check_results(scenario, run)
    return [(r["name"], r["value"]) for r in results if not r["passed"]]


@pytest.fixture(scope="module")
def altitude_step():
    return _flown("altitude_step")


def test_the_altitude_step_meets_its_checks(altitude_step):
    assert not _failed_checks(*altitude_step)


def test_the_step_response_is_the_documented_one(altitude_step):
    _, run = altitude_step
    start = float(run.timeseries["z_c_m"][0])
    metrics = step_metrics(run.timeseries, 50.0, "z_c_m", start, 896.5)
    print(f"altitude step offline: {metrics}")
    assert 20.0 < metrics["rise_time_s"] < 120.0
    assert metrics["overshoot"] < 3.0
    assert metrics["settling_time_s"] < 350.0


@pytest.mark.slow
def test_altitude_hold_through_a_wind_step_meets_its_checks():
    scenario, run = _flown("altitude_wind_step")
    assert not _failed_checks(scenario, run)
    error = run.timeseries["z_error_m"]
    after = run.timeseries["t_s"] >= 50.0
    print(f"wind step under altitude hold: peak |error| {abs(error[after]).max():.2f} m")
    assert abs(error[after]).max() < 15.0


@pytest.mark.slow
def test_station_keeping_through_a_wind_turn_meets_its_checks():
    scenario, run = _flown("station_keeping")
    assert not _failed_checks(scenario, run)
    y = run.timeseries["y_c_m"]
    print(f"station keeping through a 10-deg wind turn: peak |y| {abs(y).max():.2f} m")
    assert abs(y).max() < 25.0


@pytest.mark.slow
def test_maximum_altitude_follows_the_top_through_a_wind_ramp():
    assert not _failed_checks(*_flown("max_altitude_ramp"))
