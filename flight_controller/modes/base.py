"""What a flight mode is: a name, its HEARTBEAT custom_mode, its gains, an outer loop that
chooses the attitude reference the inner (the paper's braking PI) loops then hold, and the
MAVLink standard mode it is, if any (stations list and set modes by these: mode_protocol.py)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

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
    MAVLink parameters and scenario [controller] keys by themselves. standard_mode: a
    MAV_STANDARD_MODE this mode is (e.g. 4, ALTITUDE_HOLD), or 0 (NON_STANDARD); stations see
    the name upper-cased (AVAILABLE_MODES), as ArduPilot names its modes."""

    name: str
    custom_mode: int
    gains_type: type | None
    reference: Callable[[Sequence[float], Estimate, object, float], Sequence[float]]
    standard_mode: int = 0
