"""Which sensors sample at physics step k, and HIL_SENSOR's fields_updated bitmask.

A sensor at rate r (Hz) under a physics rate R (Hz, r <= R, both whole) samples at step k when
(k r) mod R < r, i.e. at the first step at or after each ideal sample time n / r. That gives
exactly r samples per second (starting at k = 0) with less than one physics step (1/R s) of
timing jitter; when r divides R the spacing is exactly R / r steps. 100 Hz at 250 Hz alternates
2 and 3 steps (mean 2.5). `require_even_spacing=True` refuses any rate that does not divide R.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from .params import ParameterError, SensorParams

# MAVLink HIL_SENSOR.fields_updated bits (HIL_SENSOR_UPDATED_FLAGS)
ACCEL_BITS = 0x007  # bits 0-2: xacc, yacc, zacc
GYRO_BITS = 0x038  # bits 3-5: xgyro, ygyro, zgyro
MAG_BITS = 0x1C0  # bits 6-8: xmag, ymag, zmag
ABS_PRESSURE_BIT = 1 << 9
DIFF_PRESSURE_BIT = 1 << 10
PRESSURE_ALT_BIT = 1 << 11
TEMPERATURE_BIT = 1 << 12
IMU_BITS = ACCEL_BITS | GYRO_BITS  # 0x3F
BARO_BITS = ABS_PRESSURE_BIT | DIFF_PRESSURE_BIT | PRESSURE_ALT_BIT | TEMPERATURE_BIT  # 0x1E00

DEFAULT_PHYSICS_RATE_HZ = 250


class DueSensors(NamedTuple):
    """Which sensors sample at one physics step."""

    imu: bool
    magnetometer: bool
    barometer: bool
    gps: bool


def _divisors(n: int) -> list[int]:
    return [d for d in range(1, n + 1) if n % d == 0]


@dataclass(frozen=True)
class SensorSchedule:
    """Sample pattern of the four sensors at an integer physics rate (Hz)."""

    params: SensorParams
    physics_rate_hz: int = DEFAULT_PHYSICS_RATE_HZ
    require_even_spacing: bool = False

    def __post_init__(self) -> None:
        r_phys = self.physics_rate_hz
        if isinstance(r_phys, bool) or not isinstance(r_phys, int) or r_phys < 1:
            raise ParameterError(f"physics_rate_hz = {r_phys!r}: expected a whole number of "
                                 f"Hz >= 1")
        for section, rate in self.rates_hz.items():
            where = f"[{section}] rate_hz = {rate} Hz"
            if rate > r_phys:
                raise ParameterError(f"{where} exceeds the physics rate {r_phys} Hz; "
                                     f"allowed range [1, {r_phys}] Hz")
            if self.require_even_spacing and r_phys % rate:
                raise ParameterError(
                    f"{where} does not divide the physics rate {r_phys} Hz (samples would be "
                    f"{r_phys / rate:g} steps apart); use one of "
                    f"{', '.join(map(str, _divisors(r_phys)))} Hz")

    @property
    def rates_hz(self) -> dict[str, int]:
        p = self.params
        return {"imu": p.imu.rate_hz, "magnetometer": p.magnetometer.rate_hz,
                "barometer": p.barometer.rate_hz, "gps": p.gps.rate_hz}

    def _due(self, rate_hz: int, k: int) -> bool:
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"step index k = {k!r} must be a whole number >= 0")
        return (k * rate_hz) % self.physics_rate_hz < rate_hz

    def due(self, k: int) -> DueSensors:
        """Which sensors sample at physics step k (time k / physics_rate_hz s)."""
        r = self.rates_hz
        return DueSensors(self._due(r["imu"], k), self._due(r["magnetometer"], k),
                          self._due(r["barometer"], k), self._due(r["gps"], k))

    def fields_updated(self, k: int) -> int:
        """HIL_SENSOR.fields_updated at step k: 0x3F IMU, | 0x1C0 mag, | 0x1E00 baro."""
        return fields_updated_bits(self.due(k))


def fields_updated_bits(due: DueSensors) -> int:
    """HIL_SENSOR.fields_updated for a set of due sensors (GPS is not in HIL_SENSOR)."""
    return ((IMU_BITS if due.imu else 0) | (MAG_BITS if due.magnetometer else 0)
            | (BARO_BITS if due.barometer else 0))
