"""Three vehicles at once, numbered as PX4 numbers them: `--instance N` makes system 1 + N on
its own default ports (HIL 4560 + N, truth 14560 + N, scripts 14540 + N), and every flight
controller sends to the one shared station port 14550, where a single pymavlink station sees
systems 1, 2 and 3 and commands one of them by its system id."""

from __future__ import annotations

import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from mavlink_io.endpoint import MavlinkEndpoint, mavlink_text, port_is_free
from mavlink_io.identity import HIL_PORT, STATION_PORT, TRUTH_PORT

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

ROOT = Path(__file__).resolve().parents[1]

INSTANCES = (0, 1, 2)
PORTS = [STATION_PORT, *(HIL_PORT + n for n in INSTANCES), *(TRUTH_PORT + n for n in INSTANCES)]


def _start(tmp: Path, module: str, instance: int, *args: str) -> subprocess.Popen:
    """`python -m MODULE --instance N ARGS` (no explicit port: the scheme's defaults), once
    it has said it is ready; its stderr goes to a file (proc.log)."""
    log = tmp / f"{module}-{instance}.log"
    with open(log, "w") as err:
        proc = subprocess.Popen([sys.executable, "-m", module, "--instance", str(instance),
                                 *args], cwd=ROOT, stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=err)
    proc.log = log
    ready = "autogyro-sitl: ready" if module == "sitl" else "autogyro-fc: ready"
    deadline = time.monotonic() + 240.0  # a cold start compiles the model
    while ready not in log.read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"{module} --instance {instance}: {log.read_text()}")
        time.sleep(0.2)
    return proc


def _collect(links: dict, seconds: float, until) -> dict:
    """Messages by link name, until `until(seen)` holds or the time is up."""
    seen: dict = {name: [] for name in links}
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until(seen):
        for name, link in links.items():
            seen[name] += [(m, a) for m, a, _ in link.receive(0.02)]
    return seen


@pytest.fixture(scope="module")
def fleet(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fleet")
    taken = [p for p in PORTS if not port_is_free(p)]
    if taken:
        pytest.skip(f"default ports taken by another process: {taken}")
    station = MavlinkEndpoint(bind_port=STATION_PORT, system_id=255, component_id=190)
    truths = {n: MavlinkEndpoint(bind_port=TRUTH_PORT + n, system_id=255, component_id=191)
              for n in INSTANCES}
    fcs = [_start(tmp, "flight_controller", n, "--idle-exit", "3") for n in INSTANCES]
    with ThreadPoolExecutor(len(INSTANCES)) as pool:  # each trims on its own: in parallel
        sitls = list(pool.map(lambda n: _start(tmp, "sitl", n, "--speed", "1", "--duration",
                                               "20"), INSTANCES))
    yield station, truths
    for proc in sitls + fcs:
        try:
            proc.wait(300)
        except subprocess.TimeoutExpired:
            proc.kill()
        assert proc.returncode == 0, proc.log.read_text()
    station.close()
    for link in truths.values():
        link.close()


def _systems(messages, kind):
    return {m.get_srcSystem() for m, _ in messages if m.get_type() == kind}


def test_one_station_on_14550_sees_systems_1_2_and_3(fleet):
    station, _ = fleet
    seen = _collect({"station": station}, 120,
                    lambda s: all(_systems(s["station"], kind) == {1, 2, 3}
                                  for kind in ("HEARTBEAT", "ATTITUDE")))["station"]
    assert _systems(seen, "HEARTBEAT") == {1, 2, 3}
    assert _systems(seen, "ATTITUDE") == {1, 2, 3}  # each estimator flies its own SITL
    assert {m.get_srcComponent() for m, _ in seen} <= {1, 169}  # the autopilot, its winch
    winches = {m.get_srcSystem() for m, _ in seen if m.get_type() == "WINCH_STATUS"}
    assert winches <= {1, 2, 3}  # each vehicle's winch in its own system


def test_each_sitl_is_its_instances_system_on_its_own_truth_port(fleet):
    _, truths = fleet
    seen = _collect(truths, 30, lambda s: all(_systems(v, "HEARTBEAT") for v in s.values()))
    assert {n: _systems(v, "HEARTBEAT") for n, v in seen.items()} == {0: {1}, 1: {2}, 2: {3}}


def test_a_command_reaches_only_the_system_it_names(fleet):
    station, _ = fleet
    heard = _collect({"s": station}, 30, lambda s: len({m.get_srcSystem() for m, _ in s["s"]})
                     == 3)["s"]
    addresses = {m.get_srcSystem(): a for m, a in heard}
    for address in addresses.values():  # as if broadcast: every vehicle gets both
        station.send(station.mav.param_set_encode(2, 1, b"KP_BETA", 91.0, 9), address)
        for system in (1, 2, 3):
            station.send(station.mav.param_request_read_encode(system, 1, b"KP_BETA", -1),
                         address)
    answers = _collect({"s": station}, 15, lambda s: False)["s"]
    values = {(m.get_srcSystem(), m.param_value) for m, _ in answers
              if m.get_type() == "PARAM_VALUE" and mavlink_text(m.param_id) == "KP_BETA"}
    assert values == {(1, 100.0), (2, 91.0), (3, 100.0)}


def test_the_processes_refuse_an_instance_beyond_the_scheme():
    for module in ("sitl", "flight_controller"):
        proc = subprocess.run([sys.executable, "-m", module, "--instance", "10"], cwd=ROOT,
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2
        assert proc.stderr.count("\n") == 1 and "must be in [0, 9]" in proc.stderr
