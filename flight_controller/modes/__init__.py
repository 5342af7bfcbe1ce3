"""The flight modes, registered once. A new mode: its module here and one entry in MODES.

The attitude mode's gains (AttitudeGains, the paper's inner loops) act in every mode; the
altitude mode's outer loop (altitude.py) chooses beta_r for them, position hold's (position.py)
beta_r and xi_r."""

from __future__ import annotations

from dataclasses import fields

from .altitude import ALTITUDE
from .attitude_mode import ATTITUDE
from .base import Estimate, Mode, Target
from .max_altitude import MAX_ALTITUDE
from .position import POSITION

MODES: dict[str, Mode] = {m.name: m for m in (ATTITUDE, ALTITUDE, POSITION, MAX_ALTITUDE)}
BY_CUSTOM_MODE: dict[int, Mode] = {m.custom_mode: m for m in MODES.values()}

#: MAVLink parameter name -> (mode name, gains field name), for every mode's gains.
GAIN_PARAMETERS: dict[str, tuple[str, str]] = {
    f.metadata["param"]: (mode.name, f.name)
    for mode in MODES.values() if mode.gains_type is not None
    for f in fields(mode.gains_type)}
#: scenario [controller] key (the gains field) -> its dataclass field, for every mode's gains.
GAIN_FIELDS = {f.name: f for mode in MODES.values() if mode.gains_type is not None
               for f in fields(mode.gains_type)}
assert len(GAIN_FIELDS) == len(GAIN_PARAMETERS), "gain names are unique across modes"

__all__ = ["Estimate", "Mode", "Target", "MODES", "BY_CUSTOM_MODE", "GAIN_PARAMETERS",
           "GAIN_FIELDS", "ATTITUDE", "ALTITUDE", "POSITION", "MAX_ALTITUDE"]
