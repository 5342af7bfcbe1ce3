"""MAVSDK (4.x, the native binding) against the real SITL and flight controller: it connects,
reads the attitude, gets and sets a parameter, an offboard set_attitude with 6 deg of pitch
moves beta_r to 6 deg, and an offboard set_position_ned 10 m higher makes the vehicle hold
that position (position hold: z and the cross-wind y; north is the tether's) and climb."""

import asyncio
import json

import pytest

from tests.sitl_harness import finish, free_ports, start_fc, start_sitl

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

mavsdk = pytest.importorskip("mavsdk.asyncio", reason="MAVSDK 4.x is not installed")


async def _session(port: int) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.offboard import OffboardAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.offboard import Attitude

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=20.0)
        assert system is not None, "MAVSDK found no autopilot"
        async for euler in TelemetryAsync(system).subscribe_attitude_euler():  # noqa: B007
            if euler.timestamp_us >= SETTLED_US:
                break
        param = ParamAsync(system)
        before = await param.get_param_float("KP_BETA")
        await param.set_param_float("KP_BETA", 97.0)
        after = await param.get_param_float("KP_BETA")
        offboard = OffboardAsync(system)
        await offboard.set_attitude(Attitude(0.0, 6.0, 0.0, 0.5))
        await offboard.start()
        await asyncio.sleep(2.0)
        return {"pitch_deg": euler.pitch_deg, "roll_deg": euler.roll_deg, "before": before,
                "after": after}


SETTLED_US = 2_000_000  # the filter's roll swings to +-0.6 deg in its first second of flight


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mavsdk")
    hil, truth, station = free_ports(3)
    fc = start_fc(hil, "--gcs-port", str(station), "--idle-exit", "3", "--stats",
                  str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", "25")
    try:
        result = asyncio.run(asyncio.wait_for(_session(station), 90))
    finally:
        finish(sitl, timeout=240)
        finish(fc, timeout=60)
    result["fc"] = json.loads((tmp / "fc.json").read_text())
    return result


def test_mavsdk_reads_the_attitude(session):
    assert session["pitch_deg"] == pytest.approx(4.5, abs=0.3)  # nose up = +beta
    assert abs(session["roll_deg"]) < 0.5


def test_mavsdk_gets_and_sets_a_parameter(session):
    assert session["before"] == 100.0 and session["after"] == 97.0
    assert session["fc"]["parameters"]["KP_BETA"] == 97.0


def test_mavsdk_offboard_attitude_moves_beta_r(session):
    assert session["fc"]["reference_deg"][1] == pytest.approx(6.0, abs=1e-3)


async def _offboard_position(port: int) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.offboard import OffboardAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.offboard import PositionNedYaw

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=20.0)
        assert system is not None, "MAVSDK found no autopilot"
        telemetry = TelemetryAsync(system)
        async for start in telemetry.subscribe_position_velocity_ned():  # noqa: B007
            break
        target_down = start.position.down_m - CLIMB_M
        offboard = OffboardAsync(system)
        await offboard.set_position_ned(PositionNedYaw(start.position.north_m, 0.0,
                                                       target_down, 0.0))
        await offboard.start()
        await asyncio.sleep(OFFBOARD_WALL_S)
        async for end in telemetry.subscribe_position_velocity_ned():  # noqa: B007
            break
        return {"start_down": start.position.down_m, "target_down": target_down,
                "end_down": end.position.down_m}


CLIMB_M = 10.0
OFFBOARD_WALL_S = 25.0  # at 2x real time: 50 s of flight after the command


@pytest.fixture(scope="module")
def position_session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mavsdk_position")
    hil, truth, station = free_ports(3)
    fc = start_fc(hil, "--gcs-port", str(station), "--idle-exit", "3", "--stats",
                  str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "2", "--duration", "90")
    try:
        result = asyncio.run(asyncio.wait_for(_offboard_position(station), 120))
    finally:
        finish(sitl, timeout=240)
        finish(fc, timeout=60)
    result["fc"] = json.loads((tmp / "fc.json").read_text())
    return result


def test_mavsdk_offboard_position_holds_the_new_altitude_and_climbs(position_session):
    fc, s = position_session["fc"], position_session
    assert fc["mode"] == "position"  # z and y set: station keeping
    assert fc["altitude_target_m"] == pytest.approx(-s["target_down"], abs=1e-3)
    assert fc["lateral_target_m"] == pytest.approx(0.0, abs=1e-6)
    assert s["start_down"] - s["end_down"] > 0.5 * CLIMB_M  # most of the way up in 50 s
