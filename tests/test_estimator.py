"""The navigation EKF on the SITL's sensor models, with the paper's controller flying on its
estimate (the estimator's errors feed back, as in the real flight controller)."""

import math

import numpy as np
import pytest
from scipy.stats import chi2

from flight_controller.attitude import AttitudeGains, control, initial_integrators
from flight_controller.estimator import NavigationEkf
from mavlink_io import conventions
from sitl.model.model import Model
from sitl.model.params import VehicleParams
from sitl.model.trim import trim
from sitl.sensors.suite import SensorSuite
from sitl.truth import truth_from_step

DT = 0.004
FILTER_HZ = 100  # the filter runs at the magnetometer's samples
SETTLE_S = 20.0


def _feed(ekf, frame, home) -> bool:
    """As the flight controller feeds it: every IMU sample accumulated, the filter run (predict,
    then the updates) when a measurement arrives (100 Hz, the magnetometer's rate). True if it
    ran."""
    imu, gps = frame.imu, frame.gps
    ekf.accumulate_imu(imu.gyro_frd_rad_s, imu.accel_frd_m_s2, DT)
    has_gps = gps is not None and gps.has_fix
    if frame.magnetometer is None and frame.barometer is None and not has_gps:
        return False
    ekf.propagate()
    if frame.magnetometer is not None:
        ekf.update_mag(frame.magnetometer.field_frd_gauss)
    if frame.barometer is not None:
        ekf.update_baro(frame.barometer.pressure_altitude_m - home[2])
    if has_gps:
        ekf.update_gps(conventions.ned_from_geodetic(gps.lat_deg, gps.lon_deg, gps.alt_m, *home),
                       gps.vel_ned_m_s)
    return True


def fly(seconds: float, seed: int):
    params = VehicleParams()
    start = trim(params, 4.5)
    model = Model(params)
    wind = model.default_wind
    gains = AttitudeGains()
    integrators, u = initial_integrators(gains, start.brakes_nm), start.brakes_nm
    suite = SensorSuite(physics_rate_hz=250, gravity_m_s2=params.environment.gravity_m_per_s2)
    gps_params = suite.params.gps
    home = (gps_params.home_lat_deg, gps_params.home_lon_deg, gps_params.home_alt_m)
    rng = np.random.default_rng(seed)
    sensors = suite.initial_state(rng)
    ekf = NavigationEkf()
    step = model.advance(start.x, 0.0, DT, 1, u, wind)
    truth = truth_from_step(step, wind, u)
    errors, nees, attitude = [], [], []
    for k in range(int(seconds / DT)):
        frame, sensors = suite.step(truth, k, rng, sensors)
        ran = False
        if not ekf.initialised:
            if frame.gps is not None and frame.magnetometer is not None:
                gps = frame.gps
                ekf.initialise(frame.imu.accel_frd_m_s2, frame.magnetometer.field_frd_gauss,
                               conventions.ned_from_geodetic(gps.lat_deg, gps.lon_deg, gps.alt_m,
                                                             *home), gps.vel_ned_m_s)
        else:
            ran = _feed(ekf, frame, home)
        true_euler = np.array(conventions.euler_from_model(*truth.attitude_rad))
        if k * DT > SETTLE_S and ran:  # the estimate at the filter's own times (100 Hz)
            err = ekf.euler - true_euler
            err[2] = math.atan2(math.sin(err[2]), math.cos(err[2]))
            errors.append(err)
            nees.append(err @ np.linalg.solve(ekf.covariance[:3, :3], err))
            attitude.append(truth.attitude_rad)
        if k % 2 == 0:  # the controller at 125 Hz on the estimate once the filter has settled
            feedback = conventions.model_from_euler(*ekf.euler) if k * DT > 5.0 else \
                truth.attitude_rad
            command = control(gains, integrators, np.array(feedback), (0, math.radians(4.5), 0),
                              2 * DT)
            integrators, u = command.integrators, command.u
        step = model.advance(step.x, k * DT, DT, 1, u, wind)
        truth = truth_from_step(step, wind, u)
    return (np.degrees(np.array(errors)), np.array(nees), np.degrees(np.array(attitude)), ekf)


