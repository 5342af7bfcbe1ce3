"""Altitude hold through the real chain: `autogyro-sitl` and `autogyro-fc` as processes, and an
outside pymavlink station (tests/station.py) that sends SET_POSITION_TARGET_LOCAL_NED with only
z set, 20 m above where the vehicle flies. The flight controller switches to altitude hold
(HEARTBEAT custom_mode 2 << 16), echoes the target (POSITION_TARGET_LOCAL_NED) and climbs on
its EKF's estimate; the truth stream says where the vehicle really is."""

from __future__ import annotations

import numpy as np
import pytest

from flight_controller.position_targets import Z_ONLY
from gcs_tools.verdict import step_metrics
from mavlink_io.endpoint import mavlink
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station, collect

pytestmark = pytest.mark.slow  # ~90 s of wall time on a loaded 2-core machine
DURATION_S = 260.0
STEP_M = 20.0


@pytest.fixture(scope="module")
def climb():
    hil, truth_port = free_ports(2)
    truth = Station(bind_port=truth_port, keep=("LOCAL_POSITION_NED",))
    station = Station(keep=("POSITION_TARGET_LOCAL_NED", "HEARTBEAT"))
    fc = start_fc(hil, "--gcs-port", str(station.port), "--idle-exit", "3")
    sitl = start_sitl(hil, truth_port, "--speed", "max", "--duration", str(DURATION_S))
    try:
        station.wait_text("control on", 120)
        station.heartbeat()
        truth.drain()  # where the vehicle is now, not where it was at the start
        now = truth.wait_message("LOCAL_POSITION_NED", timeout=10)
        start_z, t_command = -now.z, now.time_boot_ms * 1e-3
        target = start_z + STEP_M
        station.send(station.mav.set_position_target_local_ned_encode(
            0, 1, 1, mavlink.MAV_FRAME_LOCAL_NED, Z_ONLY, 0, 0, -target, 0, 0, 0, 0, 0, 0, 0,
            0))
        echo = station.wait_message("POSITION_TARGET_LOCAL_NED", timeout=10)
        heartbeat = station.wait_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1, 5)
        collect([truth, station], 600, until=lambda _: sitl.poll() is not None)
        code, _ = finish(sitl, timeout=60)
        finish(fc, timeout=60)
    finally:
        truth.close()
        station.close()
    positions = truth.kept["LOCAL_POSITION_NED"]
    series = {"t_s": np.array([m.time_boot_ms * 1e-3 for m in positions]),
              "z_c_m": np.array([-m.z for m in positions])}
    return dict(code=code, start_z=start_z, target=target, t_command=t_command, echo=echo,
                heartbeat=heartbeat, series=series, texts=station.texts)


def test_the_target_selects_altitude_hold_and_is_echoed(climb):
    assert climb["code"] == 0
    assert climb["heartbeat"].custom_mode == 2 << 16
    assert climb["echo"].z == pytest.approx(-climb["target"], abs=1e-3)
    assert climb["echo"].type_mask == Z_ONLY
    assert any("mode ALTITUDE" in t for t in climb["texts"])


def test_the_vehicle_climbs_and_holds(climb):
    series, target = climb["series"], climb["target"]
    t, z = series["t_s"], series["z_c_m"]
    metrics = step_metrics(series, climb["t_command"], "z_c_m", climb["start_z"], target)
    hold = np.abs(z[t >= t[-1] - 40.0] - target)
    print(f"altitude step through the chain: start {climb['start_z']:.2f} m at "
          f"t = {climb['t_command']:.1f} s, {metrics}, |error| over the last 40 s: "
          f"max {hold.max():.2f} m, mean {hold.mean():.2f} m")
    assert metrics["rise_time_s"] < 120.0
    assert metrics["overshoot"] < 4.0
    assert hold.max() < 1.5
