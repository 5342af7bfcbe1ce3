"""Magnetometer: the fixed earth field (NED, gauss) seen in forward-right-down body axes.

NED -> FRD is P C_f P with P = diag(-1, 1, -1): v_frd = to_frd(C_f @ from_ned(v_ned)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from mavlink_io.conventions import FLIP_SIGNS, from_ned, to_frd

from ._arrays import f64, frozen, frozen_vector
from .params import MagnetometerParams


@dataclass(frozen=True)
class MagReading:
    """One sample: HIL_SENSOR xmag..zmag, gauss, FRD."""

    t_s: float
    field_frd_gauss: np.ndarray  # (3,)

    def __post_init__(self) -> None:
        object.__setattr__(self, "field_frd_gauss", frozen_vector(self.field_frd_gauss))


def ned_to_frd(c_f, v_ned) -> np.ndarray:
    """A NED vector in FRD body axes for the attitude C_f (inertial -> frame, rows x2, y2, z2)."""
    return to_frd(np.asarray(c_f, dtype=float) @ from_ned(v_ned))


def mag_sample(truth, params: MagnetometerParams, rng: np.random.Generator) -> MagReading:
    """Earth field in FRD plus per-axis white noise (always draws 3 standard normals)."""
    z = rng.standard_normal(3)
    north, east, down = params.earth_field_ned_gauss
    field_frd = _mag_kernel(f64(truth.c_f), float(north), float(east), float(down),
                            float(params.noise_sigma_gauss), z)
    return MagReading(float(truth.t_s), frozen(field_frd))


@njit(cache=True)
def _mag_kernel(c_f, north, east, down, sigma, z):
    """mag_sample's arithmetic, compiled: ned_to_frd(c_f, field) + sigma z element by element
    (tests/test_sensors.py checks the two agree)."""
    frame = c_f @ np.array((FLIP_SIGNS[0] * north, east, FLIP_SIGNS[2] * down))
    out = np.empty(3)
    for i in range(3):
        out[i] = FLIP_SIGNS[i] * frame[i] + sigma * z[i]
    return out
