"""Scenario files: the shipped ones load; every mistake is one line naming the field."""

from pathlib import Path

import pytest

from gcs_tools.offline import SIGNALS
from gcs_tools.scenario import ScenarioError, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("path", sorted((ROOT / "scenarios").glob("*.toml")))
def test_shipped_scenarios_load(path):
    scenario = load_scenario(path, SIGNALS)
    assert scenario.duration_s > 0 and scenario.checks


def test_paper_scenario_is_the_papers_experiment():
    s = load_scenario(ROOT / "scenarios" / "paper_pitch_step.toml", SIGNALS)
    assert s.params.tether.length_m == 1000.0
    assert s.params.environment.wind_speed_m_per_s == 10.0
    assert s.beta_ref_deg == 4.5 and s.duration_s == 4000.0
    assert [(a.t_s, a.changes) for a in s.actions] == [(2000.0, {"beta_ref_deg": 5.0})]
    assert s.gains["attitude"].kp_beta == 100.0 and s.steps_per_control == 1


BASE = {"name": "t", "duration_s": 100.0}


@pytest.mark.parametrize("extra, expected", [
    ({"duraton_s": 3}, "scenario: unknown key 'duraton_s'"),
    ({"duration_s": -1}, "duration_s = -1 s is out of range"),
    ({"vehicle": {"tether": {"length_m": 0}}}, "[vehicle] [tether] length_m = 0 m is out of range"),
    ({"initial": {"beta_ref_deg": 45}}, "[initial] beta_ref_deg = 45 is out of range [-20, 30]"),
    ({"controller": {"kp_beta": -3}}, "[controller] kp_beta = -3 Nm/rad is out of range"),
    ({"controller": {"rate_hz": 33}}, "whole number of integration steps"),
    ({"actions": [{"t_s": 500, "beta_ref_deg": 5}]}, "[[actions]] #1 t_s = 500 s is out of range"),
    ({"actions": [{"t_s": 5}]}, "[[actions]] #1 changes nothing"),
    ({"actions": [{"t_s": 5, "pitch": 5}]}, "[[actions]] #1: unknown key 'pitch'"),
    ({"checks": [{"signal": "betta", "max": 1}]}, "[[checks]] #1 signal = 'betta'; known signals"),
    ({"checks": [{"signal": "beta_deg", "stat": "median", "max": 1}]}, "stat = 'median'"),
    ({"checks": [{"signal": "beta_deg"}]}, "needs min, max or both"),
    ({"checks": [{"signal": "beta_deg", "max": 1, "from_s": 50, "to_s": 10}]}, "to_s = 10 s"),
    ({"seed": -2}, "seed = -2"),
])
def test_mistakes_are_named(extra, expected):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({**BASE, **extra}, SIGNALS)
    assert expected in str(err.value) and "\n" not in str(err.value)


def test_actions_are_sorted_by_time():
    s = scenario_from_dict({**BASE, "actions": [{"t_s": 50, "beta_ref_deg": 5},
                                                {"t_s": 10, "wind_speed_m_per_s": 12}]}, SIGNALS)
    assert [a.t_s for a in s.actions] == [10.0, 50.0]


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("duration_s = [\n")
    with pytest.raises(ScenarioError, match=r"bad.toml: not valid TOML"):
        load_scenario(bad, SIGNALS)
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "missing.toml", SIGNALS)
