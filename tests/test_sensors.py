"""Sensor models: signs and frames, noise statistics, ISA, geodesy, schedule, determinism."""

from __future__ import annotations

import math
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from mavlink_io.conventions import euler_from_model
from sitl.model.kinematics import frame_rotation
from sitl.sensors import (
    BARO_BITS,
    IMU_BITS,
    MAG_BITS,
    BarometerParams,
    GpsParams,
    ImuParams,
    ImuState,
    MagnetometerParams,
    MagReading,
    ParameterError,
    SensorParams,
    SensorSchedule,
    SensorSuite,
    baro_sample,
    body_rate_frd,
    describe_sensor_params,
    gps_sample,
    imu_initial_state,
    imu_sample,
    isa_pressure_pa,
    isa_temperature_k,
    mag_sample,
    ned_to_frd,
    pressure_altitude,
    sensor_params_from_dict,
    specific_force_frd,
)
from sitl.truth import Truth

G = 9.81
EARTH_RADIUS_M = 6378137.0
QUIET_IMU = ImuParams(accel_noise_density_m_s2_per_rt_hz=0.0,
                      gyro_noise_density_rad_s_per_rt_hz=0.0,
                      accel_bias_random_walk_m_s2_per_rt_s=0.0,
                      gyro_bias_random_walk_rad_s_per_rt_s=0.0, accel_turn_on_bias_sigma_m_s2=0.0,
                      gyro_turn_on_bias_sigma_rad_s=0.0)
WHITE_IMU = replace(ImuParams(), accel_bias_random_walk_m_s2_per_rt_s=0.0,
                    gyro_bias_random_walk_rad_s_per_rt_s=0.0, accel_turn_on_bias_sigma_m_s2=0.0,
                    gyro_turn_on_bias_sigma_rad_s=0.0)
ZERO_STATE = ImuState(np.zeros(3), np.zeros(3))


def make_truth(t=0.0, position=(0, 0, 0), velocity=(0, 0, 0), acceleration=(0, 0, 0),
               attitude=(0.0, 0.0, 0.0), omega=(0, 0, 0)) -> Truth:
    """A real Truth with the kinematic fields set (state and outputs are dummies)."""
    return Truth(float(t), np.zeros(52), np.array(position, float), np.array(velocity, float),
                 np.array(acceleration, float), np.array(frame_rotation(*attitude)),
                 np.array(omega, float), np.array(attitude, float), np.zeros(40), np.zeros(3),
                 np.zeros(4))


def imu_series(truth, params, n, seed=1):
    rng, state = np.random.default_rng(seed), ZERO_STATE
    accel, gyro = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        reading, state = imu_sample(truth, params, state, rng)
        accel[i], gyro[i] = reading.accel_frd_m_s2, reading.gyro_frd_rad_s
    return accel, gyro


# --- IMU -----------------------------------------------------------------------------------------

