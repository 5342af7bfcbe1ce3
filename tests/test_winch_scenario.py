"""The winch as a scenario (the action table's winch_reel_m and winch_action, the tether_snag
fault): the same file flown offline and through the chain (the scripted station sends
MAV_CMD_DO_WINCH to the flight controller, which passes it to the winch, component 169)
passes its checks both ways; the energy the winch made equals the recorded tension times
speed integrated again; chain and offline agree."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_tools.flight_log import read_records
from gcs_tools.verdict import winch_summary
from tests.run_tools import chain_summary, check_results, flown_offline
from tests.sitl_harness import ROOT

SCENARIO = ROOT / "tests" / "scenarios" / "winch_short.toml"


@pytest.fixture(scope="module")
def offline():
    return flown_offline(SCENARIO)


def test_offline_passes_and_the_energy_is_tension_times_speed(offline):
    scenario, run = offline
    results = check_results(scenario, run)
    assert all(r["passed"] for r in results), results
    winch = winch_summary(run.timeseries)
    assert winch["paid_out_m"] == pytest.approx(20.0, abs=1e-6)
    assert winch["energy_from_series_j"] == pytest.approx(winch["energy_j"], rel=5e-3)
    # below the 312 N the drum holds at rest: paying out slackens the line (docs/winch.md)
    assert 150.0 < winch["energy_j"] / winch["paid_out_m"] < 312.0


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    return chain_summary(SCENARIO, tmp_path_factory.mktemp("winch_chain"))


@pytest.mark.slow
def test_through_the_chain_passes_and_agrees_with_offline(chain, offline):
    summary, out = chain
    assert summary["passed"], summary["checks"]
    winch, reference = summary["winch"], winch_summary(offline[1].timeseries)
    assert winch["length_final_m"] == pytest.approx(1020.0, abs=1e-6)
    assert winch["energy_j"] == pytest.approx(reference["energy_j"], rel=0.03)
    assert summary["chain"]["winch_energy_j"] == pytest.approx(winch["energy_j"], rel=0.01)
    assert any("tether snagged" in t for t in summary["chain"]["statustexts"])
    assert summary["station_events"] == []  # SIM_TETHER_FAIL's first announcement is no news


@pytest.mark.slow
def test_the_log_has_the_winch_command_its_answer_and_status(chain):
    _, out = chain
    topics = {"/mavlink/gcs/tx/COMMAND_LONG", "/mavlink/gcs/rx/COMMAND_ACK",
              "/mavlink/gcs/rx/WINCH_STATUS"}
    records = read_records(next(out.glob("*.mcap")), topics)
    commands = [r for r in records["/mavlink/gcs/tx/COMMAND_LONG"] if r["command"] == 42600]
    assert commands and commands[0]["param3"] == 20.0 and commands[0]["target_component"] == 169
    acks = [r for r in records["/mavlink/gcs/rx/COMMAND_ACK"] if r["command"] == 42600]
    assert acks and all(r["result"] == 0 for r in acks)
    lengths = np.array([r["line_length"] for r in records["/mavlink/gcs/rx/WINCH_STATUS"]])
    assert lengths[0] == pytest.approx(1000.0) and lengths[-1] == pytest.approx(1020.0, abs=0.01)
