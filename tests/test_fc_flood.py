"""The control loop keeps its rate while a ground station floods the flight controller
(thousands of parameter reads a second, each answered), in real time with the SITL."""

import json
import time

import pytest

from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station
from tests.timing import assert_control_rate_holds

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

FLOOD_S = 6.0
SETTLE_S = 15.0  # the estimator settles in about 10 s


def test_control_period_p99_under_a_flood(tmp_path):
    hil, truth = free_ports(2)
    stats = tmp_path / "fc.json"
    gcs = Station()
    fc = start_fc(hil, "--gcs-port", str(gcs.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--stats", str(stats))
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", str(SETTLE_S + FLOOD_S + 2))
    gcs.wait_text("control on", SETTLE_S + 10)  # flood once the control loop runs (EKF settled)
    request = gcs.mav.param_request_read_encode(1, 1, b"KP_BETA", -1).pack(gcs.mav)
    sent, replies, start = 0, 0, time.monotonic()
    while time.monotonic() - start < FLOOD_S:
        for _ in range(30):
            gcs.send_bytes(request)
            sent += 1
        replies += sum(m.get_type() == "PARAM_VALUE" for m in gcs.receive())
        time.sleep(0.005)
    finish(sitl, timeout=60)
    finish(fc, timeout=30)
    gcs.close()
    rate = sent / FLOOD_S
    result = json.loads(stats.read_text())
    assert rate > 2000 and replies > 0.5 * sent  # a real flood, and it was served
    assert_control_rate_holds(result)
