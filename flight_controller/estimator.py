"""State estimator: an extended Kalman filter (filterpy) that is an inertial navigator.

A tethered autogyro is never unaccelerated: it swings slowly on its tether and the blades shake
it at 4/rev, so an accelerometer is not a gravity sensor here (a horizontal acceleration a reads
as a tilt of a / g). An attitude-and-heading filter that assumed otherwise was measured to lag and
bias the slow swinging mode by about 1 deg when the controller flew on it, even with perfect
sensors. So the accelerometer drives the velocity instead, and GPS, barometer and magnetometer
are the measurements:

State (MAVLink frames): roll, pitch, yaw (rad, NED -> FRD z-y-x Euler angles), velocity NED
(m/s), position NED from the home (m), gyro bias and accelerometer bias FRD: 15 states.
- Predict, at 100 Hz (PX4 EKF2's scheme): the IMU samples in between (250 Hz) are accumulated
  into a delta angle and a delta velocity (`accumulate_imu`), and `propagate` predicts once
  over their interval with their means: attitude by the bias-corrected gyro; v_dot =
  R^T (f - b_a) + (0, 0, g); p_dot = v. Process noise from the sensors' densities (angle and
  velocity random walks) and the two bias random walks. The covariance needs no more: the
  slowest error mode is seconds, and the flight controller reads the estimate at 100 Hz.
- Updates: GPS position and velocity (10 Hz), barometric altitude (50 Hz), magnetometer (100 Hz:
  the earth field rotated into FRD). A tilt error makes gravity leak into the horizontal
  velocity, which the GPS velocity sees: that is what makes roll and pitch observable.
The horizontal accelerometer bias cannot be told apart from a tilt in steady flight (the floor
of the attitude error is bias / g; see sitl/sensors/params.py); it is a state anyway, held near
its prior, so that the covariance owns up to that floor and the filter stays consistent.
Innovations, their covariance and the state covariance are exposed for logging and NEES.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

ATTITUDE = slice(0, 3)
VELOCITY = slice(3, 6)
POSITION = slice(6, 9)
BIAS = slice(9, 12)
ACCEL_BIAS = slice(12, 15)
N_STATES = 15


@dataclass(frozen=True)
class EstimatorParams:
    """Noise model of the filter (defaults match the SITL's default sensor classes)."""

    gyro_noise_density_rad_s_rthz: float = 2.4e-4
    gyro_bias_random_walk_rad_s_rts: float = 2.0e-5
    accel_bias_random_walk_m_s2_rts: float = 4.0e-5
    initial_accel_bias_sigma_m_s2: float = 0.004
    accel_noise_density_m_s2_rthz: float = 1.6e-3
    accel_vibration_m_s2_rthz: float = 3e-3  # rotor vibration the accelerometer also feels
    mag_sigma_gauss: float = 0.003
    gps_horizontal_sigma_m: float = 1.0
    gps_vertical_sigma_m: float = 2.0
    gps_velocity_sigma_m_s: float = 0.05
    baro_sigma_m: float = 0.15
    initial_attitude_sigma_rad: float = math.radians(2.0)
    initial_velocity_sigma_m_s: float = 0.5
    initial_position_sigma_m: float = 3.0
    initial_bias_sigma_rad_s: float = 3e-3
    settled_attitude_sigma_rad: float = math.radians(0.1)  # below this on all three: settled
    gravity_m_s2: float = 9.81
    earth_field_ned_gauss: tuple[float, float, float] = (0.245, -0.030, 0.394)


def rotation_frd_from_ned(roll, pitch, yaw) -> np.ndarray:
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([[cp * cy, cp * sy, -sp],
                     [sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, sr * cp],
                     [cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp]])


def _euler_rate_matrix(roll, pitch) -> np.ndarray:
    """T with (roll, pitch, yaw)_dot = T omega_FRD."""
    cr, sr = math.cos(roll), math.sin(roll)
    tp, cp = math.tan(pitch), math.cos(pitch)
    return np.array([[1.0, sr * tp, cr * tp], [0.0, cr, -sr], [0.0, sr / cp, cr / cp]])


def _euler_rate_jacobian(roll, pitch, omega) -> np.ndarray:
    """d(T omega)/d(roll, pitch), (3, 2)."""
    _, q, r = omega
    cr, sr = math.cos(roll), math.sin(roll)
    tp, cp, sp = math.tan(pitch), math.cos(pitch), math.sin(pitch)
    s = sr * q + cr * r
    u = cr * q - sr * r
    return np.array([[u * tp, s / cp ** 2], [-sr * q - cr * r, 0.0], [u / cp, s * sp / cp ** 2]])


def rotation_derivatives(roll, pitch, yaw) -> np.ndarray:
    """(dR/droll, dR/dpitch, dR/dyaw) as one (3, 3, 3) array, of R = rotation_frd_from_ned =
    Rx(roll) Ry(pitch) Rz(yaw), in closed form (each row of R differentiated)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    r0 = (cp * cy, cp * sy, -sp)
    r1 = (sr * sp * cy - cr * sy, sr * sp * sy + cr * cy, sr * cp)
    r2 = (cr * sp * cy + sr * sy, cr * sp * sy - sr * cy, cr * cp)
    d_roll = ((0.0, 0.0, 0.0), r2, (-r1[0], -r1[1], -r1[2]))
    d_pitch = ((-sp * cy, -sp * sy, -cp), (sr * r0[0], sr * r0[1], sr * r0[2]),
               (cr * r0[0], cr * r0[1], cr * r0[2]))
    d_yaw = ((-r0[1], r0[0], 0.0), (-r1[1], r1[0], 0.0), (-r2[1], r2[0], 0.0))
    return np.array((d_roll, d_pitch, d_yaw))


def _rotated_jacobian(angles, f) -> np.ndarray:
    """d(R(angles)^T f)/d(angles), (3, 3): column k is dR/dangle_k^T f."""
    return (np.asarray(f, dtype=float) @ rotation_derivatives(*angles)).T


def _rotation_jacobian(angles, v) -> np.ndarray:
    """d(R(angles) v)/d(angles), (3, 3): column k is dR/dangle_k v."""
    return (rotation_derivatives(*angles) @ np.asarray(v, dtype=float)).T


def _wrap(angle: float) -> float:
    return math.atan2(math.sin(angle), math.cos(angle))


def _selection(rows: int, columns) -> np.ndarray:
    """H of a measurement that reads states `columns` directly."""
    jac = np.zeros((rows, N_STATES))
    for i, j in enumerate(columns):
        jac[i, j] = 1.0
    return jac


class NavigationEkf:
    def __init__(self, params: EstimatorParams = EstimatorParams()):
        self.params = params
        self.kf = ExtendedKalmanFilter(dim_x=N_STATES, dim_z=3)
        self.initialised = False
        self.rates_frd = np.zeros(3)  # body rates: the last gyro sample minus the bias estimate
        self._delta_angle = [0.0, 0.0, 0.0]  # IMU sums since the last propagate (rad, m/s)
        self._delta_velocity = [0.0, 0.0, 0.0]
        self._delta_t = 0.0
        p = params
        accel_density_sq = p.accel_noise_density_m_s2_rthz ** 2 + p.accel_vibration_m_s2_rthz ** 2
        self._noise_rates = (  # Q = diag(a dt + b dt^3): angle, velocity, position, biases
            np.array([p.gyro_noise_density_rad_s_rthz ** 2] * 3 + [accel_density_sq] * 3
                     + [0.0] * 3 + [p.gyro_bias_random_walk_rad_s_rts ** 2] * 3
                     + [p.accel_bias_random_walk_m_s2_rts ** 2] * 3),
            np.array([0.0] * 6 + [accel_density_sq / 3.0] * 3 + [0.0] * 6))
        self._identity3 = np.eye(3)
        self._earth_field = np.asarray(p.earth_field_ned_gauss, dtype=float)
        self.last_innovation: dict[str, np.ndarray] = {}
        self.last_innovation_cov: dict[str, np.ndarray] = {}

    # --- set-up ---------------------------------------------------------------------------
    def initialise(self, accel_frd, mag_frd, position_ned, velocity_ned=(0.0, 0.0, 0.0)) -> None:
        """Tilt from the accelerometer, heading from the magnetometer, position from GPS."""
        ax, ay, az = accel_frd
        roll = math.atan2(-ay, -az)
        pitch = math.atan2(ax, math.hypot(ay, az))
        level = rotation_frd_from_ned(roll, pitch, 0.0).T @ np.asarray(mag_frd, dtype=float)
        field = np.asarray(self.params.earth_field_ned_gauss)
        yaw = _wrap(math.atan2(field[1], field[0]) - math.atan2(level[1], level[0]))
        p = self.params
        self.kf.x = np.concatenate([[roll, pitch, yaw], velocity_ned, position_ned, np.zeros(6)])
        self.kf.P = np.diag([p.initial_attitude_sigma_rad ** 2] * 3
                            + [p.initial_velocity_sigma_m_s ** 2] * 3
                            + [p.initial_position_sigma_m ** 2] * 3
                            + [p.initial_bias_sigma_rad_s ** 2] * 3
                            + [p.initial_accel_bias_sigma_m_s2 ** 2] * 3)
        self.initialised = True

    # --- the filter ---------------------------------------------------------------------------
    def accumulate_imu(self, gyro_frd, accel_frd, dt: float) -> None:
        """One IMU sample covering the dt before it, summed for the next propagate()."""
        gx, gy, gz = gyro_frd
        ax, ay, az = accel_frd
        da, dv = self._delta_angle, self._delta_velocity
        da[0] += gx * dt
        da[1] += gy * dt
        da[2] += gz * dt
        dv[0] += ax * dt
        dv[1] += ay * dt
        dv[2] += az * dt
        self._delta_t += dt
        bias = self.kf.x[BIAS]
        self.rates_frd = np.array([gx - bias[0], gy - bias[1], gz - bias[2]])

    @property
    def pending_s(self) -> float:
        """Seconds of IMU data accumulated and not yet propagated."""
        return self._delta_t

    def propagate(self) -> None:
        """Predicts over the accumulated IMU interval with its mean rate and specific force."""
        t = self._delta_t
        if t <= 0.0:
            return
        gyro = [a / t for a in self._delta_angle]
        accel = [v / t for v in self._delta_velocity]
        self._delta_angle, self._delta_velocity, self._delta_t = [0.0] * 3, [0.0] * 3, 0.0
        rates = self.rates_frd  # the latest sample's, not the interval's mean
        self.predict(gyro, accel, t)
        self.rates_frd = rates

    def predict(self, gyro_frd, accel_frd, dt: float) -> None:
        """Strapdown propagation over dt with a rate and a specific force, and the covariance
        through the analytic Jacobian F: P <- F P F^T + Q. (Written for few NumPy calls: on
        3-vectors each call costs more than its arithmetic, and this runs 100 times a second.)"""
        x = self.kf.x
        roll, pitch, yaw = x[ATTITUDE].tolist()
        w = np.asarray(gyro_frd, dtype=float) - x[BIAS]
        self.rates_frd = w
        f = np.asarray(accel_frd, dtype=float) - x[ACCEL_BIAS]
        rates_matrix = _euler_rate_matrix(roll, pitch)
        rot_t = rotation_frd_from_ned(roll, pitch, yaw).T
        accel_ned = rot_t @ f
        accel_ned[2] += self.params.gravity_m_s2
        d_accel = _rotated_jacobian((roll, pitch, yaw), f)  # d(R^T f)/d(roll, pitch, yaw)
        jac = np.eye(N_STATES)
        jac[ATTITUDE, 0:2] += _euler_rate_jacobian(roll, pitch, w) * dt
        jac[ATTITUDE, BIAS] = rates_matrix * -dt
        jac[VELOCITY, ATTITUDE] = d_accel * dt
        jac[VELOCITY, ACCEL_BIAS] = rot_t * -dt
        jac[POSITION, VELOCITY] = self._identity3 * dt
        jac[POSITION, ATTITUDE] = d_accel * (0.5 * dt * dt)
        jac[POSITION, ACCEL_BIAS] = rot_t * (-0.5 * dt * dt)
        new = x.copy()
        new[ATTITUDE] += rates_matrix @ w * dt
        new[2] = _wrap(new[2])
        new[POSITION] += (x[VELOCITY] + accel_ned * (0.5 * dt)) * dt
        new[VELOCITY] += accel_ned * dt
        self.kf.x = new
        self.kf.P = jac @ self.kf.P @ jac.T + self._process_noise(dt)

    def _process_noise(self, dt: float) -> np.ndarray:
        per_s, per_s3 = self._noise_rates
        return np.diag(per_s * dt + per_s3 * dt ** 3)

    # Each measurement is a part (name, z, h(x), H, sigmas); update() fuses any set of them
    # in one filterpy update (independent noises: the same as one after the other, at a
    # fraction of the cost; the flight controller fuses a tick's news together).
    def gps_parts(self, position_ned, velocity_ned) -> list[tuple]:
        p = self.params
        return [("gps_position", np.asarray(position_ned, dtype=float), lambda x: x[POSITION],
                 _selection(3, range(6, 9)),
                 [p.gps_horizontal_sigma_m, p.gps_horizontal_sigma_m, p.gps_vertical_sigma_m]),
                ("gps_velocity", np.asarray(velocity_ned, dtype=float), lambda x: x[VELOCITY],
                 _selection(3, range(3, 6)), [p.gps_velocity_sigma_m_s] * 3)]

    def baro_parts(self, height_above_home_m: float) -> list[tuple]:
        return [("baro", np.array([-height_above_home_m]), lambda x: x[8:9],
                 _selection(1, [8]), [self.params.baro_sigma_m])]

    def mag_parts(self, mag_frd) -> list[tuple]:
        field = self._earth_field
        jac = np.zeros((3, N_STATES))
        jac[:, ATTITUDE] = _rotation_jacobian(self.kf.x[ATTITUDE].tolist(), field)
        return [("mag", np.asarray(mag_frd, dtype=float),
                 lambda x: rotation_frd_from_ned(*x[ATTITUDE].tolist()) @ field, jac,
                 [self.params.mag_sigma_gauss] * 3)]

    def update_gps(self, position_ned, velocity_ned) -> None:
        self.update(self.gps_parts(position_ned, velocity_ned))

    def update_baro(self, height_above_home_m: float) -> None:
        self.update(self.baro_parts(height_above_home_m))

    def update_mag(self, mag_frd) -> None:
        self.update(self.mag_parts(mag_frd))

    def update(self, parts: list[tuple]) -> None:
        """One filterpy EKF update with the parts' measurements stacked."""
        if not parts:
            return
        if len(parts) == 1:  # the magnetometer alone, at most ticks: nothing to stack
            _, z, expected, jac, sigmas = parts[0]
        else:
            z = np.concatenate([part[1] for part in parts])
            jac = np.vstack([part[3] for part in parts])
            sigmas = [s for part in parts for s in part[4]]

            def expected(x):
                return np.concatenate([part[2](x) for part in parts])

        self.kf.update(z, lambda _x: jac, expected, R=np.diag(np.square(sigmas)))
        self.kf.x[2] = _wrap(self.kf.x[2])
        y, cov = self.kf.y, self.kf.S
        start = 0
        for name, z_part, *_ in parts:
            end = start + len(z_part)
            self.last_innovation[name] = y[start:end].copy()
            self.last_innovation_cov[name] = cov[start:end, start:end].copy()
            start = end

    # --- what the controller and the logs read ----------------------------------------------
    @property
    def euler(self) -> np.ndarray:
        """(roll, pitch, yaw), rad."""
        return self.kf.x[ATTITUDE].copy()

    @property
    def velocity_ned(self) -> np.ndarray:
        return self.kf.x[VELOCITY].copy()

    @property
    def position_ned(self) -> np.ndarray:
        return self.kf.x[POSITION].copy()

    @property
    def gyro_bias(self) -> np.ndarray:
        return self.kf.x[BIAS].copy()

    @property
    def accel_bias(self) -> np.ndarray:
        return self.kf.x[ACCEL_BIAS].copy()

    @property
    def attitude_sigma_rad(self) -> np.ndarray:
        return np.sqrt(np.diag(self.kf.P)[:3])

    @property
    def settled(self) -> bool:
        """The attitude is known well enough to control on (every 1-sigma below the setting)."""
        return self.initialised and bool(np.all(self.attitude_sigma_rad
                                                < self.params.settled_attitude_sigma_rad))

    @property
    def covariance(self) -> np.ndarray:
        return self.kf.P.copy()
