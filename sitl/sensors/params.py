"""Sensor parameters: frozen dataclasses with typical-part defaults, validated on construction.

Every field carries its unit, its allowed range, the part class its default comes from and a
one-line description in `field(metadata=...)`, like `sitl.model.params`. Noise is given the way
datasheets give it (noise density for the IMU, a per-sample standard deviation otherwise); the
models in this package turn densities into per-sample values with the sample rate.

Default part classes (typical datasheet values, not a specific unit's calibration):
  IMU           Bosch BMI088-class: accel noise 160 ug/sqrt(Hz) = 1.6e-3 m/s^2/sqrt(Hz),
                gyro noise 0.014 deg/s/sqrt(Hz) = 2.4e-4 rad/s/sqrt(Hz), +-24 g, +-2000 deg/s.
  Magnetometer  AKM AK09916-class: 0.15 uT/LSB, noise ~0.3 uT = 0.003 gauss per sample, 100 Hz.
  Barometer     TE MS5611-class: 0.012 mbar resolution at OSR 4096, noise ~1.5 Pa (~0.12 m), 50 Hz.
  GPS           u-blox NEO-M8N-class: 10 Hz, 2.5 m CEP (sigma ~1 m per horizontal axis),
                vertical sigma ~2 m, velocity 0.05 m/s, 3D fix, 12 satellites.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from sitl.model.params import ParameterError, check_value
from sitl.model.params import parameter as _param

__all__ = ["ParameterError", "ImuParams", "MagnetometerParams", "BarometerParams", "GpsParams"]

BMI088 = "Bosch BMI088-class IMU"
AK09916 = "AKM AK09916-class magnetometer"
WMM_UCF = "WMM, approximate, at UCF Orlando FL"
MS5611 = "TE MS5611-class barometer"
ISA = "ISA (ICAO standard atmosphere)"
M8N = "u-blox NEO-M8N-class GPS"
UCF = "UCF, Orlando FL (the paper's lab)"


def _validate(obj: Any, section: str) -> None:
    """Checks every field of a section dataclass against its metadata; normalises int/float."""
    for f in fields(obj):
        kind = int if isinstance(f.default, int) else float
        object.__setattr__(obj, f.name, check_value(section, f.name, getattr(obj, f.name),
                                                     f.metadata, kind))


@dataclass(frozen=True)
class ImuParams:
    """Accelerometer + gyroscope, Bosch BMI088-class (BMI088 datasheet typical values).

    White noise: per-sample sigma = noise_density * sqrt(rate_hz). Bias: a turn-on value drawn
    once (sigma_turn_on, the residual after the usual boot/level calibration; the raw part is
    +-20 mg and +-1 deg/s) plus a random walk with per-sample step sigma = random_walk * sqrt(dt).
    Random-walk values are typical Allan-variance results for this class (the datasheet gives
    none). Set any sigma to 0 to switch that error off.

    The accelerometer's defaults are those of a unit levelled at the launch pad: no estimator
    can tell a horizontal accelerometer bias from a tilt in steady flight (even with GPS), so
    bias / g is the floor of the attitude error (0.004 m/s^2 -> 0.02 deg).
    """

    rate_hz: int = _param(250, "Hz", 1, 8000, BMI088, "sample rate (also the default physics rate)")
    accel_noise_density_m_s2_per_rt_hz: float = _param(
        1.6e-3, "m/s^2/sqrt(Hz)", 0.0, 1.0, BMI088, "accelerometer white noise (160 ug/sqrt(Hz))")
    gyro_noise_density_rad_s_per_rt_hz: float = _param(
        2.4e-4, "rad/s/sqrt(Hz)", 0.0, 1.0, BMI088, "gyro white noise (0.014 deg/s/sqrt(Hz))")
    accel_bias_random_walk_m_s2_per_rt_s: float = _param(
        4.0e-5, "m/s^2/sqrt(s)", 0.0, 1.0, BMI088,
        "accelerometer bias random walk (4 ug/sqrt(s): bias instability class)")
    gyro_bias_random_walk_rad_s_per_rt_s: float = _param(
        2.0e-5, "rad/s/sqrt(s)", 0.0, 1.0, BMI088, "gyro bias random walk")
    accel_turn_on_bias_sigma_m_s2: float = _param(
        0.004, "m/s^2", 0.0, 10.0, BMI088,
        "per-axis accel bias left after the level calibration at launch (~0.4 mg)")
    gyro_turn_on_bias_sigma_rad_s: float = _param(
        1.0e-3, "rad/s", 0.0, 1.0, BMI088,
        "per-axis turn-on gyro bias after calibration (~0.06 deg/s)")
    accel_range_m_s2: float = _param(24 * 9.80665, "m/s^2", 1.0, 2000.0, BMI088,
                                     "accelerometer full scale (+-24 g); readings clip here")
    gyro_range_rad_s: float = _param(math.radians(2000.0), "rad/s", 0.1, 100.0, BMI088,
                                     "gyro full scale (+-2000 deg/s); readings clip here")

    def __post_init__(self) -> None:
        _validate(self, "imu")


@dataclass(frozen=True)
class MagnetometerParams:
    """Three-axis magnetometer, AK09916-class, in gauss (HIL_SENSOR's unit; 1 gauss = 100 uT).

    The earth field is one fixed NED vector for the whole flight area (the tether keeps the
    vehicle within ~1 km of home). Default: approximate WMM values at UCF, Orlando (declination
    about -7 deg, inclination about 58 deg, |B| about 0.47 gauss).
    """

    rate_hz: int = _param(100, "Hz", 1, 8000, AK09916, "sample rate")
    noise_sigma_gauss: float = _param(0.003, "gauss", 0.0, 1.0, AK09916,
                                      "per-axis white noise per sample (~0.3 uT)")
    earth_field_north_gauss: float = _param(0.245, "gauss", -1.0, 1.0, WMM_UCF,
                                            "earth field, north")
    earth_field_east_gauss: float = _param(-0.030, "gauss", -1.0, 1.0, WMM_UCF, "earth field, east")
    earth_field_down_gauss: float = _param(0.394, "gauss", -1.0, 1.0, WMM_UCF, "earth field, down")

    def __post_init__(self) -> None:
        _validate(self, "magnetometer")

    @property
    def earth_field_ned_gauss(self) -> tuple[float, float, float]:
        return (self.earth_field_north_gauss, self.earth_field_east_gauss,
                self.earth_field_down_gauss)


@dataclass(frozen=True)
class BarometerParams:
    """Static-pressure sensor, MS5611-class, over the ISA troposphere (valid below 11 km).

    No pitot tube: the differential pressure is always 0.
    """

    rate_hz: int = _param(50, "Hz", 1, 8000, MS5611, "sample rate")
    noise_sigma_pa: float = _param(1.5, "Pa", 0.0, 1000.0, MS5611,
                                   "white noise per sample (~0.12 m of altitude at sea level)")
    sea_level_pressure_pa: float = _param(101325.0, "Pa", 80000.0, 120000.0, ISA,
                                          "pressure at 0 m AMSL")
    sea_level_temperature_k: float = _param(288.15, "K", 200.0, 350.0, ISA,
                                            "temperature at 0 m AMSL")

    def __post_init__(self) -> None:
        _validate(self, "barometer")


@dataclass(frozen=True)
class GpsParams:
    """GNSS receiver, u-blox NEO-M8N-class: white position and velocity errors.

    horizontal_sigma_m applies to north and east separately; eph/epv are reported as
    100 * sigma (cm). Home (the tether anchor) is the origin of the NED frame.
    """

    rate_hz: int = _param(10, "Hz", 1, 100, M8N, "navigation update rate")
    horizontal_sigma_m: float = _param(1.0, "m", 0.0, 1000.0, M8N,
                                       "per-axis north/east position noise (2.5 m CEP class)")
    vertical_sigma_m: float = _param(2.0, "m", 0.0, 1000.0, M8N, "altitude noise")
    velocity_sigma_m_s: float = _param(0.05, "m/s", 0.0, 100.0, M8N,
                                       "per-axis NED velocity noise")
    home_lat_deg: float = _param(28.6024, "deg", -89.0, 89.0, UCF, "anchor latitude")
    home_lon_deg: float = _param(-81.2001, "deg", -180.0, 180.0, UCF, "anchor longitude")
    home_alt_m: float = _param(30.0, "m AMSL", -500.0, 9000.0, UCF, "anchor altitude")
    fix_type: int = _param(3, "-", 0, 8, M8N, "MAVLink GPS_FIX_TYPE when healthy (3 = 3D fix)")
    satellites_visible: int = _param(12, "-", 0, 255, M8N, "satellites reported when healthy")

    def __post_init__(self) -> None:
        _validate(self, "gps")
