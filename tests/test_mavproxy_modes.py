"""MAVProxy's `mode` with our module against the flight controller, with a second mode
registered the way a new mode is (an entry in flight_controller.modes.MODES): it lists both by
name, switches to either (the HEARTBEAT then names it), and an unknown mode is denied. The
flight controller runs in this process (no SITL: a station sees its face all the same)."""

from __future__ import annotations

import threading

import pytest

from flight_controller import modes
from flight_controller.modes.base import Mode
from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports, mavlink
from tests.test_compat_mavproxy import MAVPROXY, feed, mavproxy

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed")]
HOLD = Mode("hold", 7 << 16, None,
            lambda target, estimate, gains, state, dt: (target.attitude_rad, state),
            mavlink.MAV_STANDARD_MODE_ORBIT)
COMMANDS = [(6, "mode"), (0, "mode HOLD"), (3, "mode 12345"), (2, "mode ATTITUDE"), (3, "exit")]


@pytest.fixture()
def session(tmp_path, monkeypatch):
    monkeypatch.setitem(modes.MODES, HOLD.name, HOLD)
    station, sitl = free_udp_ports(2)
    fc = FlightController(FcOptions(sitl_port=sitl, gcs_ports=(station,)))
    seen = []
    select = fc.face._select_mode
    fc.face._select_mode = lambda mode: (seen.append(mode and mode.name), select(mode))[1]
    thread = threading.Thread(target=fc.run, daemon=True)
    thread.start()
    try:
        output = feed(mavproxy(station, tmp_path, "--load-module",
                               "gcs_tools.mavproxy_autogyro"), COMMANDS)
    finally:
        fc.stop()
        thread.join(5.0)
        fc.close()
    return output, seen, fc


def test_mavproxy_lists_and_switches_every_registered_mode(session):
    output, seen, fc = session
    assert "autogyro: modes ATTITUDE, ALTITUDE, POSITION, MAX_ALTITUDE, HOLD" in output
    assert "Available modes:  ATTITUDE, ALTITUDE, POSITION, MAX_ALTITUDE, HOLD" in output
    assert seen == ["hold", None, "attitude"]  # the unknown 12345 named no mode
    assert "Mode HOLD" in output and "DO_SET_MODE: DENIED" in output
    assert fc.autopilot.mode.name == "attitude"
