"""The flight controller in-process, fed frames as the SITL and stations send them: it learns the
trim's brakes from the HIL link (and warns without them), lists its modes by the standard-modes
protocol from modes.MODES (a mode registered there is listed and selectable), and selects a
mode by DO_SET_MODE either way it is written or by DO_SET_STANDARD_MODE."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flight_controller import mode_protocol, modes
from flight_controller.modes.base import Mode
from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports, mavlink
from mavlink_io.hil import hil_sensor, trim_brakes
from mavlink_io.identity import SITL_COMPONENT_ID

TRIM = (-0.394, 0.0, -0.218, -0.218)


def _decoded(msg, system=1, component=SITL_COMPONENT_ID):
    """msg as a receiver sees it (source ids set by the codec)."""
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    rx = mavlink.MAVLink(None)
    return rx.parse_buffer(msg.pack(mav))[0]


def _sensor(time_usec=0):
    mav = mavlink.MAVLink(None)
    return _decoded(hil_sensor(mav, time_usec, {"zacc": -9.81, "abs_pressure": 1013.0}, 0x1FFF))


@pytest.fixture()
def fc_factory():
    made = []

    def make(**options):
        fc = FlightController(FcOptions(sitl_port=free_udp_ports(1)[0], gcs_ports=(),
                                        **options))
        made.append(fc)
        return fc

    yield make
    for fc in made:
        fc.close()


def test_the_trim_brakes_come_from_the_sitl_before_its_first_sensors(fc_factory):
    fc = fc_factory()
    for msg in trim_brakes(mavlink.MAVLink(None), 0, TRIM):
        fc._on_hil(_decoded(msg))
    fc._on_hil(_sensor())
    assert np.allclose(fc.u, TRIM) and fc.warnings == []


def test_without_trim_brakes_it_warns_once(fc_factory, capsys):
    fc = fc_factory()
    fc._on_hil(_sensor(0))
    fc._on_hil(_sensor(4000))
    assert len(fc.warnings) == 1 and "no trim brakes" in fc.warnings[0]
    assert capsys.readouterr().err.count("autogyro-fc: warning: no trim brakes") == 1
    assert np.all(fc.u == 0.0)


def test_given_initial_brakes_win_and_a_different_trim_is_reported(fc_factory):
    fc = fc_factory(initial_brakes_nm=(-0.5, -0.3))
    for msg in trim_brakes(mavlink.MAVLink(None), 0, TRIM):
        fc._on_hil(_decoded(msg))
    assert np.allclose(fc.u, (-0.5, 0.0, -0.3, -0.3))
    assert any("differ from the SITL's trim" in w for w in fc.warnings)


HOLD = Mode("hold", 7 << 16, None,
            lambda target, estimate, gains, state, dt: (target.attitude_rad, state),
            mavlink.MAV_STANDARD_MODE_ORBIT)


@pytest.fixture()
def with_hold(monkeypatch):
    """A second mode, registered the way a new one is (an entry in modes.MODES)."""
    monkeypatch.setitem(modes.MODES, HOLD.name, HOLD)
    return HOLD


def test_every_registered_mode_is_listed(with_hold):
    listed = mode_protocol.available_modes(0)
    assert [(m.mode_index, m.number_modes, m.mode_name, m.custom_mode) for m in listed] == \
        [(1, 5, "ATTITUDE", 6 << 16), (2, 5, "ALTITUDE", 2 << 16), (3, 5, "POSITION", 3 << 16),
         (4, 5, "MAX_ALTITUDE", 4 << 16 | 3 << 24), (5, 5, "HOLD", 7 << 16)]
    assert listed[1].standard_mode == mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD
    assert listed[2].standard_mode == mavlink.MAV_STANDARD_MODE_POSITION_HOLD
    assert listed[4].standard_mode == mavlink.MAV_STANDARD_MODE_ORBIT
    assert [m.mode_name for m in mode_protocol.available_modes(5)] == ["HOLD"]
    assert mode_protocol.available_modes(6) == []


@pytest.mark.parametrize("param2, param3, expected", [
    (6 << 16, 0, "attitude"),  # the whole custom_mode: pymavlink, MAVProxy's `mode`
    (6, 0, "attitude"),  # PX4's main and sub mode: MAVSDK's offboard start
    (7 << 16, 0, "hold"), (7, 0, "hold"),
    (12345, 0, None), (math.nan, 0, None), (-1, 0, None),
])
def test_do_set_mode_names_a_mode_either_way(with_hold, param2, param3, expected):
    mode = mode_protocol.mode_for_set_mode(param2, param3)
    assert (mode.name if mode else None) == expected


def test_commands_select_modes_and_refuse_unknown_ones(fc_factory, with_hold):
    fc = fc_factory()
    acks = []
    fc.face.link.send = lambda msg, address=None: acks.append(msg)

    def command(number, *params):
        msg = fc.face.link.mav.command_long_encode(1, 1, number, 0, *params,
                                                   *[0] * (7 - len(params)))
        fc.face.handle(_decoded(msg, 255, 190), ("127.0.0.1", 1))
        return acks[-1].result

    assert command(mavlink.MAV_CMD_DO_SET_MODE, 1, 7 << 16) == mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode is HOLD
    assert command(mavlink.MAV_CMD_DO_SET_MODE, 1, 99) == mavlink.MAV_RESULT_DENIED
    assert fc.autopilot.mode is HOLD  # unchanged
    assert command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0) == mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode.name == "attitude"
    assert command(mavlink.MAV_CMD_DO_SET_STANDARD_MODE,
                   mavlink.MAV_STANDARD_MODE_ORBIT) == mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode is HOLD
    assert command(mavlink.MAV_CMD_DO_SET_STANDARD_MODE,
                   mavlink.MAV_STANDARD_MODE_LAND) == mavlink.MAV_RESULT_DENIED
    before = len(acks)
    msg = fc.face.link.mav.command_long_encode(2, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 6 << 16,
                                               0, 0, 0, 0, 0)
    fc.face.handle(_decoded(msg, 255, 190), ("127.0.0.1", 1))  # for system 2: not for us
    assert len(acks) == before and fc.autopilot.mode is HOLD


def test_qgroundcontrols_standard_modes_requests_are_answered(fc_factory, with_hold):
    """QGroundControl's StandardModes: REQUEST_MESSAGE 435 for index 1, then the next, until
    mode_index reaches number_modes; each ACCEPTED and answered by one AVAILABLE_MODES."""
    fc = fc_factory()
    sent = []
    fc.face.link.send = lambda msg, address=None: sent.append(msg)
    names, index = [], 1
    while True:
        msg = fc.face.link.mav.command_long_encode(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                                   mode_protocol.MSG_ID_AVAILABLE_MODES, index,
                                                   0, 0, 0, 0, 0)
        fc.face.handle(_decoded(msg, 255, 190), ("127.0.0.1", 1))
        ack, mode = sent[-2:]
        assert ack.result == mavlink.MAV_RESULT_ACCEPTED and mode.mode_index == index
        names.append(mode.mode_name)
        if mode.mode_index >= mode.number_modes:
            break
        index += 1
    assert names == ["ATTITUDE", "ALTITUDE", "POSITION", "MAX_ALTITUDE", "HOLD"]
    msg = fc.face.link.mav.command_long_encode(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                               mode_protocol.MSG_ID_AVAILABLE_MODES, 6, 0, 0,
                                               0, 0, 0)
    fc.face.handle(_decoded(msg, 255, 190), ("127.0.0.1", 1))
    assert sent[-1].result == mavlink.MAV_RESULT_DENIED  # no sixth mode
