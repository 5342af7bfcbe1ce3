"""Malformed and hostile MAVLink on every listening port of a running chain (SITL HIL port,
SITL truth socket, flight controller HIL socket, flight controller station socket): nothing
crashes, the lockstep holds, the control loop keeps its rate, the vehicle's settings do not
move, and every rejection is counted. Loopback only, bounded in count and time."""

from __future__ import annotations

import json
import re
import time

import numpy as np
import pytest

from mavlink_io.endpoint import MavlinkEndpoint
from tests.faults.hostile import KINDS, HostileStream
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station
from tests.timing import assert_control_rate_holds

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

PER_PORT = 2500
RATE_PER_S = 1500  # all ports together
DEFAULT_KP_BETA = 100.0


def _port(line: str, pattern: str) -> int:
    return int(re.search(pattern, line).group(1))


@pytest.fixture(scope="module")
def attacked(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hostile")
    hil, truth_port = free_ports(2)
    station = Station()
    truth = Station(bind_port=truth_port)
    fc = start_fc(hil, "--gcs-port", str(station.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--stats", str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth_port, "--speed", "1", "--duration", "32", "--stats",
                      str(tmp / "sitl.json"))
    targets = {"sitl_hil": ("127.0.0.1", hil),
               "sitl_truth": ("127.0.0.1", _port(sitl.ready_line, r"from port (\d+)")),
               "fc_hil": ("127.0.0.1", _port(fc.ready_line, r"from port (\d+)")),
               "fc_station": ("127.0.0.1", _port(fc.ready_line, r"station socket (\d+)"))}
    station.wait_text("control on", 40)  # attack once the flight controller is controlling
    attacker = MavlinkEndpoint()  # raw datagrams, from a port nobody knows
    stream = HostileStream(np.random.default_rng(2026))
    sent = {name: 0 for name in targets}
    start = time.monotonic()
    for i in range(PER_PORT * len(targets)):
        name = list(targets)[i % len(targets)]
        attacker.send_bytes(stream.next(), targets[name])
        sent[name] += 1
        truth.receive()  # keep the truth stream drained
        ahead = (i + 1) / RATE_PER_S - (time.monotonic() - start)
        if ahead > 0:
            time.sleep(ahead)
    attack_s = time.monotonic() - start
    code_sitl, err_sitl = finish(sitl, timeout=120)
    code_fc, err_fc = finish(fc, timeout=60)
    for link in (station, truth, attacker):
        link.close()
    return {"sent": sent, "kinds": dict(stream.counts), "attack_s": attack_s,
            "codes": (code_sitl, code_fc), "errors": (err_sitl, err_fc),
            "sitl": json.loads((tmp / "sitl.json").read_text()),
            "fc": json.loads((tmp / "fc.json").read_text())}


def test_nothing_crashes(attacked):
    assert attacked["codes"] == (0, 0), attacked["errors"]
    assert sum(attacked["sent"].values()) == PER_PORT * 4
    assert all(count > 0 for count in attacked["kinds"].values()), attacked["kinds"]
    assert set(attacked["kinds"]) == set(KINDS)


def test_lockstep_and_control_rate_hold(attacked):
    sitl, fc = attacked["sitl"], attacked["fc"]
    assert sitl["lockstep_losses"] == 0 and sitl["steps"] == 8000
    assert_control_rate_holds(fc)


def test_settings_and_flight_unchanged(attacked):
    fc, sitl = attacked["fc"], attacked["sitl"]
    assert fc["parameters"]["KP_BETA"] == DEFAULT_KP_BETA
    assert fc["parameters"]["CTRL_RATE_HZ"] == 100.0
    assert fc["reference_deg"][1] == pytest.approx(4.5, abs=1e-6)
    beta = np.degrees(sitl["final_state"][4])
    assert abs(beta - 4.5) < 0.2
    assert np.all(np.isfinite(sitl["final_state"]))


@pytest.mark.reliability
def test_rejections_are_counted(attacked, reliability):
    sitl, fc = attacked["sitl"], attacked["fc"]
    assert sitl["bad_frames"] > 100 and sitl["foreign_frames"] > 100
    assert sitl["rejected_param_sets"] > 10
    assert fc["hil_bad_frames"] > 100 and fc["hil_foreign_frames"] > 100
    assert fc["station_bad_frames"] > 100
    kinds = ", ".join(f"{k} {v}" for k, v in attacked["kinds"].items())
    reliability("malformed and hostile MAVLink",
                f"seeded stream to all 4 listening ports, {RATE_PER_S}/s for "
                f"{attacked['attack_s']:.1f} s ({kinds})", sum(attacked["sent"].values()),
                f"no crash; lockstep losses {sitl['lockstep_losses']}; control p99 "
                f"{fc['control_period_p99_ms']:.1f} ms; gains and beta_r unchanged; counted: "
                f"SITL {sitl['bad_frames']} bad, {sitl['foreign_frames']} foreign, "
                f"{sitl['rejected_param_sets']} PARAM_SETs refused; FC {fc['hil_bad_frames']} "
                f"+ {fc['station_bad_frames']} bad, {fc['hil_foreign_frames']} foreign")
