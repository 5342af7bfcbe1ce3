"""The winch and failure injection as a station meets them: an outside pymavlink client on the
flight controller's station port sends MAV_CMD_DO_WINCH and sees WINCH_STATUS follow, and
MAV_CMD_INJECT_FAILURE for the GPS and sees SYS_STATUS lose and regain it. Real processes,
real UDP (docs/winch.md)."""

from __future__ import annotations

import pytest

from mavlink_io.endpoint import mavlink
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station

pytestmark = pytest.mark.slow  # real processes: the whole suite, not the fast tier

WINCH = mavlink.MAV_COMP_ID_WINCH
GPS_BIT = mavlink.MAV_SYS_STATUS_SENSOR_GPS
HEALTHY, MOVING, LOCKED = 1, 4, 16


@pytest.fixture(scope="module")
def vehicle():
    hil, truth = free_ports(2)
    station = Station()
    fc = start_fc(hil, "--gcs-port", str(station.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3")
    sitl = start_sitl(hil, truth, "--speed", "2", "--duration", "60")
    station.wait_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1, 60)
    station.heartbeat()
    yield station
    finish(sitl, timeout=120)
    finish(fc, timeout=60)
    station.close()


def _winch(station, action, length=0.0, rate=0.0, component=WINCH, confirmation=0):
    station.heartbeat()
    station.send(station.mav.command_long_encode(1, component, mavlink.MAV_CMD_DO_WINCH,
                                                 confirmation, 1, action, length, rate, 0, 0, 0))
    return station.wait_message("COMMAND_ACK",
                                lambda m: m.command == mavlink.MAV_CMD_DO_WINCH, 10)


def _status(station, predicate=lambda m: True, timeout=20.0):
    return station.wait_message("WINCH_STATUS", lambda m: m.get_srcComponent() == WINCH
                                and predicate(m), timeout)


def test_do_winch_is_acknowledged_by_the_winch_and_winch_status_follows(vehicle):
    station = vehicle
    first = _status(station)
    assert first.line_length == pytest.approx(1000.0) and first.status & HEALTHY
    assert first.status & LOCKED and 10.0 < first.tension < 60.0  # kg: about 310 N at the drum
    ack = _winch(station, mavlink.WINCH_RELATIVE_LENGTH_CONTROL, 5.0, 1.0)
    assert ack.get_srcComponent() == WINCH and ack.result == mavlink.MAV_RESULT_ACCEPTED
    moving = _status(station, lambda m: m.status & MOVING)
    assert 0.0 < moving.speed <= 1.0 + 1e-6 and moving.line_length > 1000.0
    arrived = _status(station, lambda m: m.line_length >= 1005.0 - 1e-3 and m.speed == 0.0, 30)
    assert arrived.line_length == pytest.approx(1005.0, abs=1e-3)
    again = _winch(station, mavlink.WINCH_RELATIVE_LENGTH_CONTROL, 5.0, 1.0, confirmation=1)
    assert again.result == mavlink.MAV_RESULT_ACCEPTED  # a resend: acknowledged, not reeled
    assert _status(station).line_length == pytest.approx(1005.0, abs=1e-3)
    assert _winch(station, mavlink.WINCH_DELIVER).result == mavlink.MAV_RESULT_UNSUPPORTED
    assert _winch(station, mavlink.WINCH_RELATIVE_LENGTH_CONTROL, 5000.0).result == \
        mavlink.MAV_RESULT_DENIED  # beyond the drum: said why
    assert station.said("out of range") or station.wait_text("out of range", 5)
    assert _winch(station, mavlink.WINCH_LOCK, component=1).result == mavlink.MAV_RESULT_ACCEPTED


def _inject(station, unit, kind, instance=0):
    station.heartbeat()
    station.send(station.mav.command_long_encode(1, 1, mavlink.MAV_CMD_INJECT_FAILURE, 0, unit,
                                                 kind, instance, 0, 0, 0, 0))
    return station.wait_message("COMMAND_ACK",
                                lambda m: m.command == mavlink.MAV_CMD_INJECT_FAILURE, 10)


def _gps_health(station, healthy: bool, timeout=20.0):
    return station.wait_message("SYS_STATUS", lambda m: bool(
        m.onboard_control_sensors_health & GPS_BIT) == healthy, timeout)


def test_injected_gps_failure_is_lost_and_regained_in_sys_status(vehicle):
    station = vehicle
    _gps_health(station, True)
    ack = _inject(station, mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OFF)
    assert ack.get_srcComponent() == 1 and ack.result == mavlink.MAV_RESULT_ACCEPTED
    lost = _gps_health(station, False)
    assert lost.onboard_control_sensors_present & GPS_BIT  # there, but not healthy
    assert station.said("gps out"), station.texts  # the flight controller's own detection
    ok = _inject(station, mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OK)
    assert ok.result == mavlink.MAV_RESULT_ACCEPTED
    _gps_health(station, True)
    assert _inject(station, mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_GARBAGE).result \
        == mavlink.MAV_RESULT_UNSUPPORTED  # not simulated: said, not accepted silently
    assert _inject(station, mavlink.FAILURE_UNIT_SENSOR_AIRSPEED,
                   mavlink.FAILURE_TYPE_OFF).result == mavlink.MAV_RESULT_UNSUPPORTED


def test_sys_failure_en_zero_denies_injection(vehicle):
    station = vehicle
    station.send(station.mav.param_set_encode(1, 1, b"SYS_FAILURE_EN", 0.0, 9))
    station.wait_message("PARAM_VALUE", lambda m: m.param_id == "SYS_FAILURE_EN"
                         and m.param_value == 0.0)
    ack = _inject(station, mavlink.FAILURE_UNIT_SENSOR_MAG, mavlink.FAILURE_TYPE_STUCK)
    assert ack.result == mavlink.MAV_RESULT_DENIED
    station.send(station.mav.param_set_encode(1, 1, b"SYS_FAILURE_EN", 1.0, 9))
    station.wait_message("PARAM_VALUE", lambda m: m.param_id == "SYS_FAILURE_EN"
                         and m.param_value == 1.0)


def test_sim_tether_fail_snags_the_line_and_clearing_it_frees_it(vehicle):
    """SIM_TETHER_FAIL = 2 (the SITL's, relayed in the vehicle's list): a snag stops a moving
    line and clears HEALTHY; 0 frees it."""
    station = vehicle
    assert _winch(station, mavlink.WINCH_RATE_CONTROL, rate=0.5).result == \
        mavlink.MAV_RESULT_ACCEPTED
    _status(station, lambda m: m.speed == pytest.approx(0.5))
    station.send(station.mav.param_set_encode(1, 1, b"SIM_TETHER_FAIL", 2.0, 9))
    station.wait_message("PARAM_VALUE", lambda m: m.param_id == "SIM_TETHER_FAIL"
                         and m.param_value == 2.0)
    snagged = _status(station, lambda m: m.speed == 0.0)
    assert not snagged.status & HEALTHY
    assert station.said("tether snagged") or station.wait_text("tether snagged", 5)
    held = _status(station, lambda m: m.time_usec > snagged.time_usec + 1_000_000)
    assert held.line_length == pytest.approx(snagged.line_length)
    station.send(station.mav.param_set_encode(1, 1, b"SIM_TETHER_FAIL", 0.0, 9))
    freed = _status(station, lambda m: m.status & HEALTHY and m.speed > 0.0)
    assert freed.line_length > held.line_length
    assert _winch(station, mavlink.WINCH_LOCK).result == mavlink.MAV_RESULT_ACCEPTED
