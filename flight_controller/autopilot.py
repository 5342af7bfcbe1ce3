"""The autopilot core: gains, integrators, the station's target, the active reference, the mode
and the rate, held once for the flight-controller process and the offline runner alike.

Each update, the mode's outer loop turns the station's target (and the estimate) into the
attitude reference; the paper's braking PI loops (attitude.py) turn the reference and the
estimated attitude into the torques u_1..u_4. Pure: no clocks, no sockets; the caller says
when an update is due and passes its dt.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from .attitude import AttitudeGains, GainError, Integrators, control, initial_integrators
from .modes import GAIN_FIELDS, GAIN_PARAMETERS, MODES, POSITION, Estimate, Target
from .modes.altitude import reachable_z

CONTROL_RATE_RANGE_HZ = (1.0, 250.0)
HOLDS_ALTITUDE = ("altitude", "position")  # the modes that fly an altitude target


def default_gains() -> dict[str, object]:
    """Every mode's gains at their defaults, by mode name."""
    return {m.name: m.gains_type() for m in MODES.values() if m.gains_type is not None}


def gains_with(gains: Mapping[str, object], changes: Mapping[str, float]) -> dict[str, object]:
    """`gains` with some fields changed, by field name (scenario [controller] keys); raises
    GainError for an unknown name or gains that do not make a controller."""
    out = dict(gains)
    for name, value in changes.items():
        if name not in GAIN_FIELDS:
            raise GainError(f"unknown gain {name!r}; known: {', '.join(GAIN_FIELDS)}")
        mode = next(m for m, f in GAIN_PARAMETERS.values() if f == name)
        out[mode] = replace(out[mode], **{name: float(value)})
    return out


class Autopilot:
    """The control law's state. target_rad: the station's attitude target (xi_r, beta_r, chi_r);
    altitude_target_m: its altitude target (model z up; NaN: none yet, a mode that holds
    altitude then holds the altitude where it was entered); reference_rad: the reference the
    inner loops hold (the target, in attitude mode); mode_state: the active mode's outer-loop
    state (None until its first update)."""

    def __init__(self, gains: Mapping[str, object] | None = None, rate_hz: float = 100.0,
                 target_rad: Sequence[float] = (0.0, 0.0, 0.0), brakes_nm=None,
                 mode: str = "attitude"):
        self.gains = {**default_gains(), **(gains or {})}
        self.rate_hz = float(rate_hz)
        self.mode = MODES[mode]
        self.target_rad = [float(a) for a in target_rad]
        self.altitude_target_m = math.nan
        self.lateral_target_m = math.nan  # position hold's y (model Y), NaN: hold where it is
        self.reset(brakes_nm)

    def reset(self, brakes_nm=None) -> None:
        """Integrators at the steady braking brakes_nm (u_1..u_4; None: zero, released)."""
        self.u = np.zeros(4) if brakes_nm is None else np.array(brakes_nm, dtype=float)
        self.integrators = (Integrators() if brakes_nm is None
                            else initial_integrators(self.attitude_gains, self.u))
        self.reference_rad = list(self.target_rad)
        self.mode_state = None

    @property
    def attitude_gains(self) -> AttitudeGains:
        return self.gains["attitude"]

    @property
    def dt_s(self) -> float:
        return 1.0 / self.rate_hz

    def set_target(self, target_rad: Sequence[float]) -> None:
        """A new station attitude target: attitude mode, and the target is the reference (the
        latest kind of target chooses the mode: an attitude target selects attitude mode, an
        altitude target altitude hold)."""
        self.set_mode("attitude")
        self.target_rad = [float(a) for a in target_rad]
        self.reference_rad = list(self.target_rad)

    def set_altitude_target(self, z_m: float, select: bool = True) -> float:
        """A new altitude target (model z up, m), held to the range the altitude mode accepts
        (ALT_Z_MIN..ALT_Z_MAX); selects altitude hold unless select is False. Returns the
        target set."""
        if select:
            self.set_mode("altitude")
        self.altitude_target_m = reachable_z(self.gains["altitude"], float(z_m))
        return self.altitude_target_m

    def set_mode(self, name: str) -> bool:
        """Selects a mode; a different one starts its outer loop afresh at the next update,
        holding the present altitude unless an altitude target follows."""
        if name not in MODES:
            return False
        if MODES[name] is not self.mode:
            self.mode, self.mode_state = MODES[name], None
            self.altitude_target_m = math.nan  # entered without a target: hold where it is
            self.lateral_target_m = math.nan
        return True

    def set_position_target(self, z_m: float, y_m: float) -> float:
        """Station keeping at altitude z_m (NaN: keep the altitude target, or hold the present
        altitude) and lateral position y_m (model Y, m); returns the altitude target set."""
        keep = self.altitude_target_m
        self.set_mode("position")
        self.lateral_target_m = float(y_m)
        z = keep if math.isnan(z_m) else z_m
        return z if math.isnan(z) else self.set_altitude_target(z, select=False)

    @property
    def target(self) -> Target:
        return Target(tuple(self.target_rad), self.altitude_target_m, self.lateral_target_m)

    def _start_mode(self, estimate: Estimate) -> None:
        """The active mode's outer loop takes over from the reference held until now; with no
        altitude target yet, it holds the present altitude."""
        if math.isnan(self.altitude_target_m) and self.mode.name in HOLDS_ALTITUDE:
            self.set_altitude_target(float(estimate.position_m[2]), select=False)
        if math.isnan(self.lateral_target_m) and self.mode is POSITION:
            self.lateral_target_m = float(estimate.position_m[1])
        self.mode_state = self.mode.start(self.target, estimate, self.reference_rad)

    def update(self, estimate: Estimate, dt_s: float | None = None) -> np.ndarray:
        """One control update (dt_s: time since the last, default the rate's period)."""
        dt = self.dt_s if dt_s is None else dt_s
        if self.mode.start is not None and self.mode_state is None:
            self._start_mode(estimate)
        reference, self.mode_state = self.mode.reference(self.target, estimate, self.gains,
                                                         self.mode_state, dt)
        self.reference_rad = [float(a) for a in reference]
        command = control(self.attitude_gains, self.integrators, estimate.attitude_rad,
                          self.reference_rad, dt)
        self.integrators, self.u = command.integrators, command.u
        return self.u

    # --- gains by name ------------------------------------------------------------------------
    def gain(self, name: str) -> float:
        """A gain by its field name (kp_beta, ...)."""
        mode = next(m for m, f in GAIN_PARAMETERS.values() if f == name)
        return float(getattr(self.gains[mode], name))

    def set_gain(self, name: str, value: float) -> bool:
        """Applies a gain if its range and the controller's consistency allow; False if not."""
        field = GAIN_FIELDS.get(name)
        if field is None or not field.metadata["min"] <= value <= field.metadata["max"]:
            return False
        try:
            self.gains = gains_with(self.gains, {name: value})
        except GainError:  # e.g. u_min above u_max
            return False
        return True

    def set_rate(self, rate_hz: float) -> bool:
        low, high = CONTROL_RATE_RANGE_HZ
        if not low <= rate_hz <= high:
            return False
        self.rate_hz = float(rate_hz)
        return True
