"""All four sensors behind one call: truth + step index + Generator + state -> frame + state.

Draw order at a step is fixed (IMU, magnetometer, barometer, GPS, each only when due), so the
same seed and the same truths give bitwise the same frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .barometer import BaroReading, baro_sample
from .gps import GpsReading, gps_sample
from .imu import STANDARD_GRAVITY_M_S2, ImuReading, ImuState, imu_initial_state, imu_sample
from .magnetometer import MagReading, mag_sample
from .params import SensorParams
from .schedule import DEFAULT_PHYSICS_RATE_HZ, SensorSchedule, fields_updated_bits


@dataclass(frozen=True)
class SensorState:
    """IMU bias state and the latest reading of each sensor (sample and hold; None before the
    first sample), so a HIL_SENSOR sender can fill the fields not updated at this step."""

    imu: ImuState
    last_imu: ImuReading | None = None
    last_magnetometer: MagReading | None = None
    last_barometer: BaroReading | None = None
    last_gps: GpsReading | None = None


@dataclass(frozen=True)
class SensorFrame:
    """What sampled at physics step k (None for a sensor that was not due)."""

    k: int
    t_s: float
    fields_updated: int  # HIL_SENSOR bitmask of the readings present
    imu: ImuReading | None
    magnetometer: MagReading | None
    barometer: BaroReading | None
    gps: GpsReading | None


@dataclass(frozen=True)
class SensorSuite:
    """The four sensor models on one schedule. Holds no mutable state."""

    params: SensorParams = field(default_factory=SensorParams)
    physics_rate_hz: int = DEFAULT_PHYSICS_RATE_HZ
    gravity_m_s2: float = STANDARD_GRAVITY_M_S2
    require_even_spacing: bool = False
    schedule: SensorSchedule = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "schedule", SensorSchedule(
            self.params, self.physics_rate_hz, self.require_even_spacing))

    def initial_state(self, rng: np.random.Generator | None = None) -> SensorState:
        """Turn-on IMU biases drawn from rng (zero without one), no readings yet."""
        return SensorState(imu_initial_state(self.params.imu, rng))

    def step(self, truth, k: int, rng: np.random.Generator, state: SensorState, *,
             gps_outage: bool = False) -> tuple[SensorFrame, SensorState]:
        """The readings due at physics step k (truth after that step) and the new state."""
        due = self.schedule.due(k)
        p = self.params
        imu = mag = baro = gps = None
        imu_state = state.imu
        if due.imu:
            imu, imu_state = imu_sample(truth, p.imu, state.imu, rng,
                                        gravity_m_s2=self.gravity_m_s2)
        if due.magnetometer:
            mag = mag_sample(truth, p.magnetometer, rng)
        if due.barometer:
            baro = baro_sample(truth, p.barometer, rng, p.gps.home_alt_m)
        if due.gps:
            gps = gps_sample(truth, p.gps, rng, outage=gps_outage)
        frame = SensorFrame(k, float(truth.t_s), fields_updated_bits(due), imu, mag, baro, gps)
        new_state = SensorState(imu_state, _latest(imu, state.last_imu),
                                _latest(mag, state.last_magnetometer),
                                _latest(baro, state.last_barometer), _latest(gps, state.last_gps))
        return frame, new_state


def _latest(new, old):
    return old if new is None else new
