"""The flight controller's face as QGroundControl meets it: its connect sequence, the vehicle
telemetry (NAMED_VALUE_FLOAT rotor speeds and more, GPS_RAW_INT, EXTENDED_SYS_STATE), what
happens when the station goes silent, and parameters persisted across a restart. Real
processes, real UDP."""

from __future__ import annotations

import math
import time

import pytest

from mavlink_io import conventions
from mavlink_io.endpoint import mavlink, mavlink_text
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

N_PARAMS = 36  # 32 own, the SITL's 4 relayed (listed from the start)


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """SITL at 2x real time with the flight controller; one station drives everything."""
    tmp = tmp_path_factory.mktemp("station")
    hil, truth = free_ports(2)
    station = Station()
    fc = start_fc(hil, "--gcs-port", str(station.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--gcs-timeout", "1.5", "--param-file",
                  str(tmp / "params.json"))
    sitl = start_sitl(hil, truth, "--speed", "2", "--duration", "40")
    yield station, tmp
    finish(sitl, timeout=120)
    finish(fc, timeout=60)
    station.close()


def test_qgroundcontrol_connect_sequence(flight):
    """QGC: wait for the vehicle's HEARTBEAT from component 1, ask for AUTOPILOT_VERSION,
    download every parameter (re-reading any it missed by index), then the mission, fence and
    rally lists; each step must be answered."""
    station, _ = flight
    hb = station.wait_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1, 30)
    assert hb.type == mavlink.MAV_TYPE_KITE
    station.heartbeat()
    station.send(station.mav.command_long_encode(
        1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
        0, 0, 0, 0, 0, 0))
    ack = station.wait_message("COMMAND_ACK", lambda m: m.command == 512)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED
    version = station.wait_message("AUTOPILOT_VERSION")
    assert version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert not version.capabilities & mavlink.MAV_PROTOCOL_CAPABILITY_FTP  # params by protocol
    station.send(station.mav.param_request_list_encode(1, 1))
    got: dict[int, str] = {}
    end = time.monotonic() + 10
    while len(got) < N_PARAMS and time.monotonic() < end:
        msg = station.wait_message("PARAM_VALUE", timeout=5)
        assert msg.param_count == N_PARAMS
        got[msg.param_index] = mavlink_text(msg.param_id)
        if msg.param_index == N_PARAMS - 1:
            for missing in set(range(N_PARAMS)) - set(got):
                station.send(station.mav.param_request_read_encode(1, 1, b"", missing))
    assert sorted(got) == list(range(N_PARAMS))
    for index in (0, 9, N_PARAMS - 1):  # QGC's re-reads by index
        station.send(station.mav.param_request_read_encode(1, 1, b"", index))
        reread = station.wait_message("PARAM_VALUE", lambda m, i=index: m.param_index == i)
        assert mavlink_text(reread.param_id) == got[index]
    for mission_type in (0, 1, 2):  # mission, fence, rally
        station.send(station.mav.mission_request_list_encode(1, 1, mission_type))
        count = station.wait_message("MISSION_COUNT",
                                     lambda m, kind=mission_type: m.mission_type == kind)
        assert count.count == 0


def test_vehicle_telemetry(flight):
    station, _ = flight
    station.heartbeat()
    wanted = {"TETHER_T", "U1", "U2", "U3", "U4", "P_REGEN", "RPM_A", "RPM_B", "RPM_D", "RPM_E"}
    values = {}
    end = time.monotonic() + 10
    while not wanted <= set(values) and time.monotonic() < end:
        msg = station.wait_message("NAMED_VALUE_FLOAT", timeout=5)
        values[mavlink_text(msg.name)] = msg.value
    assert wanted <= set(values)
    assert 300 < values["TETHER_T"] < 800
    assert all(-1.0 <= values[f"U{i}"] <= 0.0 for i in range(1, 5))
    rpm = [values[f"RPM_{r}"] for r in "ABDE"]
    assert all(130 < r < 160 for r in rpm), rpm  # about 14.7 rad/s = 140 rpm, each its own way
    assert values["P_REGEN"] >= 0.0
    gps = station.wait_message("GPS_RAW_INT", timeout=5)
    assert gps.fix_type >= 3 and gps.satellites_visible > 4
    state = station.wait_message("EXTENDED_SYS_STATE", timeout=5)
    assert state.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR


def test_silent_station_is_reported_and_the_reference_held(flight):
    station, _ = flight
    station.heartbeat()
    q = conventions.quaternion_from_euler(0.0, math.radians(5.2), 0.0)
    station.send(station.mav.set_attitude_target_encode(
        0, 1, 1, 0x47, [float(c) for c in q], 0, 0, 0, 0))
    station.wait_message("ATTITUDE_TARGET", lambda m: abs(
        conventions.euler_from_quaternion(m.q)[1] - math.radians(5.2)) < 1e-5, 5)
    lost = station.wait_text("lost", 6)
    assert "holding beta_r 5.20" in mavlink_text(lost.text)
    time.sleep(1.0)
    target = station.wait_message("ATTITUDE_TARGET", timeout=5)
    assert math.degrees(conventions.euler_from_quaternion(target.q)[1]) == pytest.approx(5.2,
                                                                                        abs=1e-4)
    hb = station.wait_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1, 5)
    assert hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED  # still braking
    station.heartbeat()
    station.wait_text("regained", 5)


def test_parameters_persist_across_a_restart(tmp_path):
    station = Station()
    hil, = free_ports(1)
    path = tmp_path / "params.json"
    args = ("--gcs-port", str(station.port), "--param-file", str(path), "--idle-exit", "1")
    fc = start_fc(hil, *args)
    station.wait_message("HEARTBEAT", timeout=10)
    station.send(station.mav.param_set_encode(1, 1, b"KP_BETA", 80.0, 9))
    station.wait_message("PARAM_VALUE", lambda m: m.param_value == 80.0)
    station.send(station.mav.command_long_encode(
        1, 1, mavlink.MAV_CMD_PREFLIGHT_STORAGE, 0, 1, 0, 0, 0, 0, 0, 0))
    ack = station.wait_message("COMMAND_ACK", lambda m: m.command == 245)
    assert ack.result == mavlink.MAV_RESULT_ACCEPTED and path.exists()
    fc.terminate()
    finish(fc, timeout=30)
    fc = start_fc(hil, *args)
    station.wait_message("HEARTBEAT", timeout=10)
    station.send(station.mav.param_request_read_encode(1, 1, b"KP_BETA", -1))
    value = station.wait_message("PARAM_VALUE",
                                 lambda m: mavlink_text(m.param_id) == "KP_BETA")
    assert value.param_value == 80.0
    fc.terminate()
    finish(fc, timeout=30)
    station.close()
