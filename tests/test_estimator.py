"""The attitude EKF on the SITL's sensor models in steady flight (controller on the truth, so
the estimator is judged alone). Where it stands; the flight-controller issue tightens it."""

import math

import numpy as np
import pytest

from flight_controller.attitude import AttitudeGains, control
from flight_controller.estimator import AttitudeEkf
from gcs_tools.offline import initial_integrators
from sitl import conventions
from sitl.model.model import Model
from sitl.model.params import VehicleParams
from sitl.model.trim import trim
from sitl.sensors.suite import SensorSuite
from sitl.truth import truth_from_step

DT = 0.004


@pytest.fixture(scope="module")
def run():
    params = VehicleParams()
    start = trim(params, 4.5)
    model, wind = Model(params), Model(params).default_wind
    gains = AttitudeGains()
    integrators, u = initial_integrators(gains, start.brakes_nm), start.brakes_nm
    suite = SensorSuite(physics_rate_hz=250, gravity_m_s2=params.environment.gravity_m_per_s2)
    rng = np.random.default_rng(3)
    sensors = suite.initial_state(rng)
    ekf = AttitudeEkf()
    step = model.advance(start.x, 0.0, DT, 1, u, wind)
    truth = truth_from_step(step, wind, u)
    errors, nees = [], []
    for k in range(int(60 / DT)):
        frame, sensors = suite.step(truth, k, rng, sensors)
        if not ekf.initialised:
            ekf.initialise(frame.imu.accel_frd_m_s2, frame.magnetometer.field_frd_gauss)
        ekf.predict(frame.imu.gyro_frd_rad_s, DT)
        ekf.update_accel(frame.imu.accel_frd_m_s2)
        if frame.magnetometer is not None:
            ekf.update_mag(frame.magnetometer.field_frd_gauss)
        true_euler = np.array(conventions.euler_from_model(*truth.attitude_rad))
        err = ekf.euler - true_euler
        err[2] = math.atan2(math.sin(err[2]), math.cos(err[2]))
        if k * DT > 10.0:
            errors.append(err)
            nees.append(err @ np.linalg.solve(ekf.covariance[:3, :3], err))
        if k % 2 == 0:
            command = control(gains, integrators, truth.attitude_rad, (0, math.radians(4.5), 0),
                              2 * DT)
            integrators, u = command.integrators, command.u
        step = model.advance(step.x, k * DT, DT, 1, u, wind)
        truth = truth_from_step(step, wind, u)
    return np.degrees(np.array(errors)), np.array(nees), ekf


def test_attitude_tracks_the_truth(run):
    errors, _, _ = run
    rms = np.sqrt((errors ** 2).mean(axis=0))  # roll, pitch, yaw
    assert rms[1] < 0.08 and rms[0] < 0.15 and rms[2] < 0.25, rms


def test_covariance_is_roughly_consistent(run):
    _, nees, _ = run
    assert 0.3 < nees.mean() < 10.0  # 3 for a perfectly consistent 3-dof estimate


def test_gyro_bias_is_being_learned(run):
    assert np.all(np.abs(run[2].gyro_bias) < 5e-3)
