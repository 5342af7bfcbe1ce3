"""Accelerometer and gyroscope: specific force and body rate in forward-right-down axes.

Specific force f = C_f (a - g_vec), g_vec = (0, 0, -g) inertial (Z up): at rest the sensor reads
+g along +z2 ("up"), i.e. (0, 0, -g) in FRD, MAVLink's convention. The gyro reads omega_body
(frame axes) mapped to FRD. Errors: discrete white noise sigma = noise_density / sqrt(dt) per
sample, plus a bias that starts at a turn-on value and random-walks with sigma_step =
random_walk * sqrt(dt). The bias lives in an explicit `ImuState`; nothing is mutated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

from mavlink_io.conventions import FLIP_SIGNS, to_frd

from ._arrays import f64, frozen, frozen_vector
from .params import ImuParams

MODEL_GRAVITY_M_S2 = 9.81  # the model's g (EnvironmentParams default), not standard gravity


@dataclass(frozen=True)
class ImuState:
    """Bias state, FRD sensor axes."""

    accel_bias_frd_m_s2: np.ndarray  # (3,)
    gyro_bias_frd_rad_s: np.ndarray  # (3,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "accel_bias_frd_m_s2", frozen_vector(self.accel_bias_frd_m_s2))
        object.__setattr__(self, "gyro_bias_frd_rad_s", frozen_vector(self.gyro_bias_frd_rad_s))


@dataclass(frozen=True)
class ImuReading:
    """One IMU sample: HIL_SENSOR xacc..zacc (m/s^2) and xgyro..zgyro (rad/s), FRD."""

    t_s: float
    accel_frd_m_s2: np.ndarray  # (3,)
    gyro_frd_rad_s: np.ndarray  # (3,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "accel_frd_m_s2", frozen_vector(self.accel_frd_m_s2))
        object.__setattr__(self, "gyro_frd_rad_s", frozen_vector(self.gyro_frd_rad_s))


def specific_force_frd(truth, gravity_m_s2: float = MODEL_GRAVITY_M_S2) -> np.ndarray:
    """Error-free accelerometer reading (m/s^2, FRD): to_frd(C_f (a - (0, 0, -g)))."""
    a = truth.acceleration_m_s2
    f_inertial = np.array((a[0], a[1], a[2] + gravity_m_s2), dtype=float)
    return to_frd(np.asarray(truth.c_f, dtype=float) @ f_inertial)


def body_rate_frd(truth) -> np.ndarray:
    """Error-free gyro reading (rad/s, FRD): omega_body (x2, y2, z2) mapped to FRD."""
    return to_frd(truth.omega_body_rad_s)


def imu_initial_state(params: ImuParams, rng: np.random.Generator | None = None) -> ImuState:
    """Turn-on biases drawn once (6 standard normals); zero biases without a Generator."""
    if rng is None:
        return ImuState(np.zeros(3), np.zeros(3))
    z = rng.standard_normal(6)
    return ImuState(params.accel_turn_on_bias_sigma_m_s2 * z[:3],
                    params.gyro_turn_on_bias_sigma_rad_s * z[3:])


def imu_sample(truth, params: ImuParams, state: ImuState, rng: np.random.Generator,
               dt_s: float | None = None, gravity_m_s2: float = MODEL_GRAVITY_M_S2,
               ) -> tuple[ImuReading, ImuState]:
    """One sample and the advanced bias state.

    dt_s is the time since the previous sample (default 1 / rate_hz). The bias first takes its
    random-walk step, then the reading uses the new bias, so the returned state is the bias
    inside the returned reading. Always draws 12 standard normals (accel white, gyro white,
    accel walk, gyro walk), whatever the sigmas, so switching one error off leaves the others'
    random streams unchanged. Readings clip at the full-scale ranges.
    """
    dt = 1.0 / params.rate_hz if dt_s is None else float(dt_s)
    if not dt > 0.0:
        raise ValueError(f"dt_s = {dt_s!r} s must be > 0")
    out = frozen(_imu_kernel(
        f64(truth.acceleration_m_s2), f64(truth.c_f), f64(truth.omega_body_rad_s),
        state.accel_bias_frd_m_s2, state.gyro_bias_frd_rad_s, float(gravity_m_s2),
        math.sqrt(dt), *_floats(params), rng.standard_normal(12)))
    return ImuReading(float(truth.t_s), out[0:3], out[3:6]), ImuState(out[6:9], out[9:12])


@njit(cache=True)
def _imu_kernel(a, c_f, omega, accel_bias, gyro_bias, g, root_dt, accel_walk, gyro_walk,
                accel_white, gyro_white, accel_range, gyro_range, z):
    """imu_sample's arithmetic on its 12 draws z, compiled (it runs at every physics step):
    the formulas of specific_force_frd and body_rate_frd, element by element
    (tests/test_sensors.py checks the two agree). The draws stay outside: a Generator passed
    into Numba costs ~20 us to unbox at each call. Returns one array, (accel, gyro, new accel
    bias, new gyro bias) in threes: each array returned costs a boxing."""
    f_frame = c_f @ np.array((a[0], a[1], a[2] + g))
    out = np.empty(12)
    for i in range(3):
        accel_bias_i = accel_bias[i] + accel_walk * root_dt * z[6 + i]
        gyro_bias_i = gyro_bias[i] + gyro_walk * root_dt * z[9 + i]
        value = FLIP_SIGNS[i] * f_frame[i] + accel_bias_i + accel_white / root_dt * z[i]
        out[i] = min(max(value, -accel_range), accel_range)
        value = FLIP_SIGNS[i] * omega[i] + gyro_bias_i + gyro_white / root_dt * z[3 + i]
        out[3 + i] = min(max(value, -gyro_range), gyro_range)
        out[6 + i], out[9 + i] = accel_bias_i, gyro_bias_i
    return out


@lru_cache(maxsize=16)
def _floats(p: ImuParams) -> tuple[float, ...]:
    """The kernel's parameters as floats (a TOML integer would compile a second kernel),
    worked out once per parameter set."""
    return (float(p.accel_bias_random_walk_m_s2_per_rt_s),
            float(p.gyro_bias_random_walk_rad_s_per_rt_s),
            float(p.accel_noise_density_m_s2_per_rt_hz),
            float(p.gyro_noise_density_rad_s_per_rt_hz), float(p.accel_range_m_s2),
            float(p.gyro_range_rad_s))
