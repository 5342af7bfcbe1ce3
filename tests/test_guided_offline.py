"""Guided flight offline (the offline runner flies the flight controller's own autopilot):
scenarios/altitude_step.toml's checks hold, and its step response is what
docs/guided_flight.md reports."""

from __future__ import annotations

import pytest

from gcs_tools.offline import SIGNALS, run_offline
from gcs_tools.scenario import load_scenario
from gcs_tools.verdict import evaluate_check, step_metrics
from tests.sitl_harness import ROOT


@pytest.fixture(scope="module")
def altitude_step():
    scenario = load_scenario(ROOT / "scenarios" / "altitude_step.toml", SIGNALS)
    return scenario, run_offline(scenario)


def test_the_altitude_step_meets_its_checks(altitude_step):
    scenario, run = altitude_step
    assert run.divergence is None
    results = [evaluate_check(c, run.timeseries, scenario.record_interval_s)
               for c in scenario.checks]
    failed = [(r["name"], r["value"]) for r in results if not r["passed"]]
    assert not failed


def test_the_step_response_is_the_documented_one(altitude_step):
    _, run = altitude_step
    start = float(run.timeseries["z_c_m"][0])
    metrics = step_metrics(run.timeseries, 50.0, "z_c_m", start, 896.5)
    print(f"altitude step offline: {metrics}")
    assert 20.0 < metrics["rise_time_s"] < 120.0
    assert metrics["overshoot"] < 3.0
    assert metrics["settling_time_s"] < 350.0
