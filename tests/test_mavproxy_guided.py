"""MAVProxy's guided-altitude commands against the flight controller: `guided LAT LON ALT`
(ArduPilot's guided "fly to", a MISSION_ITEM_INT with current = 2) and, with
`set guided_use_reposition 1`, the same as MAV_CMD_DO_REPOSITION. A tethered vehicle cannot fly
to a point: each sets the altitude target (above home, MAVProxy's default frame) and selects
altitude hold, the position is left to the tether (said once). The flight controller runs in
this process (no SITL: a station sees its face all the same)."""

from __future__ import annotations

import threading

import pytest

from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports
from mavlink_io.identity import HOME
from tests.test_compat_mavproxy import MAVPROXY, feed, mavproxy

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed")]
LAT, LON = HOME[0] + 0.001, HOME[1]
COMMANDS = [(6, f"guided {LAT} {LON} 920"), (2, "set guided_use_reposition 1"),
            (1, f"guided {LAT} {LON} 900"), (2, "exit")]


@pytest.fixture()
def session(tmp_path):
    station, sitl = free_udp_ports(2)
    fc = FlightController(FcOptions(sitl_port=sitl, gcs_ports=(station,)))
    flown = []
    fly = fc.face.fly_altitude
    fc.face.fly_altitude = lambda altitude: (flown.append(altitude), fly(altitude))[1]
    thread = threading.Thread(target=fc.run, daemon=True)
    thread.start()
    try:
        output = feed(mavproxy(station, tmp_path), COMMANDS)
    finally:
        fc.stop()
        thread.join(5.0)
        fc.close()
    return output, flown, fc


def test_mavproxy_guided_sets_the_altitude_target_either_way(session):
    output, flown, fc = session
    assert flown == [920.0, 900.0], output  # the waypoint, then the reposition
    assert fc.autopilot.mode.name == "altitude" and fc.autopilot.altitude_target_m == 900.0
    assert any("only its altitude is flown" in w for w in fc.warnings)
