"""Which sensors sample at physics step k, and HIL_SENSOR's fields_updated bitmask
(the bits themselves are defined once, in mavlink_io.sensors).

A sensor at rate r (Hz) under a physics rate R (Hz, r <= R, both whole) samples at step k when
(k r) mod R < r, i.e. at the first step at or after each ideal sample time n / r. That gives
exactly r samples per second (starting at k = 0) with less than one physics step (1/R s) of
timing jitter; when r divides R the spacing is exactly R / r steps. 100 Hz at 250 Hz alternates
2 and 3 steps (mean 2.5). `require_even_spacing=True` refuses any rate that does not divide R.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, field

from mavlink_io.sensors import BY_NAME, SENSOR_NAMES

from .params import ParameterError

DEFAULT_PHYSICS_RATE_HZ = 250

#: Which sensors sample at one physics step: one bool per sensor, by name (imu, magnetometer,
#: barometer, gps).
DueSensors = namedtuple("DueSensors", SENSOR_NAMES)


def _divisors(n: int) -> list[int]:
    return [d for d in range(1, n + 1) if n % d == 0]


@dataclass(frozen=True)
class SensorSchedule:
    """Sample pattern of the sensors at an integer physics rate (Hz). params: SensorParams."""

    params: object
    physics_rate_hz: int = DEFAULT_PHYSICS_RATE_HZ
    require_even_spacing: bool = False
    _pattern: tuple = field(init=False, repr=False, compare=False)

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
        # (k r) mod R depends on k mod R only: one second of steps is the whole pattern
        rates = tuple(self.rates_hz.values())
        pattern = []
        for k in range(r_phys):
            due = DueSensors(*((k * rate) % r_phys < rate for rate in rates))
            pattern.append((due, fields_updated_bits(due)))
        object.__setattr__(self, "_pattern", tuple(pattern))

    @property
    def rates_hz(self) -> dict[str, int]:
        return {name: getattr(self.params, name).rate_hz for name in SENSOR_NAMES}

    def due_with_bits(self, k: int) -> tuple[DueSensors, int]:
        """due(k) and fields_updated(k) in one lookup."""
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ValueError(f"step index k = {k!r} must be a whole number >= 0")
        return self._pattern[k % self.physics_rate_hz]

    def due(self, k: int) -> DueSensors:
        """Which sensors sample at physics step k (time k / physics_rate_hz s)."""
        return self.due_with_bits(k)[0]

    def fields_updated(self, k: int) -> int:
        """HIL_SENSOR.fields_updated at step k: 0x3F IMU, | 0x1C0 mag, | 0x1E00 baro."""
        return self.due_with_bits(k)[1]


def fields_updated_bits(due: DueSensors) -> int:
    """HIL_SENSOR.fields_updated for a set of due sensors (GPS is not in HIL_SENSOR)."""
    bits = 0
    for name, is_due in zip(SENSOR_NAMES, due):
        if is_due:
            bits |= BY_NAME[name].bits
    return bits
