"""The sensors the SITL simulates, registered once: their parameters and their models.

`SensorParams` has one section per sensor and `MODELS` one entry per sensor, in draw order
(the order each step draws from the sensor Generator, so it is part of the reproducibility
contract). Names match `mavlink_io.sensors.SENSORS`, which says how each travels on the HIL
link. Adding a sensor: its module (reading, parameters, sample function), a section and an
entry here, and its `SensorSpec` there.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from mavlink_io.sensors import SENSOR_NAMES

from .barometer import baro_sample
from .gps import gps_sample
from .imu import imu_initial_state, imu_sample
from .magnetometer import mag_sample
from .params import BarometerParams, GpsParams, ImuParams, MagnetometerParams, ParameterError


@dataclass(frozen=True)
class SensorParams:
    """Every sensor's parameters, one section each (TOML: [imu], [magnetometer], ...)."""

    imu: ImuParams = field(default_factory=ImuParams)
    magnetometer: MagnetometerParams = field(default_factory=MagnetometerParams)
    barometer: BarometerParams = field(default_factory=BarometerParams)
    gps: GpsParams = field(default_factory=GpsParams)


@dataclass(frozen=True)
class SampleContext:
    """What a sample needs besides the truth, its parameters and its state."""

    gravity_m_s2: float
    gps_outage: bool = False


@dataclass(frozen=True)
class SensorModel:
    """initial_state(params, rng) draws the turn-on state (None: stateless);
    sample(truth, params, state, rng, context) returns (reading, new state);
    hil_values(reading) gives its HIL_SENSOR fields (None: it travels in its own message)."""

    name: str
    sample: Callable
    initial_state: Callable = lambda params, rng: None
    hil_values: Callable | None = None


def _imu(truth, p, state, rng, ctx):
    return imu_sample(truth, p.imu, state, rng, gravity_m_s2=ctx.gravity_m_s2)


def _magnetometer(truth, p, state, rng, ctx):
    return mag_sample(truth, p.magnetometer, rng), None


def _barometer(truth, p, state, rng, ctx):
    return baro_sample(truth, p.barometer, rng, p.gps.home_alt_m), None


def _gps(truth, p, state, rng, ctx):
    return gps_sample(truth, p.gps, rng, outage=ctx.gps_outage), None


def _imu_values(r) -> dict:
    return dict(zip(("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro"),
                    r.accel_frd_m_s2.tolist() + r.gyro_frd_rad_s.tolist()))


def _magnetometer_values(r) -> dict:
    return dict(zip(("xmag", "ymag", "zmag"), np.asarray(r.field_frd_gauss).tolist()))


def _barometer_values(r) -> dict:
    return {"abs_pressure": r.abs_pressure_hpa, "diff_pressure": r.diff_pressure_hpa,
            "pressure_alt": r.pressure_altitude_m, "temperature": r.temperature_degc}


MODELS = (
    SensorModel("imu", _imu, lambda p, rng: imu_initial_state(p.imu, rng), _imu_values),
    SensorModel("magnetometer", _magnetometer, hil_values=_magnetometer_values),
    SensorModel("barometer", _barometer, hil_values=_barometer_values),
    SensorModel("gps", _gps),
)
assert tuple(m.name for m in MODELS) == SENSOR_NAMES, "sensors registered here and in mavlink_io"
assert tuple(f.name for f in fields(SensorParams)) == SENSOR_NAMES, "one section per sensor"

SENSOR_SECTIONS: dict[str, type] = {f.name: f.default_factory  # type: ignore[misc]
                                    for f in fields(SensorParams)}


def rate_hz(params: SensorParams, name: str) -> int:
    return getattr(params, name).rate_hz


def sensor_params_from_dict(data: Mapping[str, Any],
                            base: SensorParams | None = None) -> SensorParams:
    """Overrides `base` (defaults if None) with a {section: {key: value}} mapping, validated.

    Unknown sections or keys raise ParameterError naming them and the allowed ones; values out
    of range raise ParameterError naming the field and the range.
    """
    base = base or SensorParams()
    unknown = sorted(set(data) - set(SENSOR_SECTIONS))
    if unknown:
        raise ParameterError(f"unknown sensor section(s) {', '.join(f'[{u}]' for u in unknown)}; "
                             f"allowed: {', '.join(SENSOR_SECTIONS)}")
    changes = {}
    for section, values in data.items():
        if not isinstance(values, Mapping):
            raise ParameterError(f"[{section}] must be a table of key = value pairs")
        cls = SENSOR_SECTIONS[section]
        known = [f.name for f in fields(cls)]
        bad = sorted(set(values) - set(known))
        if bad:
            raise ParameterError(f"[{section}] unknown key(s) {', '.join(map(repr, bad))}; "
                                 f"allowed: {', '.join(known)}")
        changes[section] = replace(getattr(base, section), **values)
    return replace(base, **changes)


def describe_sensor_params() -> list[dict[str, Any]]:
    """One row per parameter (section, name, default, unit, range, source, doc)."""
    return [{"section": section, "name": f.name, "default": f.default, **f.metadata}
            for section, cls in SENSOR_SECTIONS.items() for f in fields(cls)]


def initial_states(params: SensorParams, rng: np.random.Generator | None) -> dict:
    return {m.name: m.initial_state(params, rng) for m in MODELS}