@pytest.fixture(scope="module")
def run():
    return fly(60.0, seed=11)


def test_attitude_error_in_closed_loop(run):
    errors = run[0]
    rms = np.sqrt((errors ** 2).mean(axis=0))  # roll, pitch, yaw
    assert rms[1] < 0.05 and rms[0] < 0.1 and rms[2] < 0.1, rms


def test_covariance_is_consistent(run):
    nees = run[1]
    assert 1.0 < nees.mean() < 8.0  # 3 for a consistent 3-dof estimate; the bias floor adds


def test_the_vehicle_is_held_on_the_estimate(run):
    attitude = run[2]  # xi, beta, chi of the truth, from 20 s to 60 s after trim
    assert np.abs(attitude[:, 1] - 4.5).max() < 0.15  # the slow pitch loop is still settling
    assert np.abs(attitude[:, 0]).max() < 0.5 and np.abs(attitude[:, 2]).max() < 0.5


def test_biases_are_plausible(run):
    ekf = run[3]
    assert np.all(np.abs(ekf.gyro_bias) < 5e-3) and np.all(np.abs(ekf.accel_bias) < 0.05)


def test_analytic_predict_jacobian_matches_finite_differences():
    from flight_controller import estimator as est

    ekf = NavigationEkf()
    ekf.initialise([0.8, 0.05, -9.7], [0.24, -0.03, 0.39], [1.0, 2.0, -3.0], [0.3, -0.2, 0.1])
    ekf.kf.x[9:] = [1e-3, -2e-3, 5e-4, 0.01, -0.02, 0.005]
    x0 = ekf.kf.x.copy()
    gyro, accel, dt = np.array([0.02, -0.01, 0.03]), np.array([0.7, 0.1, -9.6]), 0.004

    def step(x):
        ekf.kf.x = x.copy()
        ekf.kf.P = np.eye(est.N_STATES)
        ekf.predict(gyro, accel, dt)
        return ekf.kf.x.copy()

    ekf.kf.x = x0.copy()
    ekf.kf.P = np.eye(est.N_STATES)
    ekf.predict(gyro, accel, dt)
    f_ft = ekf.kf.P - ekf._process_noise(dt)  # with P = I the update leaves F F^T + Q
    numeric = np.column_stack([(step(x0 + e * 1e-6) - step(x0 - e * 1e-6)) / 2e-6
                               for e in np.eye(est.N_STATES)])
    np.testing.assert_allclose(f_ft, numeric @ numeric.T, atol=1e-7)


NEES_SEEDS = range(100, 106)
NEES_TIMES_S = (30.0, 45.0, 60.0)  # 15 s apart: far beyond the errors' correlation time


@pytest.mark.slow
def test_nees_within_its_chi_square_bounds():
    """Monte Carlo consistency: the attitude NEES at fixed times over independent seeds.
    For a consistent filter their mean is chi-square with 3 n degrees of freedom over n; the
    test takes the two-sided 99 % interval. (Measured: mean 4.15 of n = 18, interval
    [1.72, 4.72]: consistent, a little overconfident, from the accelerometer-bias floor.)"""
    samples = []
    for seed in NEES_SEEDS:
        nees = fly(NEES_TIMES_S[-1], seed=seed)[1]
        samples += [nees[int(round((t - SETTLE_S) * FILTER_HZ)) - 2] for t in NEES_TIMES_S]
    n = len(samples)
    low, high = chi2.ppf(0.005, 3 * n) / n, chi2.ppf(0.995, 3 * n) / n
    assert low < np.mean(samples) < high, (np.mean(samples), low, high)


