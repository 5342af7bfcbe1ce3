"""What a flight mode is: a name, its HEARTBEAT custom_mode, its gains, and an outer loop that
chooses the attitude reference the inner (the paper's braking PI) loops then hold."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

import numpy as np


class Estimate(NamedTuple):
    """What the autopilot knows of the vehicle, in the model's frames (docs/model.md): the
    EKF's estimate in the flight controller, the truth offline."""

    attitude_rad: np.ndarray  # (xi, beta, chi)
    position_m: np.ndarray  # C from the anchor, X downwind, Z up
    velocity_m_s: np.ndarray


@dataclass(frozen=True)
class Mode:
    """reference(target_rad, estimate, gains, dt_s) -> (xi_r, beta_r, chi_r), rad: the
    attitude the inner loops hold this update. target_rad is the station's attitude target;
    gains is an instance of gains_type (None for a mode without gains of its own). gains_type
    is a frozen dataclass whose fields are made with attitude.gain(...), so that they become
    MAVLink parameters and scenario [controller] keys by themselves."""

    name: str
    custom_mode: int
    gains_type: type | None
    reference: Callable[[Sequence[float], Estimate, object, float], Sequence[float]]
