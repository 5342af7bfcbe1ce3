"""Magnetometer: the fixed earth field (NED, gauss) seen in forward-right-down body axes.

NED -> FRD is P C_f P with P = diag(-1, 1, -1): v_frd = to_frd(C_f @ from_ned(v_ned)).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavlink_io.conventions import from_ned, to_frd

from ._arrays import frozen_vector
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
    field_frd = ned_to_frd(truth.c_f, params.earth_field_ned_gauss)
    return MagReading(float(truth.t_s), field_frd + params.noise_sigma_gauss * z)
