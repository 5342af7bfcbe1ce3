"""All sensors behind one call: truth + step index + Generator + state -> frame + state.

Draw order at a step is fixed (the registry's order: IMU, magnetometer, barometer, GPS, each
only when due), so the same seed and the same truths give bitwise the same frames.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .imu import MODEL_GRAVITY_M_S2
from .registry import MODELS, SampleContext, SensorParams, initial_states
from .schedule import DEFAULT_PHYSICS_RATE_HZ, SensorSchedule


@dataclass(frozen=True)
class SensorState:
    """Each sensor's own state (the IMU's biases; None for stateless ones) and its latest
    reading (sample and hold; absent before the first sample), so a HIL_SENSOR sender can fill
    the fields not updated at this step."""

    states: Mapping[str, Any]
    last: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SensorFrame:
    """What sampled at physics step k: readings by sensor name (None for one not due).
    `frame.imu`, `frame.gps`, ... read them by name."""

    k: int
    t_s: float
    fields_updated: int  # HIL_SENSOR bitmask of the readings present
    readings: Mapping[str, Any]

    def __getattr__(self, name: str):
        readings = self.__dict__.get("readings", {})
        if name in readings:
            return readings[name]
        raise AttributeError(name)


@dataclass(frozen=True)
class SensorSuite:
    """The registered sensor models on one schedule. Holds no mutable state."""

    params: SensorParams = field(default_factory=SensorParams)
    physics_rate_hz: int = DEFAULT_PHYSICS_RATE_HZ
    gravity_m_s2: float = MODEL_GRAVITY_M_S2
    require_even_spacing: bool = False
    schedule: SensorSchedule = field(init=False, repr=False, compare=False)
    _contexts: tuple = field(init=False, repr=False, compare=False)  # by gps_outage

    def __post_init__(self) -> None:
        object.__setattr__(self, "schedule", SensorSchedule(
            self.params, self.physics_rate_hz, self.require_even_spacing))
        object.__setattr__(self, "_contexts", (SampleContext(self.gravity_m_s2, False),
                                               SampleContext(self.gravity_m_s2, True)))

    def initial_state(self, rng: np.random.Generator | None = None) -> SensorState:
        """Turn-on states (the IMU's biases) drawn from rng (zero without one), no readings."""
        return SensorState(initial_states(self.params, rng))

    def step(self, truth, k: int, rng: np.random.Generator, state: SensorState, *,
             gps_outage: bool = False) -> tuple[SensorFrame, SensorState]:
        """The readings due at physics step k (truth after that step) and the new state."""
        due, fields_updated = self.schedule.due_with_bits(k)
        context = self._contexts[bool(gps_outage)]
        readings, states, last = {}, dict(state.states), dict(state.last)
        for model, is_due in zip(MODELS, due):
            reading = None
            if is_due:
                reading, states[model.name] = model.sample(truth, self.params,
                                                           states[model.name], rng, context)
                last[model.name] = reading
            readings[model.name] = reading
        frame = SensorFrame(k, float(truth.t_s), fields_updated, readings)
        return frame, SensorState(states, last)


def hil_sensor_values(frame: SensorFrame, state: SensorState) -> dict[str, float]:
    """HIL_SENSOR's fields for a frame: the fresh readings, the held ones for the rest."""
    values: dict[str, float] = {}
    for model in MODELS:
        if model.hil_values is None:
            continue
        reading = frame.readings.get(model.name) or state.last.get(model.name)
        if reading is not None:
            values.update(model.hil_values(reading))
    return values