def test_analytic_rotation_jacobians_match_finite_differences():
    from flight_controller import estimator as est

    angles, v = np.array([0.3, -0.2, 1.1]), np.array([0.245, -0.03, 0.394])
    h = 1e-6

    def numeric(fun):
        return np.column_stack([(fun(angles + e * h) - fun(angles - e * h)) / (2 * h)
                                for e in np.eye(3)])

    np.testing.assert_allclose(est._rotation_jacobian(angles, v),
                               numeric(lambda a: est.rotation_frd_from_ned(*a) @ v), atol=1e-9)
    np.testing.assert_allclose(est._rotated_jacobian(angles, v),
                               numeric(lambda a: est.rotation_frd_from_ned(*a).T @ v), atol=1e-9)


def test_accumulated_samples_propagate_as_their_mean():
    """propagate() over n accumulated samples is one predict() with their mean rate and specific
    force over the whole interval; the reported body rates stay the latest sample's."""
    def fresh():
        ekf = NavigationEkf()
        ekf.initialise([0.8, 0.05, -9.7], [0.24, -0.03, 0.39], [1.0, 2.0, -3.0])
        return ekf

    samples = [([0.02, -0.01, 0.03], [0.7, 0.1, -9.6]), ([0.05, 0.0, 0.01], [0.6, 0.2, -9.9]),
               ([0.01, 0.02, -0.02], [0.9, 0.0, -9.7])]
    accumulated, direct = fresh(), fresh()
    for gyro, accel in samples:
        accumulated.accumulate_imu(gyro, accel, DT)
    assert accumulated.pending_s == pytest.approx(3 * DT)
    accumulated.propagate()
    direct.predict(np.mean([g for g, _ in samples], axis=0),
                   np.mean([a for _, a in samples], axis=0), 3 * DT)
    np.testing.assert_allclose(accumulated.kf.x, direct.kf.x, atol=1e-12)
    np.testing.assert_allclose(accumulated.kf.P, direct.kf.P, atol=1e-15)
    assert accumulated.pending_s == 0.0
    np.testing.assert_allclose(accumulated.rates_frd, samples[-1][0], atol=1e-12)


def test_predict_is_strapdown_kinematics():
    """One predict against an independent strapdown step (scipy's rotations): Euler rates
    from the body rates, specific force rotated to NED plus gravity, position by the mean
    velocity; the biases are subtracted first and stay."""
    from scipy.spatial.transform import Rotation

    ekf = NavigationEkf()
    ekf.initialise([0.8, 0.05, -9.7], [0.24, -0.03, 0.39], [1.0, 2.0, -3.0], [0.3, -0.2, 0.1])
    ekf.kf.x[9:] = [1e-3, -2e-3, 5e-4, 0.01, -0.02, 0.005]
    x0 = ekf.kf.x.copy()
    gyro, accel, dt = np.array([0.02, -0.01, 0.03]), np.array([0.7, 0.1, -9.6]), 0.01
    ekf.predict(gyro, accel, dt)

    roll, pitch, _ = x0[:3]
    w = gyro - x0[9:12]
    euler_rates = np.array([[1, math.sin(roll) * math.tan(pitch), math.cos(roll) * math.tan(pitch)],
                            [0, math.cos(roll), -math.sin(roll)],
                            [0, math.sin(roll) / math.cos(pitch), math.cos(roll) / math.cos(pitch)]
                            ]) @ w
    body_to_ned = Rotation.from_euler("ZYX", x0[2::-1])  # yaw, pitch, roll intrinsic
    accel_ned = body_to_ned.apply(accel - x0[12:15]) + [0.0, 0.0, ekf.params.gravity_m_s2]
    np.testing.assert_allclose(ekf.kf.x[:3], x0[:3] + euler_rates * dt, atol=1e-14)
    np.testing.assert_allclose(ekf.kf.x[3:6], x0[3:6] + accel_ned * dt, atol=1e-12)
    np.testing.assert_allclose(ekf.kf.x[6:9], x0[6:9] + (x0[3:6] + 0.5 * accel_ned * dt) * dt,
                               atol=1e-12)
    np.testing.assert_array_equal(ekf.kf.x[9:], x0[9:])
