"""The scenario actions, defined once: each key's allowed range, what it does offline, and the
command the scripted station sends through the chain.

    beta_ref_deg, xi_ref_deg, chi_ref_deg   the attitude target: offline the autopilot's,
                                            in the chain SET_ATTITUDE_TARGET to the flight
                                            controller (one message for all three)
    wind_speed_m_per_s, wind_direction_deg  the mean wind: offline the environment's, in the
                                            chain PARAM_SET SIM_WIND_SPD / SIM_WIND_DIR to the
                                            SITL
    kp_beta, ki_beta, ... (every mode's gains)  offline the autopilot's, in the chain PARAM_SET
                                            of the gain's MAVLink name to the flight controller
    altitude_m                              the altitude target (model z up, above the anchor;
                                            it selects altitude hold): in the chain
                                            SET_POSITION_TARGET_LOCAL_NED, z only (z = -altitude)
    lateral_m                               station keeping at this cross-wind y (model Y = east;
                                            it selects position hold at the altitude target it
                                            had, or where it is): in the chain
                                            SET_POSITION_TARGET_LOCAL_NED, y only
    mode                                    a mode by name ("attitude", "altitude",
                                            "position"; a mode that holds a position without a
                                            target holds the present one): in the chain
                                            MAV_CMD_DO_SET_MODE
    winch_reel_m, winch_speed_m_s           the winch reels by winch_reel_m (negative: in) at
                                            winch_speed_m_s (its top speed if not given):
                                            offline the winch's, in the chain MAV_CMD_DO_WINCH
                                            (RELATIVE_LENGTH_CONTROL) to the flight controller,
                                            which passes it to the winch
    winch_rate_m_s                          the winch reels at this signed rate (RATE_CONTROL)
    winch_action                            "lock" (the brake holds) or "relaxed" (freewheel)
The winch keys of one action make one winch command (winch_command).
A new action: one entry here (and, if it needs a kind of command the station does not send yet,
that kind in ground_station.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from flight_controller.modes import GAIN_FIELDS, MODES
from mavlink_io.conventions import wind_from_direction_deg


@dataclass(frozen=True)
class Reference:
    """Chain command: the attitude target's component `index` (0 xi, 1 beta, 2 chi), deg."""

    index: int


@dataclass(frozen=True)
class Parameter:
    """Chain command: PARAM_SET `name` on `target` ("fc" or "sitl") to to_param(value)."""

    target: str
    name: str
    to_param: Callable[[float], float] = float


@dataclass(frozen=True)
class AltitudeTarget:
    """Chain command: SET_POSITION_TARGET_LOCAL_NED with only z set (z = -value)."""


@dataclass(frozen=True)
class LateralTarget:
    """Chain command: SET_POSITION_TARGET_LOCAL_NED with only y set (y = value, east)."""


@dataclass(frozen=True)
class ModeChange:
    """Chain command: MAV_CMD_DO_SET_MODE with the named mode's custom_mode."""


@dataclass(frozen=True)
class WinchCommand:
    """Chain command: MAV_CMD_DO_WINCH, the winch keys of the action together."""


@dataclass(frozen=True)
class ActionKey:
    """low, high: the value's range (unused when `choices` names the values allowed)."""

    low: float
    high: float
    unit: str
    offline: Callable[[object, object], None]  # (offline.FlightState, value): what it changes
    chain: Reference | Parameter | AltitudeTarget | LateralTarget | ModeChange | WinchCommand
    choices: tuple[str, ...] = ()


def _reference(index: int) -> Callable[[object, float], None]:
    def apply(state, value: float) -> None:
        target = list(state.autopilot.target_rad)
        target[index] = math.radians(value)
        state.autopilot.set_target(target)
    return apply


def _wind_speed(state, value: float) -> None:
    state.wind_speed = value


def _wind_direction(state, value: float) -> None:
    state.wind_direction = value


def _gain(name: str) -> Callable[[object, float], None]:
    def apply(state, value: float) -> None:
        if not state.autopilot.set_gain(name, value):
            raise ValueError(f"{name} = {value:g} refused by the controller")
    return apply


def _altitude(state, value: float) -> None:
    state.autopilot.set_altitude_target(value)


def _lateral(state, value: float) -> None:
    state.autopilot.set_position_target(math.nan, value)


def _mode(state, value: str) -> None:
    state.autopilot.set_mode(value)


def _winch(state, value) -> None:
    """Applied once per action, by winch_command (FlightState.apply)."""


WINCH_KEYS = ("winch_reel_m", "winch_speed_m_s", "winch_rate_m_s", "winch_action")


def winch_command(changes: dict) -> tuple[str, float, float] | None:
    """(winch action, length m, rate m/s) of an action's winch keys, or None if it has none;
    ValueError naming the keys if they do not make one command."""
    given = [k for k in WINCH_KEYS if k in changes]
    if not given:
        return None
    reel, speed = changes.get("winch_reel_m"), changes.get("winch_speed_m_s", math.nan)
    rate, action = changes.get("winch_rate_m_s"), changes.get("winch_action")
    if sum(v is not None for v in (reel, rate, action)) != 1:
        raise ValueError(f"{', '.join(given)}: give exactly one of winch_reel_m, winch_rate_m_s "
                         f"and winch_action")
    if "winch_speed_m_s" in changes and reel is None:
        raise ValueError("winch_speed_m_s is the speed of a winch_reel_m; give that too")
    if reel is not None:
        return "relative_length", float(reel), float(speed)
    if rate is not None:
        return "rate", 0.0, float(rate)
    return action, 0.0, 0.0


ACTIONS: dict[str, ActionKey] = {
    "beta_ref_deg": ActionKey(-20.0, 30.0, "deg", _reference(1), Reference(1)),
    "xi_ref_deg": ActionKey(-20.0, 20.0, "deg", _reference(0), Reference(0)),
    "chi_ref_deg": ActionKey(-180.0, 180.0, "deg", _reference(2), Reference(2)),
    "wind_speed_m_per_s": ActionKey(0.0, 60.0, "m/s", _wind_speed,
                                    Parameter("sitl", "SIM_WIND_SPD")),
    "wind_direction_deg": ActionKey(-360.0, 360.0, "deg", _wind_direction,
                                    Parameter("sitl", "SIM_WIND_DIR", wind_from_direction_deg)),
    "altitude_m": ActionKey(0.0, 1e5, "m", _altitude, AltitudeTarget()),
    "lateral_m": ActionKey(-1e4, 1e4, "m", _lateral, LateralTarget()),
    "mode": ActionKey(0.0, 0.0, "", _mode, ModeChange(), choices=tuple(MODES)),
    "winch_reel_m": ActionKey(-1e5, 1e5, "m", _winch, WinchCommand()),
    "winch_speed_m_s": ActionKey(0.01, 20.0, "m/s", _winch, WinchCommand()),
    "winch_rate_m_s": ActionKey(-20.0, 20.0, "m/s", _winch, WinchCommand()),
    "winch_action": ActionKey(0.0, 0.0, "", _winch, WinchCommand(), choices=("lock", "relaxed")),
    **{name: ActionKey(f.metadata["min"], f.metadata["max"], f.metadata["unit"], _gain(name),
                       Parameter("fc", f.metadata["param"]))
       for name, f in GAIN_FIELDS.items()},
}
REFERENCE_KEYS = tuple(k for k, a in ACTIONS.items() if isinstance(a.chain, Reference))
