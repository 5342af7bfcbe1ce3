"""The SITL's SIM_* parameters in the flight controller's list, frame by frame: listed from the
start (the count stations see never changes), NaN until the SITL has told them and then
announced, a station's PARAM_SET passed on and answered by the SITL's echo (applied or
refused). The flight controller runs in this process; a socket with the SITL's parameter
table stands in for the SITL."""

from __future__ import annotations

import math
import time

import pytest

from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.identity import SITL_COMPONENT_ID
from mavlink_io.parameters import ParameterServer
from sitl.truth_stream import SimParameters


@pytest.fixture()
def rig():
    sitl = MavlinkEndpoint(system_id=1, component_id=SITL_COMPONENT_ID)
    table = ParameterServer(sitl, SimParameters(10.0, 0.0), SITL_COMPONENT_ID, 1)
    station = MavlinkEndpoint(system_id=255, component_id=190)
    fc = FlightController(FcOptions(sitl_port=sitl.port, gcs_ports=(station.port,)))
    yield fc, sitl, table, station
    fc.close()
    for link in (sitl, station):
        link.close()


def _pump(fc, sitl, table, seconds=0.5):
    """Lets the frames go round: the SITL answers, the flight controller takes its answers."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        for msg, address, _ in sitl.receive(0.01):
            table.handle(msg, address)
        for msg, _, _ in fc.hil.receive(0.01):
            fc._on_hil(msg)


def _values(station, seconds=0.5) -> list:
    end, got = time.monotonic() + seconds, []
    while time.monotonic() < end:
        got += [m for m, _, _ in station.receive(0.02) if m.get_type() == "PARAM_VALUE"]
    return got


def _ask(fc, station, msg):
    fc.face.handle(station.mav.parse_buffer(msg.pack(station.mav))[0], ("127.0.0.1",
                                                                        station.port))


def test_listed_from_the_start_then_told_then_set_through_the_sitl(rig):
    fc, sitl, table, station = rig
    _ask(fc, station, station.mav.param_request_list_encode(1, 1))
    listed = _values(station)
    assert len(listed) == 36 and {m.param_count for m in listed} == {36}
    sim = {mavlink_text(m.param_id): m.param_value for m in listed if m.param_index >= 32}
    assert set(sim) == {"SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_SHEAR", "SIM_TETHER_FAIL"}
    assert all(map(math.isnan, sim.values()))
    fc.relay.service()
    _pump(fc, sitl, table)
    told = {mavlink_text(m.param_id): m.param_value for m in _values(station)}
    assert told == pytest.approx({"SIM_WIND_SPD": 10.0, "SIM_WIND_DIR": 0.0,
                                  "SIM_WIND_SHEAR": 1.0 / 7.0,
                                  "SIM_TETHER_FAIL": 0.0})  # announced once known
    _ask(fc, station, station.mav.param_set_encode(1, 1, b"SIM_WIND_SPD", 12.0,
                                                  mavlink.MAV_PARAM_TYPE_REAL32))
    _pump(fc, sitl, table)
    assert [(m.param_index, m.param_value) for m in _values(station)] == [(32, 12.0)]
    _ask(fc, station, station.mav.param_set_encode(1, 1, b"SIM_WIND_SPD", 99.0,
                                                  mavlink.MAV_PARAM_TYPE_REAL32))
    _pump(fc, sitl, table)
    assert [m.param_value for m in _values(station)] == [12.0]  # refused: unchanged
    assert fc.relay.values["SIM_WIND_SPD"] == 12.0 and table.table.get("SIM_WIND_SPD") == 12.0
