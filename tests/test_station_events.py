"""A chain run's station reports what another station changed, and nothing else: the values the
flight controller announces on its own (the SITL's SIM_* once it has told them, at t = 0) are
the ones the run started with, so they are no news; a gain another station sets is, with the
value it replaced. The run's station is the Chain's, its two sockets bound, no process started;
a socket here speaks as the flight controller."""

from __future__ import annotations

import math

import pytest

from gcs_tools.chain import Chain, starting_parameters
from gcs_tools.offline import SIGNALS
from gcs_tools.scenario import load_scenario
from mavlink_io.conventions import wind_from_direction_deg
from mavlink_io.endpoint import MavlinkEndpoint, mavlink
from mavlink_io.identity import FC_COMPONENT_ID, LOOPBACK, SYSTEM_ID
from tests.sitl_harness import ROOT

SCENARIO = load_scenario(ROOT / "scenarios" / "wind_step.toml", SIGNALS)


@pytest.fixture()
def station(tmp_path):
    chain = Chain(SCENARIO, tmp_path)
    chain._open_station()
    fc = MavlinkEndpoint(system_id=SYSTEM_ID, component_id=FC_COMPONENT_ID)
    yield chain.station, lambda name, value: _announce(fc, chain.ports["gcs"], name, value)
    fc.close()
    chain.stop()


def _announce(fc: MavlinkEndpoint, port: int, name: str, value: float) -> None:
    fc.send(fc.mav.param_value_encode(name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32, 19, 0),
            (LOOPBACK, port))


def _events_after(station, seconds: float = 0.3) -> list[str]:
    station.poll(seconds)
    return [event["what"] for event in station.counters.station_events]


def test_the_sim_values_announced_at_the_start_are_no_news(station):
    station, announce = station
    env = SCENARIO.params.environment
    for name, value in (("SIM_WIND_SPD", env.wind_speed_m_per_s),
                        ("SIM_WIND_DIR", wind_from_direction_deg(env.wind_direction_deg)),
                        ("SIM_WIND_SHEAR", env.wind_shear_exponent), ("KP_BETA", 100.0)):
        announce(name, value)
    assert _events_after(station) == []


def test_another_stations_gain_is_reported_with_the_value_it_replaced(station):
    station, announce = station
    announce("KP_BETA", 90.0)
    assert _events_after(station) == ["KP_BETA = 90 set by another station (was 100)"]


def test_the_starting_parameters_are_the_runs_gains_and_the_sitls_sim_values():
    start = starting_parameters(SCENARIO)
    assert start["KP_BETA"] == 100.0 and start["SIM_WIND_SPD"] == 10.0
    assert math.isclose(start["SIM_WIND_SHEAR"], 1.0 / 7.0)
    assert set(start) >= {"SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_SHEAR"}
