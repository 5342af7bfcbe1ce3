"""Flight modes as ground stations read and set them (docs/interfaces.md §5, Modes).

Made from modes.MODES at every request, so a mode registered there is listed and selectable
with no further edit. Stations learn the modes by the MAVLink standard-modes protocol:

- AVAILABLE_MODES, one per mode (index from 1, in MODES' order; the name upper-cased, as
  ArduPilot names its modes): on REQUEST_MESSAGE 435 with param2 = the index, or 0 for all.
  QGroundControl (builds with the standard-modes protocol) shows the mode's name from it;
  our MAVProxy module (gcs_tools/mavproxy_autogyro.py) gives MAVProxy's `mode` the table.
- CURRENT_MODE (436) on request, or streamed after SET_MESSAGE_INTERVAL; HEARTBEAT's
  custom_mode says the same at 1 Hz.
- MAV_CMD_DO_SET_MODE: param2 the whole custom_mode (pymavlink's set_mode: MAVProxy's `mode
  NAME`), or PX4's main mode with its sub mode in param3 (MAVSDK's offboard start):
  custom_mode = main << 16 | sub << 24. MAV_CMD_DO_SET_STANDARD_MODE: param1 a standard mode
  a mode declares. Anything else names no mode and is DENIED.

AVAILABLE_MODES and CURRENT_MODE are in pymavlink 2.4.50's development dialect, not yet in
common; they are built from it (development includes common) and framed by the link's codec.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import development

from .modes import MODES, Mode

MSG_ID_AVAILABLE_MODES = development.MAVLINK_MSG_ID_AVAILABLE_MODES  # 435
MSG_ID_CURRENT_MODE = development.MAVLINK_MSG_ID_CURRENT_MODE  # 436


def wire_name(mode: Mode) -> str:
    """The name stations show and MAVProxy's `mode` takes."""
    return mode.name.upper()


def available_modes(index: int) -> list:
    """AVAILABLE_MODES for mode `index` (from 1), or for every mode (0); [] if there is none."""
    modes = list(MODES.values())
    chosen = range(1, len(modes) + 1) if index == 0 else [index]
    return [development.MAVLink_available_modes_message(
        len(modes), i, modes[i - 1].standard_mode, modes[i - 1].custom_mode, 0,
        wire_name(modes[i - 1]).encode()) for i in chosen if 1 <= i <= len(modes)]


def current_mode(mode: Mode):
    return development.MAVLink_current_mode_message(mode.standard_mode, mode.custom_mode,
                                                    mode.custom_mode)


def _by_custom_mode(value: int) -> Mode | None:
    return next((m for m in MODES.values() if m.custom_mode == value), None)


def mode_for_set_mode(param2: float, param3: float) -> Mode | None:
    """The mode MAV_CMD_DO_SET_MODE names, either way it is written, or None."""
    if not (math.isfinite(param2) and math.isfinite(param3)):
        return None
    whole, sub = int(param2), int(param3)
    if not (0 <= whole < 1 << 32 and 0 <= sub < 256):
        return None
    mode = _by_custom_mode(whole)
    if mode is None and whole < 256:
        mode = _by_custom_mode(whole << 16 | sub << 24)
    return mode


def mode_for_standard(param1: float) -> Mode | None:
    """The mode MAV_CMD_DO_SET_STANDARD_MODE names, or None (NON_STANDARD names none)."""
    if not math.isfinite(param1) or int(param1) <= 0:
        return None
    return next((m for m in MODES.values() if m.standard_mode == int(param1)), None)
