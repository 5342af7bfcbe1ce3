"""Barometer: ISA troposphere static pressure and temperature at the vehicle, plus noise.

The ISA uses standard gravity g0 = 9.80665 m/s^2 by definition (not the model's 9.81): with
lapse rate L = 0.0065 K/m and R = 287.05287 J/(kg K),
    T(h) = T0 - L h,   p(h) = p0 (T(h) / T0)^(g0 / (R L)),   valid for -500 m <= h <= 11000 m.
Altitude h is AMSL: home_alt_m + z_c. No pitot tube, so the differential pressure is 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import BarometerParams

ISA_G0_M_S2 = 9.80665
ISA_LAPSE_K_PER_M = 0.0065
ISA_GAS_CONSTANT_J_PER_KG_K = 287.05287
ISA_EXPONENT = ISA_G0_M_S2 / (ISA_GAS_CONSTANT_J_PER_KG_K * ISA_LAPSE_K_PER_M)  # 5.25588
ISA_P0_PA = 101325.0
ISA_T0_K = 288.15
ISA_MIN_ALT_M, ISA_MAX_ALT_M = -500.0, 11000.0


@dataclass(frozen=True)
class BaroReading:
    """One sample. HIL_SENSOR wants hPa: use the *_hpa properties."""

    t_s: float
    pressure_pa: float  # absolute static pressure, with noise
    temperature_degc: float  # ISA temperature at the vehicle
    pressure_altitude_m: float  # ISA altitude of pressure_pa (AMSL)
    diff_pressure_pa: float = 0.0  # no pitot

    @property
    def abs_pressure_hpa(self) -> float:
        return self.pressure_pa / 100.0

    @property
    def diff_pressure_hpa(self) -> float:
        return self.diff_pressure_pa / 100.0


def isa_temperature_k(alt_m: float, sea_level_temperature_k: float = ISA_T0_K) -> float:
    """ISA troposphere temperature (K) at alt_m (m AMSL)."""
    if not ISA_MIN_ALT_M <= alt_m <= ISA_MAX_ALT_M:
        raise ValueError(f"altitude {alt_m!r} m AMSL is outside the ISA troposphere model "
                         f"[{ISA_MIN_ALT_M:g}, {ISA_MAX_ALT_M:g}] m")
    return sea_level_temperature_k - ISA_LAPSE_K_PER_M * alt_m


def isa_pressure_pa(alt_m: float, sea_level_pressure_pa: float = ISA_P0_PA,
                    sea_level_temperature_k: float = ISA_T0_K) -> float:
    """ISA troposphere static pressure (Pa) at alt_m (m AMSL); 101325 Pa at 0 m."""
    t = isa_temperature_k(alt_m, sea_level_temperature_k)
    return sea_level_pressure_pa * (t / sea_level_temperature_k) ** ISA_EXPONENT


def pressure_altitude(pressure_pa: float, sea_level_pressure_pa: float = ISA_P0_PA,
                      sea_level_temperature_k: float = ISA_T0_K) -> float:
    """The inverse of isa_pressure_pa: altitude (m AMSL) at which the ISA has pressure_pa."""
    if not pressure_pa > 0.0:
        raise ValueError(f"pressure_pa = {pressure_pa!r} Pa must be > 0")
    ratio = (pressure_pa / sea_level_pressure_pa) ** (1.0 / ISA_EXPONENT)
    return sea_level_temperature_k * (1.0 - ratio) / ISA_LAPSE_K_PER_M


def baro_sample(truth, params: BarometerParams, rng: np.random.Generator,
                home_alt_m: float) -> BaroReading:
    """Pressure at home_alt_m + z_c with white noise (always draws 1 standard normal)."""
    z = rng.standard_normal()
    alt = home_alt_m + float(truth.position_m[2])
    p0, t0 = params.sea_level_pressure_pa, params.sea_level_temperature_k
    pressure = isa_pressure_pa(alt, p0, t0) + params.noise_sigma_pa * z
    return BaroReading(float(truth.t_s), pressure, isa_temperature_k(alt, t0) - 273.15,
                       pressure_altitude(pressure, p0, t0))
