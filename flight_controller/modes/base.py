"""What a flight mode is: a name, its HEARTBEAT custom_mode, its gains, an outer loop that
chooses the attitude reference the inner (the paper's braking PI) loops then hold, and the
MAVLink standard mode it is, if any (stations list and set modes by these: mode_protocol.py)."""

from __future__ import annotations

import math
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
    tension_n: float = math.nan  # tether tension at C (the load cell); NaN: not known


class Target(NamedTuple):
    """What the station asked for: the attitude target (xi_r, beta_r, chi_r), rad, always;
    a position target (model frame, Z up), m, NaN where none was given."""

    attitude_rad: Sequence[float]
    z_m: float = math.nan
    y_m: float = math.nan


@dataclass(frozen=True)
class Mode:
    """reference(target, estimate, gains, state, dt_s) -> ((xi_r, beta_r, chi_r), state): the
    attitude (rad) the inner loops hold this update, and the outer loop's state for the next.
    target is a Target; gains every mode's gains by mode name (a mode reads its own, an instance
    of its gains_type, and may read another's: position hold flies altitude hold's loop with
    altitude hold's gains); state is what start(target, estimate, reference_rad) made when the
    mode was entered (None for a mode without state): an outer loop's integrator lives there,
    not in the gains.
    reference_rad at start is the reference the inner loops held until then, so an outer loop
    can take over without a jump. gains_type is a frozen dataclass whose fields are made with
    attitude.gain(...), so that they become MAVLink parameters and scenario [controller] keys
    by themselves. standard_mode: a MAV_STANDARD_MODE this mode is (e.g. 4, ALTITUDE_HOLD),
    or 0 (NON_STANDARD); stations see the name upper-cased (AVAILABLE_MODES), as ArduPilot
    names its modes."""

    name: str
    custom_mode: int
    gains_type: type | None
    reference: Callable[[Target, Estimate, object, object, float], tuple]
    standard_mode: int = 0
    start: Callable[[Target, Estimate, Sequence[float]], object] | None = None
