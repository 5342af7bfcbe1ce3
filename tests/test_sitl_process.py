"""The SITL process with real UDP sockets and a real second process (the minimal FC)."""

from __future__ import annotations

import json
import math
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from mavlink_io.endpoint import MavlinkEndpoint, mavlink
from mavlink_io.identity import SITL_COMPONENT_ID
from sitl.winch_link import WINCH_COMPONENT_ID
from tests.sitl_harness import (
    ROOT,
    finish,
    free_ports,
    run_pair,
    start_fc,
    start_minimal_fc,
    start_sitl,
    stop,
)
from tests.station import Station

DURATION = "2"  # simulated seconds: 500 lockstep steps at 250 Hz


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    return run_pair(tmp_path_factory.mktemp("base"), "base",
                    ("--speed", "max", "--duration", DURATION, "--seed", "7"))


def test_hil_exchange_runs_in_lockstep(baseline):
    assert baseline["steps"] == 500 and baseline["lockstep_steps"] == 500
    assert baseline["diverged"] is None
    assert baseline["lockstep_losses"] == 0 and baseline["stale_controls"] == 0


@pytest.mark.slow
def test_same_trajectory_at_max_and_at_speed_4(tmp_path, baseline):
    paced = run_pair(tmp_path, "paced", ("--speed", "4", "--duration", DURATION, "--seed", "7"))
    np.testing.assert_array_equal(paced["final_state"], baseline["final_state"])
    assert paced["wall_time_s"] >= 0.5  # 2 s at 4x really took real time


@pytest.mark.slow
def test_the_seed_matters(tmp_path, baseline):
    other = run_pair(tmp_path, "other", ("--speed", "max", "--duration", DURATION, "--seed", "8"))
    assert other["final_state"] != baseline["final_state"]


@pytest.mark.slow
def test_dropped_packets_cost_resends_not_the_trajectory(tmp_path, baseline):
    lossy = run_pair(tmp_path, "lossy", ("--speed", "max", "--duration", DURATION, "--seed", "7"),
                     ("--drop", "0.1", "--seed", "3"))
    assert lossy["resends"] > 20  # ~19 % of the steps lose a packet one way or the other
    assert lossy["lockstep_losses"] == 0
    np.testing.assert_array_equal(lossy["final_state"], baseline["final_state"])


@pytest.mark.slow
def test_truth_stream_in_mavlink_convention(tmp_path):
    hil, truth = free_ports(2)
    listener = Station(bind_port=truth)
    fc = start_minimal_fc(hil)
    sitl = start_sitl(hil, truth, "--speed", "max", "--duration", DURATION)
    messages = listener.collect(60, until=lambda _: sitl.poll() is not None)
    messages += listener.collect(0.3)
    finish(sitl)
    finish(fc)
    listener.close()
    kinds = {}
    for msg in messages:
        kinds.setdefault(msg.get_type(), []).append(msg)
    for kind in ("HEARTBEAT", "ATTITUDE", "LOCAL_POSITION_NED", "NAMED_VALUE_FLOAT",
                 "GLOBAL_POSITION_INT"):
        assert kind in kinds, kind
    att = kinds["ATTITUDE"][-1]
    assert math.degrees(att.pitch) == pytest.approx(4.5, abs=0.5)  # nose up = +beta
    assert abs(math.degrees(att.roll)) < 0.5
    pos = kinds["LOCAL_POSITION_NED"][-1]
    assert pos.x < -300.0  # downwind of the anchor = south = negative north
    assert pos.z < -800.0  # up is negative down
    values = {m.name: m.value for m in kinds["NAMED_VALUE_FLOAT"]}
    assert 10.0 < values["OMEGA_A"] < 20.0 and values["TETHER_T"] > 100.0
    assert len(kinds["ATTITUDE"]) >= 90  # 50 Hz of simulated time


def _param_exchange(station, name, value=None):
    if value is None:
        station.send(station.mav.param_request_read_encode(1, 51, name.encode(), -1))
    else:
        station.send(station.mav.param_set_encode(1, 51, name.encode(), value, 9))
    found = station.collect(5, lambda m: any(x.get_type() == "PARAM_VALUE" for x in m))
    return [m for m in found if m.get_type() == "PARAM_VALUE"][-1]


