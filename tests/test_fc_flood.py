"""The control loop keeps its rate while a ground station floods the flight controller
(thousands of parameter reads a second, each answered), in real time with the SITL."""

import json
import time

from mavlink_io.endpoint import MavlinkEndpoint
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl

FLOOD_S = 6.0
SETTLE_S = 15.0  # the estimator settles in about 10 s


def test_control_period_p99_under_a_flood(tmp_path):
    hil, truth = free_ports(2)
    stats = tmp_path / "fc.json"
    gcs = MavlinkEndpoint(system_id=255, component_id=190)
    fc = start_fc(hil, "--gcs-port", str(gcs.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--stats", str(stats))
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", str(SETTLE_S + FLOOD_S + 2))
    address, end = None, time.monotonic() + SETTLE_S + 10
    while time.monotonic() < end:  # flood once the control loop runs (the EKF has settled)
        for m, a, _ in gcs.receive(0.1):
            address = a
            if m.get_type() == "STATUSTEXT" and "control on" in m.text:
                end = 0.0
    assert end == 0.0, "the flight controller never started controlling"
    request = gcs.mav.param_request_read_encode(1, 1, b"KP_BETA", -1).pack(gcs.mav)
    sent, replies, start = 0, 0, time.monotonic()
    while time.monotonic() - start < FLOOD_S:
        for _ in range(30):
            gcs.send_bytes(request, address)
            sent += 1
        replies += sum(m.get_type() == "PARAM_VALUE" for m, _, _ in gcs.receive(0.0))
        time.sleep(0.005)
    finish(sitl, timeout=60)
    finish(fc, timeout=30)
    gcs.close()
    rate = sent / FLOOD_S
    result = json.loads(stats.read_text())
    assert rate > 2000 and replies > 0.5 * sent  # a real flood, and it was served
    # the rate holds (100 Hz on the 250 Hz sensor grid: periods of 8 or 12 ms); jitter of at
    # most one sensor period beyond that on this 2-core machine with three busy processes
    assert abs(result["control_period_mean_ms"] - 10.0) < 0.1
    assert result["control_period_p99_ms"] < 16.5
