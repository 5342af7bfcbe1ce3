"""The flight API (gcs_tools/flight.py) with real processes: a scenario flown from Python with
commands, waits and state in between; what stop() leaves (as `autogyro run`, plus a .tlog that
pymavlink's mavlogdump reads); and no process outliving a flight whose user code raised or
whose flight controller died."""

from __future__ import annotations

import json
import os
import signal
import tomllib
from pathlib import Path

import pytest

from gcs_tools.flight import Flight, FlightError, FlightTimeout
from gcs_tools.flight_log import log_info
from tests.run_tools import mavlogdump, processes_mentioning

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests" / "scenarios" / "short.toml"
RUN_FILES = ("short.mcap", "short.tlog", "summary.json", "timeseries.npz", "scenario.toml",
             "attitude_control.png", "rotor_states.png", "estimator.png", "trim.json",
             "sitl_stats.json", "fc_stats.json")


@pytest.fixture(scope="module")
def scripted(tmp_path_factory):
    """tests/scenarios/short.toml (seed 3) flown from Python; what the script saw."""
    out = tmp_path_factory.mktemp("flight_api")
    seen = {"out": out / "run"}
    with Flight.from_scenario(SHORT, out / "run", seed=3) as flight:
        seen["first"] = flight.state()
        seen["processes_during"] = processes_mentioning(str(out))
        for bad in ({"beta_ref_deg": 45.0}, {"thrust": 1.0}, {"kp_beta": "high"}):
            with pytest.raises(ValueError):
                flight.command(**bad)
        start = flight.t_s
        seen["waited"] = (start, flight.wait(2.0))
        try:
            flight.wait_until(lambda s: s.beta_deg > 30.0, timeout=1.0)
        except FlightTimeout as err:
            seen["timeout"] = (str(err), flight.t_s - seen["waited"][1].t_s)
        seen["step"] = flight.wait_until(lambda s: s.reference_deg[1] == 5.0, timeout=20.0)
        flight.wait(max(0.0, 25.0 - flight.t_s))
        flight.set_wind(speed_m_s=10.5)  # after the checks' windows: the physics they judge
        seen["wind"] = flight.wait_until(lambda s: s.wind_speed_m_s == 10.5, timeout=1.0)
    seen["result"] = flight.result
    seen["processes_after"] = processes_mentioning(str(out))
    return seen


def test_state_starts_at_trim_with_every_field(scripted):
    first = scripted["first"]
    assert first.t_s > 0.0  # flying: the flight controller answers the SITL
    assert abs(first.beta_deg - 4.5) < 0.2 and abs(first.xi_deg) < 0.2
    assert first.z_m > 100.0 and first.x_m > 100.0 and first.tension_n > 100.0
    assert len(first.rotor_speed_rad_s) == 4 and min(first.rotor_speed_rad_s) > 5.0
    assert len(first.brakes_nm) == 4 and first.reference_deg == (0.0, 4.5, 0.0)


def test_waits_count_simulated_time(scripted):
    start, waited = scripted["waited"]
    assert start + 2.0 - 0.03 <= waited.t_s < start + 2.0 + 5.0
    message, advanced = scripted["timeout"]
    assert "within 1 s of simulated time" in message and advanced >= 1.0 - 0.03


def test_the_scenarios_timeline_is_flown_meanwhile(scripted):
    assert 12.0 <= scripted["step"].t_s < 14.0  # the action at 12 s, seen in the state
    assert scripted["wind"].wind_speed_m_s == 10.5


def test_stop_leaves_what_autogyro_run_leaves(scripted):
    result, out = scripted["result"], scripted["out"]
    assert result.out == out and result.passed, result.summary
    assert result.outcome == "controlled" and result.summary["seed"] == 3
    for name in RUN_FILES:
        assert (out / name).stat().st_size > 0, name
    assert not (out / "short.mcap.part").exists()
    assert "seed = 3" in (out / "scenario.toml").read_text()
    info = log_info(out / "short.mcap")
    assert info.duration_s >= 25.0 and info.channels["/truth"]["count"] > 200
    events = json.loads((out / "summary.json").read_text())["chain"]["statustexts"]
    assert any("control on" in e for e in events)


def test_mavlogdump_reads_every_station_frame_of_the_tlog(scripted):
    out = scripted["out"]
    lines = mavlogdump(out / "short.tlog")
    kinds = {line.split()[2] for line in lines}
    assert {"HEARTBEAT", "ATTITUDE", "ATTITUDE_TARGET", "SET_ATTITUDE_TARGET",
            "NAMED_VALUE_FLOAT"} <= kinds
    channels = log_info(out / "short.mcap").channels
    frames = channels["/mavlink/raw/gcs/rx"]["count"] + channels["/mavlink/raw/gcs/tx"]["count"]
    assert len(lines) == frames  # every frame on the station link, sent or received


def test_no_process_outlives_the_flight(scripted):
    assert len(scripted["processes_during"]) == 2  # the SITL and the flight controller
    assert scripted["processes_after"] == []


def test_user_code_that_raises_stops_everything(tmp_path):
    with pytest.raises(RuntimeError, match="the user's code"):
        with Flight.from_trim(tmp_path / "run", beta_deg=5.0) as flight:
            assert len(processes_mentioning(str(tmp_path))) == 2
            flight.wait(0.5)
            raise RuntimeError("the user's code failed")
    assert processes_mentioning(str(tmp_path)) == []
    assert (tmp_path / "run" / "flight.mcap").exists()
    assert not (tmp_path / "run" / "flight.mcap.part").exists()
    assert json.loads((tmp_path / "run" / "trim.json").read_text())["beta_deg"] == 5.0
    flown = tomllib.loads((tmp_path / "run" / "scenario.toml").read_text())
    assert 0.5 <= flown["duration_s"] < 600.0  # what was flown, not the open-ended 1e7 s


def test_a_flight_controller_that_dies_fails_the_wait(tmp_path):
    with Flight.from_trim(tmp_path / "run") as flight:
        fc = [p for p in processes_mentioning(str(tmp_path))
              if b"-m\0flight_controller" in Path(f"/proc/{p}/cmdline").read_bytes()]
        os.kill(fc[0], signal.SIGKILL)
        with pytest.raises(FlightError, match="autogyro-fc exited with code -9") as err:
            flight.wait(600.0)
        assert str(tmp_path / "run") in str(err.value)
    assert processes_mentioning(str(tmp_path)) == []
    assert flight.result.outcome.startswith("crashed: autogyro-fc exited with code -9")