@pytest.mark.slow
def test_sim_parameters_change_the_wind(tmp_path, baseline):
    hil, truth = free_ports(2)
    gcs = Station(bind_port=truth)
    fc = start_minimal_fc(hil)
    stats = tmp_path / "wind.json"
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", "3", "--seed", "7",
                      "--stats", str(stats))
    assert gcs.collect(10, until=bool)  # the truth stream: where it comes from takes SIM_*
    assert _param_exchange(gcs, "SIM_WIND_SPD").param_value == pytest.approx(10.0)
    refused = _param_exchange(gcs, "SIM_WIND_SPD", 100.0)
    assert refused.param_value == pytest.approx(10.0)  # out of range: unchanged
    accepted = _param_exchange(gcs, "SIM_WIND_SPD", 13.0)
    assert accepted.param_value == pytest.approx(13.0)
    code, err = finish(sitl)
    finish(fc)
    gcs.close()
    assert code == 0, err
    result = json.loads(stats.read_text())
    assert result["rejected_param_sets"] == 1
    final = np.array(result["final_state"])
    # More wind, faster rotors than in the unchanged run (which ended at t = 2 s, rotors ~14.6).
    assert np.mean(np.abs(final[26 + np.array([6, 11, 16, 21])])) > \
        np.mean(np.abs(np.array(baseline["final_state"])[26 + np.array([6, 11, 16, 21])])) + 0.05


@pytest.mark.slow
def test_real_time_pacing_tracks_the_wall_clock(tmp_path):
    """A real-time run is paced: never ahead of the wall clock, and behind it only as far as a
    busy machine holds the lockstep back (a round trip near the 4-ms step under load: CI saw 733
    of 750 steps late). That the pacer itself does not drift is tests/test_pacing.py's, on a
    clock of its own; the 10 ms figure over 60 s is `autogyro bench --realtime`'s, quiet."""
    stats = run_pair(tmp_path, "rt", ("--speed", "1", "--duration", "3"))
    assert stats["lockstep_wall_s"] > 2.95  # paced: not faster than real time
    assert stats["lockstep_wall_s"] < 10.0  # and running: no hang, at worst a third of it


def test_taken_port_is_a_clear_error():
    hil, truth = free_ports(2)
    squatter = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    squatter.bind(("127.0.0.1", hil))
    try:
        with pytest.raises(RuntimeError, match=f"UDP port {hil} on 127.0.0.1 is already in use"):
            start_sitl(hil, truth, "--duration", "1")
    finally:
        squatter.close()


@pytest.mark.slow
def test_sigterm_stops_cleanly(tmp_path):
    hil, truth = free_ports(2)
    stats = tmp_path / "term.json"
    fc = start_minimal_fc(hil)
    sitl = start_sitl(hil, truth, "--speed", "1", "--stats", str(stats))
    time.sleep(1.5)
    sitl.send_signal(signal.SIGTERM)
    code, err = finish(sitl, timeout=20)
    finish(fc)
    assert code == 0, err
    assert json.loads(stats.read_text())["sim_time_s"] > 0.5


@pytest.mark.slow
def test_hil_messages_and_clamped_controls(tmp_path):
    """A flight controller written here (real socket) sees the whole HIL surface; answering
    with out-of-range controls gets them clamped, counted, and reported once."""
    from mavlink_io.hil import encode_controls

    hil, truth = free_ports(2)
    fc = MavlinkEndpoint(remote=("127.0.0.1", hil), system_id=1, component_id=1)
    gcs = Station(bind_port=truth)
    stats = tmp_path / "clamp.json"
    sitl = start_sitl(hil, truth, "--speed", "max", "--duration", "1", "--stats", str(stats))
    fc.send(fc.mav.heartbeat_encode(mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                                    mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE))
    seen = {}
    sensors = []
    gps_orders = []  # per datagram carrying a fix: HIL_GPS came before HIL_SENSOR
    hil_seqs = {}  # component -> the sequence numbers of its frames, as received
    truth_seqs = []
    while sitl.poll() is None:
        datagrams = {}
        truth_seqs += [m.get_seq() for m in gcs.receive(0.0)]
        for msg, _, data in fc.receive(0.05):
            hil_seqs.setdefault(msg.get_srcComponent(), []).append(msg.get_seq())
            kind = msg.get_type()
            seen[kind] = seen.get(kind, 0) + 1
            datagrams.setdefault(id(data), []).append(kind)
            if kind == "HIL_SENSOR":
                sensors.append(msg)
                bad = [0.5, -2.0, float("nan"), -0.5] if len(sensors) % 2 else [-0.4, 0, 0, 0]
                fc.send(encode_controls(fc.mav, msg.time_usec, bad))
            if kind == "HEARTBEAT":
                assert msg.get_srcComponent() != 1
        gps_orders += [kinds.index("HIL_GPS") < kinds.index("HIL_SENSOR")
                       for kinds in datagrams.values() if "HIL_GPS" in kinds]
    gcs.collect(0.5)
    texts = gcs.texts
    fc.close()
    gcs.close()
    code, err = finish(sitl)
    assert code == 0, err
    result = json.loads(stats.read_text())
    assert seen["HIL_SENSOR"] >= 250 and seen.get("HIL_GPS", 0) >= 10
    assert len(gps_orders) >= 10 and all(gps_orders)  # a fix is fused at its own sample
    assert seen.get("HIL_STATE_QUATERNION", 0) >= 50 and seen.get("HEARTBEAT", 0) >= 1
    times = [m.time_usec for m in sensors]
    assert times[:3] == [0, 4000, 8000]  # simulation time, 250 Hz
    assert sensors[0].fields_updated & 0x3F == 0x3F  # accel and gyro every step
    assert any(m.fields_updated & 0x1C0 for m in sensors)  # magnetometer at its rate
    level = np.array([[m.xacc, m.yacc, m.zacc] for m in sensors]).mean(axis=0)
    assert level[2] < -9.0  # FRD: gravity reads "up" = negative down
    assert result["clamped_controls"] >= 100
    assert sum("clamped" in t for t in texts) == 1  # reported once, not per message
    assert set(hil_seqs) == {SITL_COMPONENT_ID, WINCH_COMPONENT_ID}
    for seqs in [*hil_seqs.values(), truth_seqs]:  # each component numbers its frames
        assert len(seqs) >= 5 and _in_sequence(seqs) >= 0.95 * (len(seqs) - 1), seqs[:20]


