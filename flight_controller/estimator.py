"""Attitude estimator: an extended Kalman filter (filterpy) on the IMU and magnetometer.

State (MAVLink convention, the flight controller's world): roll, pitch, yaw (rad; NED -> FRD
z-y-x Euler angles) and the gyro bias (FRD, rad/s).
- Predict, every IMU sample: Euler-angle kinematics driven by the bias-corrected gyro. Process
  noise from the gyro's angle random walk and bias random walk (continuous densities x dt).
- Accelerometer update: the specific force of an unaccelerated body, g (sin th, -sin ph cos th,
  -cos ph cos th). A tethered autogyro is not unaccelerated: blade passage shakes it at 4/rev and
  the tether and gusts accelerate it. So the measurement noise is the sensor's plus an
  `accel_dynamic_sigma` for that motion, inflated further by how far |f| is from g (a sample
  taken while accelerating hard says little about gravity's direction).
- Magnetometer update: the earth field (NED, gauss) rotated into FRD.
Innovation, its covariance and the state covariance are exposed for logging and consistency
checks (NEES).

Known limit (measured, see tests/test_estimator.py): this is an attitude-and-heading filter.
It treats the accelerometer as a gravity sensor, and that is wrong for a tethered vehicle in
motion. When the vehicle swings slowly on its tether, the horizontal acceleration a reads as a
tilt of a / g. With the controller fed the truth the vehicle barely moves, and the estimate holds
to 0.04-0.11 deg RMS. With the controller fed this estimate, the estimate lags and biases the
slow swinging mode (about 1 deg RMS), and it does so even with noise-free sensors. The fix is a
full INS filter: the accelerometer as the input driving velocity and position, and GPS velocity
and position as the measurements, so the vehicle's acceleration is estimated rather than
mistaken for tilt.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

ROLL, PITCH, YAW = 0, 1, 2
BIAS = slice(3, 6)


@dataclass(frozen=True)
class EstimatorParams:
    """Noise model of the filter (defaults match the SITL's BMI088/AK09916-class sensors)."""

    gyro_noise_density_rad_s_rthz: float = 2.4e-4
    gyro_bias_random_walk_rad_s_rts: float = 2.0e-5
    accel_noise_density_m_s2_rthz: float = 1.6e-3
    accel_dynamic_sigma_m_s2: float = 0.08  # unmodelled vehicle acceleration, per sample
    accel_inflation: float = 10.0  # extra sigma per m/s^2 of | |f| - g |
    mag_sigma_gauss: float = 0.01
    imu_rate_hz: float = 250.0
    initial_attitude_sigma_rad: float = math.radians(2.0)
    initial_bias_sigma_rad_s: float = 3e-3
    gravity_m_s2: float = 9.81
    earth_field_ned_gauss: tuple[float, float, float] = (0.245, -0.030, 0.394)


def _rotation_frd_from_ned(roll, pitch, yaw) -> np.ndarray:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cp * cy, cp * sy, -sp],
                     [sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, sr * cp],
                     [cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp]])


def _euler_rates(roll, pitch, omega) -> np.ndarray:
    p, q, r = omega
    cr, sr = math.cos(roll), math.sin(roll)
    tp, cp = math.tan(pitch), math.cos(pitch)
    return np.array([p + (sr * q + cr * r) * tp, cr * q - sr * r, (sr * q + cr * r) / cp])


def _numeric_jacobian(fun, x, columns, h=1e-6) -> np.ndarray:
    base = fun(x)
    jac = np.zeros((base.size, x.size))
    for j in columns:
        dx = np.zeros(x.size)
        dx[j] = h
        jac[:, j] = (fun(x + dx) - fun(x - dx)) / (2 * h)
    return jac


