"""MAVSDK (4.x, the native binding) against the real SITL and flight controller: it connects,
reads the attitude, gets and sets a parameter, and an offboard set_attitude with 6 deg of
pitch moves beta_r to 6 deg."""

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