def _in_sequence(seqs: list[int]) -> int:
    """How many frames carry the sequence number after the one before (a resend repeats one;
    nothing is lost on the loopback)."""
    return sum((b - a) % 256 == 1 for a, b in zip(seqs, seqs[1:]))


def test_instance_moves_its_own_default_ports_by_n():
    from mavlink_io.identity import HIL_PORT, TRUTH_PORT, instance_port

    assert instance_port(HIL_PORT, 3) == 4563 and instance_port(TRUTH_PORT, 3) == 14563
    assert instance_port(HIL_PORT, 3, explicit=5000) == 5000  # an explicit port is exact


def test_help_explains_and_bad_options_are_refused():
    help_text = subprocess.run([sys.executable, "-m", "sitl", "--help"], cwd=ROOT,
                               capture_output=True, text=True).stdout
    for option in ("--speed", "--instance", "--seed", "--free-run", "--faults", "--params"):
        assert option in help_text
    bad = subprocess.run([sys.executable, "-m", "sitl", "--speed", "0"], cwd=ROOT,
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "--speed '0': must be > 0" in bad.stderr


@pytest.mark.slow
def test_flight_controller_loss_releases_the_brakes_and_carries_on(tmp_path):
    """The minimal FC stops answering after ~1 s of wall time; the SITL reports the loss and
    keeps flying in real time with the brakes released until its duration."""
    hil, truth = free_ports(2)
    stats = tmp_path / "loss.json"
    fc = start_minimal_fc(hil, "--idle-exit", "30")
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", "4", "--lockstep-timeout", "0.5",
                      "--stats", str(stats))
    time.sleep(1.5)
    fc.kill()
    code, err = finish(sitl, timeout=60)
    finish(fc)
    assert code == 0, err
    result = json.loads(stats.read_text())
    assert result["lockstep_losses"] == 1
    assert result["sim_time_s"] == pytest.approx(4.0)
    assert 0 < result["lockstep_steps"] < result["steps"]


def _stop_again_and_again(proc, stats_file) -> tuple[int, str]:
    """SIGTERM every 2 ms from the moment proc's loop has ended (its --stats file is there)
    until proc is gone; proc's exit code and stderr."""
    while not stats_file.exists() and proc.poll() is None:
        time.sleep(0.001)
    while proc.poll() is None:
        try:
            proc.send_signal(signal.SIGTERM)
        except ProcessLookupError:
            break
        time.sleep(0.002)
    return finish(proc)


@pytest.mark.slow
def test_a_stop_that_lands_as_a_process_ends_by_itself_is_not_a_crash(tmp_path):
    """A runner stops the SITL and the flight controller with SIGTERM once its station has seen
    the run's end, which can land while a process is already exiting by itself (a batch run
    once counted `autogyro-sitl exited with code -15` as a crash). CPython puts a Python
    signal handler back to the default while it finalizes, so each process ignores stops
    once its loop is over: it is exiting anyway."""
    hil, truth = free_ports(2)
    sitl_stats, fc_stats = tmp_path / "sitl.json", tmp_path / "fc.json"
    fc = start_fc(hil, "--idle-exit", "0.5", "--stats", str(fc_stats))
    try:
        sitl = start_sitl(hil, truth, "--speed", "max", "--duration", "2", "--stats",
                          str(sitl_stats))
        sitl_code, sitl_err = _stop_again_and_again(sitl, sitl_stats)
        fc_code, fc_err = _stop_again_and_again(fc, fc_stats)
    finally:
        stop(fc)
    assert sitl_code == 0, sitl_err
    assert fc_code == 0, fc_err
    assert json.loads(sitl_stats.read_text())["sim_time_s"] == pytest.approx(2.0)