class AttitudeEkf:
    def __init__(self, params: EstimatorParams = EstimatorParams()):
        self.params = params
        self.kf = ExtendedKalmanFilter(dim_x=6, dim_z=3)
        self.initialised = False
        self.last_innovation = np.zeros(3)
        self.last_innovation_cov = np.eye(3)

    # --- set-up ---------------------------------------------------------------------------
    def initialise(self, accel_frd, mag_frd) -> None:
        """Tilt from the accelerometer, heading from the magnetometer, zero bias."""
        ax, ay, az = accel_frd
        roll = math.atan2(-ay, -az)
        pitch = math.atan2(ax, math.hypot(ay, az))
        rot = _rotation_frd_from_ned(roll, pitch, 0.0)
        m_level = rot.T @ np.asarray(mag_frd, dtype=float)  # field in a yaw-only frame
        field = np.asarray(self.params.earth_field_ned_gauss)
        yaw = math.atan2(field[1], field[0]) - math.atan2(m_level[1], m_level[0])
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        p = self.params
        self.kf.x = np.array([roll, pitch, yaw, 0.0, 0.0, 0.0])
        self.kf.P = np.diag([p.initial_attitude_sigma_rad ** 2] * 3
                            + [p.initial_bias_sigma_rad_s ** 2] * 3)
        self.initialised = True

    # --- the filter ---------------------------------------------------------------------------
    def predict(self, gyro_frd, dt: float) -> None:
        gyro = np.asarray(gyro_frd, dtype=float)

        def propagate(x):
            rates = _euler_rates(x[ROLL], x[PITCH], gyro - x[BIAS])
            return np.concatenate([x[:3] + rates * dt, x[BIAS]])

        x = self.kf.x
        jac = _numeric_jacobian(propagate, x, range(6))
        self.kf.x = propagate(x)
        self.kf.x[YAW] = math.atan2(math.sin(self.kf.x[YAW]), math.cos(self.kf.x[YAW]))
        p = self.params
        q = np.diag([p.gyro_noise_density_rad_s_rthz ** 2 * dt] * 3
                    + [p.gyro_bias_random_walk_rad_s_rts ** 2 * dt] * 3)
        self.kf.P = jac @ self.kf.P @ jac.T + q

    def update_accel(self, accel_frd) -> None:
        p = self.params
        f = np.asarray(accel_frd, dtype=float)
        sensor = p.accel_noise_density_m_s2_rthz * math.sqrt(p.imu_rate_hz)
        sigma = math.hypot(sensor, p.accel_dynamic_sigma_m_s2) + \
            p.accel_inflation * abs(np.linalg.norm(f) - p.gravity_m_s2)

        def expected(x):
            return _rotation_frd_from_ned(x[ROLL], x[PITCH], x[YAW]) @ \
                np.array([0.0, 0.0, -p.gravity_m_s2])

        self._update(f, expected, range(2), sigma)

    def update_mag(self, mag_frd) -> None:
        field = np.asarray(self.params.earth_field_ned_gauss)

        def expected(x):
            return _rotation_frd_from_ned(x[ROLL], x[PITCH], x[YAW]) @ field

        self._update(np.asarray(mag_frd, dtype=float), expected, range(3),
                     self.params.mag_sigma_gauss)

    def _update(self, z, expected, columns, sigma) -> None:
        x = self.kf.x.copy()
        jac = _numeric_jacobian(expected, x, columns)
        r = np.eye(3) * sigma ** 2
        self.kf.update(z, lambda _x: jac, expected, R=r)
        self.kf.x[YAW] = math.atan2(math.sin(self.kf.x[YAW]), math.cos(self.kf.x[YAW]))
        self.last_innovation = np.asarray(self.kf.y, dtype=float).copy()
        self.last_innovation_cov = np.asarray(self.kf.S, dtype=float).copy()

    # --- what the controller and the logs read ----------------------------------------------
    @property
    def euler(self) -> np.ndarray:
        """(roll, pitch, yaw), rad."""
        return self.kf.x[:3].copy()

    @property
    def gyro_bias(self) -> np.ndarray:
        return self.kf.x[BIAS].copy()

    @property
    def covariance(self) -> np.ndarray:
        return self.kf.P.copy()
