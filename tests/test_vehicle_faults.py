"""Vehicle faults from a scenario: how they act (pure functions), how the flight controller
notices the sensor ones, and how each run ends: controlled, degraded, or crashed with the
reason, never a silent NaN. The shipped faults scenario runs through the real chain."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flight_controller.sensor_health import SensorHealth
from gcs_tools.offline import SIGNALS
from gcs_tools.scenario import ScenarioError, scenario_from_dict
from sitl import vehicle_faults as vf
from sitl.sensors.suite import SensorFrame
from tests.sitl_harness import ROOT, autogyro


def test_brake_faults_override_the_command_only_while_active():
    faults = (vf.VehicleFault("brake_stuck", 10.0, 5.0, rotor=0, torque_nm=-0.8),
              vf.VehicleFault("brake_dead", 12.0, rotor=2))
    u = np.array([-0.3, 0.0, -0.2, -0.2])
    np.testing.assert_array_equal(vf.brakes(faults, 9.0, u), u)
    np.testing.assert_array_equal(vf.brakes(faults, 13.0, u), [-0.8, 0.0, 0.0, -0.2])
    np.testing.assert_array_equal(vf.brakes(faults, 15.0, u), [-0.3, 0.0, 0.0, -0.2])
    assert vf.onsets(faults, 9.99, 10.0) == ["fault: brake A stuck at -0.8 Nm for 5 s"]
    assert vf.onsets(faults, 14.99, 15.0) == ["fault cleared: brake A stuck at -0.8 Nm for 5 s"]


def test_sensor_faults_drop_or_freeze_the_reading():
    frame = SensorFrame(0, 1.0, 0x1FFF, dict(imu="imu1", magnetometer="mag1", barometer="baro1",
                                             gps=None))
    faults = (vf.VehicleFault("sensor_dropout", 0.0, sensor="imu"),
              vf.VehicleFault("sensor_stuck", 0.0, sensor="magnetometer"))
    out, frozen = vf.sensor_frame(faults, 1.0, frame, {})
    assert out.imu is None and not out.fields_updated & 0x3F and out.fields_updated & 0x1C0
    later = SensorFrame(1, 1.1, 0x1FFF, dict(imu="imu2", magnetometer="mag2", barometer="baro2",
                                             gps=None))
    out, frozen = vf.sensor_frame(faults, 1.1, later, frozen)
    assert out.magnetometer == "mag1" and out.barometer == "baro2"
    assert vf.gps_outage((vf.VehicleFault("gps_outage", 5.0, 1.0),), 5.5)
    assert vf.gust_speed((vf.VehicleFault("gust", 5.0, 1.0, speed_m_s=8.0),), 5.5) == 8.0


def test_sensor_health_sees_stuck_and_silent_sensors():
    health = SensorHealth()
    for k in range(30):
        health.observe("imu", k * 0.004, (1.0,) if k >= 3 else (float(k),))
        events = health.update(k * 0.004)
        if k == 28:  # the 25th repeat of the reading that arrived at k = 3
            assert events == ["imu stuck"]
    assert not health.healthy("imu")
    health.observe("imu", 0.2, (2.0,))
    assert health.update(0.2) == ["imu back"]
    health.observe("barometer", 0.2, (1.0,))
    assert health.update(0.75) == ["imu out", "barometer out"]


@pytest.mark.parametrize("fault, message", [
    ({"t_s": 1, "kind": "brake_melted"}, "kind = 'brake_melted'; allowed"),
    ({"t_s": 1, "kind": "brake_dead"}, "(brake_dead): missing rotor"),
    ({"t_s": 1, "kind": "brake_dead", "rotor": "C"}, "rotor = 'C'; one of A, B, D, E"),
    ({"t_s": 1, "kind": "brake_stuck", "rotor": "A", "torque_nm": 2}, "torque_nm = 2 Nm is out"),
    ({"t_s": 1, "kind": "sensor_stuck", "sensor": "lidar"}, "sensor = 'lidar'; one of imu"),
    ({"t_s": 1, "kind": "gust", "speed_m_s": 1, "rotor": "A"}, "unknown key 'rotor'"),
])
def test_fault_mistakes_are_named(fault, message):
    with pytest.raises(ScenarioError) as err:
        scenario_from_dict({"name": "t", "duration_s": 10, "faults": [fault]}, SIGNALS)
    assert message in str(err.value)


def _run(scenario: Path, out: Path, *args) -> dict:
    proc = autogyro("run", str(scenario), "--out", str(out), "--quiet", *args, timeout=900)
    assert "Traceback" not in proc.stderr, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert proc.returncode == (0 if summary["passed"] else 1)
    return summary


def _scenario(tmp_path, name, fault: str, checks: str) -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\nduration_s = 60\n[[faults]]\n{fault}\n[[checks]]\n'
                    f'{checks}\n')
    return path


@pytest.mark.slow
@pytest.mark.reliability
def test_gust_past_the_envelope_crashes_with_the_reason(tmp_path, reliability):
    path = _scenario(tmp_path, "gust", 't_s = 10\nkind = "gust"\nspeed_m_s = 30',
                     'signal = "beta_error_deg"\nstat = "max_abs"\nmax = 0.5')
    summary = _run(path, tmp_path / "out", "--offline")
    assert summary["outcome"].startswith("crashed: diverged at t = ")
    assert "flap" in summary["outcome"] or "rotor" in summary["outcome"]
    series = np.load(tmp_path / "out" / "timeseries.npz")
    assert np.all(np.isfinite(series["beta_deg"]))  # up to the last healthy state
    reliability("gust past the envelope", "scenario fault: +30 m/s at 10 s (offline)", 1,
                f"outcome {summary['outcome']}; no NaN in the series")


@pytest.mark.slow
@pytest.mark.reliability
def test_a_brake_stuck_on_degrades_and_says_so(tmp_path, reliability):
    path = _scenario(tmp_path, "stuck", 't_s = 10\nkind = "brake_stuck"\nrotor = "B"\n'
                     'torque_nm = -1.0', 'signal = "beta_error_deg"\nstat = "mean_abs"\n'
                     'from_s = 40\nmax = 0.05')
    summary = _run(path, tmp_path / "out", "--offline")
    assert summary["outcome"] == "degraded" and summary["diverged"] is None
    assert summary["checks"][0]["value"] > 1.0  # beta pulled far from beta_r, and reported
    reliability("brake stuck fully on", "scenario fault: brake B at -1 Nm from 10 s (offline)",
                1, f"outcome {summary['outcome']}: mean |beta - beta_r| "
                   f"{summary['checks'][0]['value']:.2f} deg, no divergence")


@pytest.mark.slow
@pytest.mark.reliability
def test_shipped_faults_scenario_through_the_chain(tmp_path, reliability):
    summary = _run(ROOT / "scenarios" / "faults.toml", tmp_path)
    assert summary["outcome"] == "controlled", summary["checks"]
    texts = " | ".join(summary["chain"]["statustexts"])
    fc = json.loads((tmp_path / "fc_stats.json").read_text())
    assert fc["sensor_faults_detected"] == 3  # GPS out, magnetometer stuck, IMU out
    assert fc["estimator_restarts"] == 1  # after the IMU came back
    for said in ("FC: magnetometer back", "FC: imu back", "brake D stuck"):
        assert said in texts, texts
    checks = "; ".join(f"{c['name']}: {c['value']:.3g}" for c in summary["checks"])
    reliability("brake dead, GPS outage, magnetometer stuck, IMU out, brake stuck",
                "scenarios/faults.toml through the chain (one after another)", 5,
                f"outcome {summary['outcome']}; FC detected {fc['sensor_faults_detected']} "
                f"sensor faults, restarted its estimator once; {checks}")