def test_accelerometer_level_at_rest_reads_minus_g_down():
    reading, _ = imu_sample(make_truth(), QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    np.testing.assert_allclose(reading.accel_frd_m_s2, [0.0, 0.0, -G], atol=1e-12)
    accel, _ = imu_series(make_truth(), WHITE_IMU, 4000)
    sigma = WHITE_IMU.accel_noise_density_m_s2_per_rt_hz * math.sqrt(WHITE_IMU.rate_hz)
    assert np.all(np.abs(accel.mean(axis=0) - [0.0, 0.0, -G]) < 4 * sigma / math.sqrt(4000))


@pytest.mark.parametrize("beta_deg", [10.0, -25.0, 60.0])
def test_accelerometer_pitched_reads_rotated_gravity(beta_deg):
    beta = math.radians(beta_deg)
    truth = make_truth(attitude=(0.0, beta, 0.0))
    reading, _ = imu_sample(truth, QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    _, pitch, _ = euler_from_model(0.0, beta, 0.0)
    assert pitch == beta  # nose up for beta > 0
    # nose up: gravity's reaction tips toward the nose (+forward), less of it along -down
    np.testing.assert_allclose(reading.accel_frd_m_s2,
                               [G * math.sin(beta), 0.0, -G * math.cos(beta)], atol=1e-12)


@pytest.mark.parametrize("attitude", [(0.3, 0.0, 0.0), (0.2, -0.4, 1.1), (-0.5, 0.7, -2.5)])
def test_accelerometer_matches_aerospace_euler_formula(attitude):
    """f_frd = (g sin(theta), -g sin(phi) cos(theta), -g cos(phi) cos(theta)) at rest."""
    reading, _ = imu_sample(make_truth(attitude=attitude), QUIET_IMU, ZERO_STATE,
                            np.random.default_rng(0))
    roll, pitch, _ = euler_from_model(*attitude)
    expected = G * np.array([math.sin(pitch), -math.sin(roll) * math.cos(pitch),
                             -math.cos(roll) * math.cos(pitch)])
    np.testing.assert_allclose(reading.accel_frd_m_s2, expected, atol=1e-12)


def test_accelerometer_reads_zero_in_free_fall_and_sees_acceleration():
    for attitude in [(0.0, 0.0, 0.0), (0.3, -0.6, 2.0)]:
        truth = make_truth(acceleration=(0.0, 0.0, -G), attitude=attitude)
        reading, _ = imu_sample(truth, QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
        np.testing.assert_allclose(reading.accel_frd_m_s2, 0.0, atol=1e-12)
    # level, accelerating upwind (north = -X) at 2 m/s^2: +2 forward
    truth = make_truth(acceleration=(-2.0, 0.0, 0.0))
    reading, _ = imu_sample(truth, QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    np.testing.assert_allclose(reading.accel_frd_m_s2, [2.0, 0.0, -G], atol=1e-12)


def test_gyro_mean_is_the_body_rate_in_frd():
    omega = (0.1, -0.2, 0.3)  # x2, y2, z2
    truth = make_truth(attitude=(0.1, 0.2, 0.3), omega=omega)
    reading, _ = imu_sample(truth, QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    np.testing.assert_allclose(reading.gyro_frd_rad_s, [-0.1, -0.2, -0.3], atol=1e-15)
    _, gyro = imu_series(truth, WHITE_IMU, 4000)
    sigma = WHITE_IMU.gyro_noise_density_rad_s_per_rt_hz * math.sqrt(WHITE_IMU.rate_hz)
    assert np.all(np.abs(gyro.mean(axis=0) - [-0.1, -0.2, -0.3]) < 4 * sigma / math.sqrt(4000))


def test_imu_white_noise_std_is_density_times_root_rate():
    n = 20000
    accel, gyro = imu_series(make_truth(omega=(0.05, 0.0, -0.02)), WHITE_IMU, n, seed=7)
    root_rate = math.sqrt(WHITE_IMU.rate_hz)
    cases = [(accel, [0, 0, -G], WHITE_IMU.accel_noise_density_m_s2_per_rt_hz),
             (gyro, [-0.05, 0, 0.02], WHITE_IMU.gyro_noise_density_rad_s_per_rt_hz)]
    for data, mean, density in cases:
        sigma = density * root_rate
        np.testing.assert_allclose(data.std(axis=0, ddof=1), sigma, rtol=0.03)
        assert np.all(np.abs(data.mean(axis=0) - mean) < 4 * sigma / math.sqrt(n))
    # the axes are independent draws
    assert abs(np.corrcoef(accel[:, 0], accel[:, 1])[0, 1]) < 0.03


def test_bias_random_walk_variance_grows_linearly_with_steps():
    params = replace(QUIET_IMU, accel_bias_random_walk_m_s2_per_rt_s=3e-3,
                     gyro_bias_random_walk_rad_s_per_rt_s=2e-4)
    dt = 1.0 / params.rate_hz
    step_sigma = np.r_[np.full(3, 3e-3), np.full(3, 2e-4)] * math.sqrt(dt)
    runs, checkpoints = 500, (10, 40)
    biases = {n: np.empty((runs, 6)) for n in checkpoints}
    truth = make_truth()
    for j, seed in enumerate(np.random.SeedSequence(99).spawn(runs)):
        rng, state = np.random.default_rng(seed), ZERO_STATE
        for n in range(1, checkpoints[-1] + 1):
            reading, state = imu_sample(truth, params, state, rng)
            if n in biases:
                biases[n][j] = np.r_[state.accel_bias_frd_m_s2, state.gyro_bias_frd_rad_s]
        # without white noise the reading carries exactly the returned bias
        np.testing.assert_allclose(reading.accel_frd_m_s2 - [0, 0, -G],
                                   state.accel_bias_frd_m_s2, atol=1e-12)
    for n in checkpoints:
        normalised = biases[n] / step_sigma  # 6 independent axes pooled: 3000 values
        assert np.var(normalised) / n == pytest.approx(1.0, rel=0.12)
    # accel and gyro walks are independent
    end = biases[checkpoints[-1]] / step_sigma
    assert abs(np.corrcoef(end[:, :3].ravel(), end[:, 3:].ravel())[0, 1]) < 0.1
    # the step scales with sqrt(dt): 10 steps of 20 ms
    dt = 0.02
    ends = []
    for seed in np.random.SeedSequence(7).spawn(runs):
        rng, state = np.random.default_rng(seed), ZERO_STATE
        for _ in range(10):
            _, state = imu_sample(truth, params, state, rng, dt_s=dt)
        ends.append(np.r_[state.accel_bias_frd_m_s2 / 3e-3, state.gyro_bias_frd_rad_s / 2e-4])
    assert np.var(ends) / (10 * dt) == pytest.approx(1.0, rel=0.12)


def test_turn_on_bias_is_drawn_once_with_its_sigma():
    params = ImuParams()
    draws = np.array([np.r_[s.accel_bias_frd_m_s2, s.gyro_bias_frd_rad_s] for s in
                      (imu_initial_state(params, np.random.default_rng(i)) for i in range(3000))])
    np.testing.assert_allclose(draws[:, :3].std(), params.accel_turn_on_bias_sigma_m_s2, rtol=0.05)
    np.testing.assert_allclose(draws[:, 3:].std(), params.gyro_turn_on_bias_sigma_rad_s, rtol=0.05)
    assert abs(np.corrcoef(draws[:, :3].ravel(), draws[:, 3:].ravel())[0, 1]) < 0.05
    zero = imu_initial_state(params)
    assert not zero.accel_bias_frd_m_s2.any() and not zero.gyro_bias_frd_rad_s.any()


def test_imu_clips_at_full_scale_and_readings_are_immutable():
    truth = make_truth(acceleration=(0.0, 0.0, 30 * G), omega=(0.0, 0.0, 50.0))
    reading, state = imu_sample(truth, QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    assert reading.accel_frd_m_s2[2] == -QUIET_IMU.accel_range_m_s2
    assert reading.gyro_frd_rad_s[2] == -QUIET_IMU.gyro_range_rad_s
    with pytest.raises(ValueError):
        reading.accel_frd_m_s2[0] = 1.0
    with pytest.raises(FrozenInstanceError):
        state.accel_bias_frd_m_s2 = np.zeros(3)


def _imu_reference(truth, params, state, rng, dt, g=G):
    """imu_sample's formulas in NumPy, as they were before the compiled kernel."""
    z = rng.standard_normal(12)
    root_dt = math.sqrt(dt)
    accel_bias = (state.accel_bias_frd_m_s2
                  + params.accel_bias_random_walk_m_s2_per_rt_s * root_dt * z[6:9])
    gyro_bias = (state.gyro_bias_frd_rad_s
                 + params.gyro_bias_random_walk_rad_s_per_rt_s * root_dt * z[9:12])
    accel = (specific_force_frd(truth, g) + accel_bias
             + params.accel_noise_density_m_s2_per_rt_hz / root_dt * z[0:3])
    gyro = (body_rate_frd(truth) + gyro_bias
            + params.gyro_noise_density_rad_s_per_rt_hz / root_dt * z[3:6])
    return (np.clip(accel, -params.accel_range_m_s2, params.accel_range_m_s2),
            np.clip(gyro, -params.gyro_range_rad_s, params.gyro_range_rad_s), accel_bias,
            gyro_bias)


def test_compiled_imu_agrees_with_the_numpy_formulas_draw_for_draw():
    """Random attitudes, accelerations (some past full scale), rates and strong errors: the
    compiled sample equals the NumPy formulas to rounding, and leaves the Generator where
    twelve draws of the NumPy version leave it."""
    params = replace(ImuParams(), accel_bias_random_walk_m_s2_per_rt_s=0.05,
                     gyro_bias_random_walk_rad_s_per_rt_s=0.01, accel_range_m_s2=60.0)
    cases = np.random.default_rng(11)
    compiled_rng, reference_rng = np.random.default_rng(5), np.random.default_rng(5)
    state = reference = imu_initial_state(params, np.random.default_rng(2))
    clipped = 0
    for i in range(500):
        dt = float(cases.uniform(0.001, 0.05))
        truth = make_truth(acceleration=cases.normal(0.0, 30.0, 3),
                           attitude=cases.uniform(-1.5, 1.5, 3), omega=cases.normal(0.0, 3.0, 3))
        reading, state = imu_sample(truth, params, state, compiled_rng, dt_s=dt)
        accel, gyro, accel_bias, gyro_bias = _imu_reference(truth, params, reference,
                                                            reference_rng, dt)
        reference = ImuState(accel_bias, gyro_bias)
        clipped += int(np.any(np.abs(accel) == params.accel_range_m_s2))
        for ours, theirs in ((reading.accel_frd_m_s2, accel), (reading.gyro_frd_rad_s, gyro),
                             (state.accel_bias_frd_m_s2, accel_bias),
                             (state.gyro_bias_frd_rad_s, gyro_bias)):
            np.testing.assert_allclose(ours, theirs, rtol=1e-13, atol=1e-13, err_msg=str(i))
    assert clipped > 20  # full scale was exercised
    assert compiled_rng.standard_normal() == reference_rng.standard_normal()


# --- magnetometer --------------------------------------------------------------------------------

QUIET_MAG = MagnetometerParams(noise_sigma_gauss=0.0)


def test_magnetometer_level_north_reads_the_earth_field():
    reading = mag_sample(make_truth(), QUIET_MAG, np.random.default_rng(0))
    assert euler_from_model(0.0, 0.0, 0.0) == (0.0, 0.0, 0.0)  # nose north
    np.testing.assert_allclose(reading.field_frd_gauss, QUIET_MAG.earth_field_ned_gauss, atol=1e-15)


def test_magnetometer_yawed_east_sees_north_on_its_left():
    truth = make_truth(attitude=(0.0, 0.0, -math.pi / 2))  # yaw = -chi = +90 deg: nose east
    assert euler_from_model(0.0, 0.0, -math.pi / 2)[2] == pytest.approx(math.pi / 2)
    n, e, d = QUIET_MAG.earth_field_ned_gauss
    reading = mag_sample(truth, QUIET_MAG, np.random.default_rng(0))
    np.testing.assert_allclose(reading.field_frd_gauss, [e, -n, d], atol=1e-15)


def test_magnetometer_rotation_keeps_magnitude_and_noise_std():
    truth = make_truth(attitude=(0.4, -0.3, 2.2))
    clean = mag_sample(truth, QUIET_MAG, np.random.default_rng(0)).field_frd_gauss
    assert np.linalg.norm(clean) == pytest.approx(np.linalg.norm(QUIET_MAG.earth_field_ned_gauss))
    params, rng = MagnetometerParams(), np.random.default_rng(3)
    samples = np.array([mag_sample(truth, params, rng).field_frd_gauss for _ in range(20000)])
    np.testing.assert_allclose(samples.std(axis=0, ddof=1), params.noise_sigma_gauss, rtol=0.03)
    bound = 4 * params.noise_sigma_gauss / math.sqrt(20000)
    assert np.all(np.abs(samples.mean(axis=0) - clean) < bound)


def test_compiled_magnetometer_agrees_with_ned_to_frd_draw_for_draw():
    """Random attitudes and a strong noise: the compiled sample is ned_to_frd's field plus sigma
    times the three draws (bit for bit), and leaves the Generator where three draws leave it."""
    params = MagnetometerParams(noise_sigma_gauss=0.2)
    cases = np.random.default_rng(12)
    compiled_rng, reference_rng = np.random.default_rng(6), np.random.default_rng(6)
    for i in range(300):
        truth = make_truth(attitude=cases.uniform(-3.0, 3.0, 3))
        reading = mag_sample(truth, params, compiled_rng)
        expected = (ned_to_frd(truth.c_f, params.earth_field_ned_gauss)
                    + params.noise_sigma_gauss * reference_rng.standard_normal(3))
        np.testing.assert_array_equal(reading.field_frd_gauss, expected, err_msg=str(i))
    assert compiled_rng.standard_normal() == reference_rng.standard_normal()


def test_readings_share_the_kernels_frozen_output_and_copy_anything_writable():
    """A sample hands out read-only views of its kernel's one output (no copies); a reading
    built from an array someone can still write is a frozen copy."""
    reading, state = imu_sample(make_truth(), QUIET_IMU, ZERO_STATE, np.random.default_rng(0))
    assert reading.accel_frd_m_s2.base is reading.gyro_frd_rad_s.base is not None
    assert state.accel_bias_frd_m_s2.base is reading.accel_frd_m_s2.base
    with pytest.raises(ValueError):
        reading.accel_frd_m_s2.base[0] = 1.0
    writable = np.zeros(6)
    view = writable[:3]
    view.flags.writeable = False  # read-only itself, yet writable through its owner
    held = MagReading(0.0, view)
    writable[0] = 5.0
    assert held.field_frd_gauss[0] == 0.0 and not held.field_frd_gauss.flags.writeable


# --- barometer -----------------------------------------------------------------------------------

def test_isa_pressure_temperature_and_inverse():
    assert isa_pressure_pa(0.0) == 101325.0
    assert isa_pressure_pa(1000.0) == pytest.approx(89874.6, abs=1.0)
    assert isa_temperature_k(1000.0) == pytest.approx(281.65)
    for alt in [-400.0, 0.0, 30.0, 1030.0, 5000.0, 10999.0]:
        assert pressure_altitude(isa_pressure_pa(alt)) == pytest.approx(alt, abs=1e-6)
    with pytest.raises(ValueError, match="11000"):
        isa_pressure_pa(12000.0)


def test_barometer_reads_home_plus_height_with_its_noise():
    truth = make_truth(position=(-300.0, 40.0, 970.0))  # home 30 m AMSL -> 1000 m AMSL
    quiet = BarometerParams(noise_sigma_pa=0.0)
    reading = baro_sample(truth, quiet, np.random.default_rng(0), home_alt_m=30.0)
    assert reading.pressure_pa == pytest.approx(89874.6, abs=1.0)
    assert reading.abs_pressure_hpa == pytest.approx(898.746, abs=0.01)
    assert reading.pressure_altitude_m == pytest.approx(1000.0, abs=1e-6)
    assert reading.temperature_degc == pytest.approx(8.5)
    assert reading.diff_pressure_pa == 0.0
    params, rng = BarometerParams(), np.random.default_rng(5)
    p = np.array([baro_sample(truth, params, rng, 30.0).pressure_pa for _ in range(20000)])
    assert p.std(ddof=1) == pytest.approx(params.noise_sigma_pa, rel=0.03)
    assert abs(p.mean() - reading.pressure_pa) < 4 * params.noise_sigma_pa / math.sqrt(20000)


# --- GPS -----------------------------------------------------------------------------------------

QUIET_GPS = GpsParams(horizontal_sigma_m=0.0, vertical_sigma_m=0.0, velocity_sigma_m_s=0.0)


def test_gps_at_the_anchor_reads_home():
    fix = gps_sample(make_truth(), QUIET_GPS, np.random.default_rng(0))
    assert (fix.lat_deg, fix.lon_deg, fix.alt_m) == (28.6024, -81.2001, 30.0)
    assert fix.fix_type == 3 and fix.satellites_visible == 12 and fix.has_fix
    assert (fix.eph_cm, fix.epv_cm) == (0, 0)
    assert (GpsParams().horizontal_sigma_m, GpsParams().vertical_sigma_m) == (1.0, 2.0)
    default = gps_sample(make_truth(), GpsParams(), np.random.default_rng(0))
    assert (default.eph_cm, default.epv_cm) == (100, 200)


def test_gps_north_east_up_offsets():
    # 1000 m north (X = -1000), 500 m east (Y = +500), 100 m up
    fix = gps_sample(make_truth(position=(-1000.0, 500.0, 100.0)), QUIET_GPS,
                     np.random.default_rng(0))
    # ~0.008993 deg (mean earth radius); conventions.geodetic_from_ned uses the WGS-84 equatorial
    # radius 6378137 m (as ArduPilot's location offsets do), which gives 0.0089832 deg
    assert fix.lat_deg - 28.6024 == pytest.approx(0.008993, rel=2e-3)
    assert fix.lat_deg - 28.6024 == pytest.approx(math.degrees(1000.0 / EARTH_RADIUS_M), rel=1e-9)
    expected_dlon = math.degrees(500.0 / (EARTH_RADIUS_M * math.cos(math.radians(28.6024))))
    assert fix.lon_deg + 81.2001 == pytest.approx(expected_dlon, rel=1e-9)
    assert fix.alt_m == pytest.approx(130.0)


@pytest.mark.parametrize("velocity, speed, course", [((-3.0, 0.0, 0.0), 3.0, 0.0),
                                                     ((0.0, 4.0, -1.0), 4.0, 90.0),
                                                     ((3.0, 0.0, 0.0), 3.0, 180.0),
                                                     ((0.0, -2.0, 0.0), 2.0, 270.0)])
def test_gps_velocity_ground_speed_and_course(velocity, speed, course):
    fix = gps_sample(make_truth(velocity=velocity), QUIET_GPS, np.random.default_rng(0))
    np.testing.assert_allclose(fix.vel_ned_m_s, [-velocity[0], velocity[1], -velocity[2]])
    assert fix.ground_speed_m_s == pytest.approx(speed)
    assert fix.course_deg == pytest.approx(course) and 0.0 <= fix.course_deg < 360.0


def test_gps_noise_std_matches_sigmas():
    params, rng, n = GpsParams(), np.random.default_rng(11), 20000
    truth = make_truth(position=(-200.0, 50.0, 400.0), velocity=(1.0, 2.0, 0.5))
    fixes = [gps_sample(truth, params, rng) for _ in range(n)]
    lat0 = math.radians(params.home_lat_deg)
    north = np.radians([f.lat_deg for f in fixes]) * EARTH_RADIUS_M
    east = np.radians([f.lon_deg for f in fixes]) * EARTH_RADIUS_M * math.cos(lat0)
    alt = np.array([f.alt_m for f in fixes])
    vel = np.array([f.vel_ned_m_s for f in fixes])
    assert north.std(ddof=1) == pytest.approx(params.horizontal_sigma_m, rel=0.03)
    assert east.std(ddof=1) == pytest.approx(params.horizontal_sigma_m, rel=0.03)
    assert alt.std(ddof=1) == pytest.approx(params.vertical_sigma_m, rel=0.03)
    assert abs(alt.mean() - 430.0) < 4 * params.vertical_sigma_m / math.sqrt(n)
    np.testing.assert_allclose(vel.std(axis=0, ddof=1), params.velocity_sigma_m_s, rtol=0.03)
    assert np.all(np.abs(vel.mean(axis=0) - [-1.0, 2.0, -0.5])
                  < 4 * params.velocity_sigma_m_s / math.sqrt(n))


def test_gps_outage_reports_no_fix_and_keeps_the_random_stream():
    truth = make_truth(position=(-10.0, 0.0, 50.0))
    rng_a, rng_b = np.random.default_rng(4), np.random.default_rng(4)
    lost = gps_sample(truth, GpsParams(), rng_a, outage=True)
    assert lost.fix_type == 0 and lost.satellites_visible == 0 and not lost.has_fix
    assert lost.lat_deg is None and lost.lon_deg is None and lost.alt_m is None
    assert lost.vel_ned_m_s is None and (lost.eph_cm, lost.epv_cm) == (65535, 65535)
    gps_sample(truth, GpsParams(), rng_b)
    assert rng_a.standard_normal() == rng_b.standard_normal()


# --- schedule ------------------------------------------------------------------------------------

def test_schedule_counts_and_bitmasks_over_one_second():
    schedule = SensorSchedule(SensorParams(), physics_rate_hz=250)
    due = np.array([schedule.due(k) for k in range(250)])
    assert due.sum(axis=0).tolist() == [250, 100, 50, 10]
    assert IMU_BITS == 0x3F and MAG_BITS == 0x1C0 and BARO_BITS == 0x1E00
    assert schedule.fields_updated(0) == 0x3F | 0x1C0 | 0x1E00 == 0x1FFF
    assert schedule.fields_updated(1) == 0x3F
    masks = [schedule.fields_updated(k) for k in range(250)]
    assert sum(m & MAG_BITS == MAG_BITS for m in masks) == 100
    assert sum(m & BARO_BITS == BARO_BITS for m in masks) == 50
    assert all(m & IMU_BITS == IMU_BITS for m in masks)
    # evenly spaced when the rate divides 250 Hz; 100 Hz alternates 3 and 2 steps (mean 2.5)
    assert np.flatnonzero(due[:, 2]).tolist() == list(range(0, 250, 5))
    assert np.flatnonzero(due[:, 3]).tolist() == list(range(0, 250, 25))
    mag_steps = np.flatnonzero(due[:, 1])
    assert set(np.diff(mag_steps).tolist()) == {2, 3}
    lag_s = mag_steps / 250 - np.arange(100) / 100  # sample time minus ideal sample time
    assert np.all((lag_s > -1e-12) & (lag_s < 1 / 250))
    # the pattern repeats every second
    assert [schedule.due(k + 250) for k in range(250)] == [schedule.due(k) for k in range(250)]


def test_schedule_refuses_rates_it_cannot_honour():
    with pytest.raises(ParameterError, match=r"\[magnetometer\] rate_hz = 100 Hz does not divide "
                                             r"the physics rate 250 Hz .*2\.5 steps"):
        SensorSchedule(SensorParams(), 250, require_even_spacing=True)
    even = sensor_params_from_dict({"magnetometer": {"rate_hz": 125}})
    assert sum(SensorSchedule(even, 250, require_even_spacing=True).due(k).magnetometer
               for k in range(250)) == 125
    with pytest.raises(ParameterError, match=r"\[magnetometer\] rate_hz = 100 Hz exceeds the "
                                             r"physics rate 40 Hz; allowed range \[1, 40\] Hz"):
        SensorSchedule(replace(SensorParams(), imu=ImuParams(rate_hz=40)), 40)
    with pytest.raises(ParameterError, match="physics_rate_hz"):
        SensorSchedule(SensorParams(), 250.0)
    with pytest.raises(ValueError, match="step index"):
        SensorSchedule(SensorParams()).due(-1)


# --- suite and determinism -----------------------------------------------------------------------

def flight(n):
    """A synthetic sequence of truths: climbing, turning, vibrating."""
    for k in range(n):
        t = k / 250
        yield k, make_truth(t=t, position=(-5 * t, 2 * t, 100 + t), velocity=(-5.0, 2.0, 1.0),
                            acceleration=(0.0, 0.3 * math.sin(40 * t), 0.0),
                            attitude=(0.05 * math.sin(t), 0.1, 0.2 * t), omega=(0.01, 0.0, 0.2))


def run_suite(seed, n=250, suite=None):
    suite = suite or SensorSuite()
    rng = np.random.default_rng(seed)
    state = suite.initial_state(rng)
    frames = []
    for k, truth in flight(n):
        frame, state = suite.step(truth, k, rng, state)
        frames.append(frame)
    return frames, state


def flatten(frames):
    values = []
    for f in frames:
        values += [f.k, f.t_s, f.fields_updated]
        if f.imu:
            values += [*f.imu.accel_frd_m_s2, *f.imu.gyro_frd_rad_s]
        if f.magnetometer:
            values += [*f.magnetometer.field_frd_gauss]
        if f.barometer:
            values += [f.barometer.pressure_pa, f.barometer.temperature_degc]
        if f.gps:
            values += [f.gps.lat_deg, f.gps.lon_deg, f.gps.alt_m, *f.gps.vel_ned_m_s]
    return np.array(values)


def test_suite_frames_follow_the_schedule_and_hold_last_values():
    frames, state = run_suite(seed=1)
    assert sum(f.imu is not None for f in frames) == 250
    assert sum(f.magnetometer is not None for f in frames) == 100
    assert sum(f.barometer is not None for f in frames) == 50
    assert sum(f.gps is not None for f in frames) == 10
    for f in frames:
        assert f.fields_updated == ((IMU_BITS if f.imu else 0) | (MAG_BITS if f.magnetometer else 0)
                                    | (BARO_BITS if f.barometer else 0))
    assert state.last["imu"] is frames[-1].imu
    assert state.last["gps"] is [f.gps for f in frames if f.gps][-1]
    assert frames[0].barometer.pressure_altitude_m == pytest.approx(130.0, abs=1.0)


def test_same_seed_gives_bitwise_identical_frames_and_different_seeds_differ():
    a, state_a = run_suite(seed=42)
    b, state_b = run_suite(seed=42)
    c, _ = run_suite(seed=43)
    assert np.array_equal(flatten(a), flatten(b))
    assert np.array_equal(state_a.states["imu"].accel_bias_frd_m_s2,
                          state_b.states["imu"].accel_bias_frd_m_s2)
    assert not np.array_equal(flatten(a), flatten(c))


def test_suite_gps_outage_changes_only_the_gps():
    suite = SensorSuite()
    rng_a, rng_b = np.random.default_rng(8), np.random.default_rng(8)
    state_a, state_b = suite.initial_state(rng_a), suite.initial_state(rng_b)
    for k, truth in flight(60):
        fa, state_a = suite.step(truth, k, rng_a, state_a)
        fb, state_b = suite.step(truth, k, rng_b, state_b, gps_outage=True)
        assert np.array_equal(fa.imu.accel_frd_m_s2, fb.imu.accel_frd_m_s2)
        if fb.gps:
            assert fa.gps.fix_type == 3 and fb.gps.fix_type == 0


# --- parameters ----------------------------------------------------------------------------------

def test_defaults_name_their_part_class():
    p = SensorParams()
    rates = (p.imu.rate_hz, p.magnetometer.rate_hz, p.barometer.rate_hz, p.gps.rate_hz)
    assert rates == (250, 100, 50, 10)
    assert p.imu.gyro_noise_density_rad_s_per_rt_hz == pytest.approx(math.radians(0.014), rel=0.03)
    assert (p.gps.home_lat_deg, p.gps.home_lon_deg, p.gps.home_alt_m) == (28.6024, -81.2001, 30.0)
    rows = describe_sensor_params()
    assert len(rows) == 27
    for row in rows:
        assert row["unit"] and row["doc"], row["name"]
        assert any(key in row["source"] for key in ("-class", "ISA", "WMM", "UCF")), row["name"]
        assert row["min"] <= row["default"] <= row["max"], row["name"]
    for cls in (ImuParams, MagnetometerParams, BarometerParams, GpsParams):
        assert "class" in cls.__doc__


def test_sensor_params_from_dict_validates():
    p = sensor_params_from_dict({"gps": {"horizontal_sigma_m": 2, "rate_hz": 5},
                                 "barometer": {"noise_sigma_pa": 3.0}})
    assert p.gps.horizontal_sigma_m == 2.0 and isinstance(p.gps.horizontal_sigma_m, float)
    assert p.gps.rate_hz == 5 and p.barometer.noise_sigma_pa == 3.0
    assert p.imu == ImuParams() and p.gps.vertical_sigma_m == 2.0
    with pytest.raises(ParameterError, match=r"\[gps\] unknown key\(s\) 'hdop'.*allowed: rate_hz"):
        sensor_params_from_dict({"gps": {"hdop": 1.0}})
    with pytest.raises(ParameterError, match=r"unknown sensor section\(s\) \[lidar\]"):
        sensor_params_from_dict({"lidar": {}})
    with pytest.raises(ParameterError, match=r"\[imu\] rate_hz = 250\.5: expected a whole number"):
        sensor_params_from_dict({"imu": {"rate_hz": 250.5}})
    with pytest.raises(ParameterError, match=r"\[gps\] home_lat_deg = 95 deg is out of range "
                                             r"\[-89, 89\]"):
        sensor_params_from_dict({"gps": {"home_lat_deg": 95}})
    with pytest.raises(ParameterError,
                       match=r"\[barometer\] noise_sigma_pa = -1\.0 Pa is out of range"):
        BarometerParams(noise_sigma_pa=-1.0)
    with pytest.raises(ParameterError, match="expected a number"):
        sensor_params_from_dict({"magnetometer": {"noise_sigma_gauss": "small"}})
    with pytest.raises(FrozenInstanceError):
        p.gps.rate_hz = 1
