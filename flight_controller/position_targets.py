"""Altitude targets as stations send them, and the echo of the active one (docs/interfaces.md).

- SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED (the origin is the home point, the
  tether's anchor) with z set (type_mask without Z_IGNORE): the altitude target is -z, altitude
  hold. With y set too (or y alone): station keeping at y (east; the model's Y), position hold
  (with y alone, at the altitude target it had, or where it is). x, velocities, accelerations
  and yaw are not flown (the tether decides x); a message that sets them is still taken for
  its z and y, and said so once by the face.
- MAV_CMD_DO_CHANGE_ALTITUDE: param1 the altitude, param2 its frame: MAV_FRAME_GLOBAL(_INT)
  above mean sea level (the home point's altitude is subtracted) or
  MAV_FRAME_GLOBAL_RELATIVE_ALT(_INT) above home; another frame is DENIED.
- POSITION_TARGET_LOCAL_NED: the active altitude target (z = -altitude, everything else
  ignored by its type_mask) while a mode holds one.
Pure functions of the message; the face (gcs_face.py) applies them to the autopilot.
"""

from __future__ import annotations

import math

from mavlink_io.endpoint import mavlink

Z_ONLY = (mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_YAW_IGNORE
          | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE)  # 0xDFB: only z is set
Z_IGNORE = mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE
Y_IGNORE = mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
ZY_ONLY = Z_ONLY & ~Y_IGNORE  # 0xDF9: z and y set
ABOVE_SEA_LEVEL = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
ABOVE_HOME = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)


class TargetRefused(ValueError):
    """A target that cannot be flown; the message says why (a STATUSTEXT, <= 50 characters)."""


def altitude_from_position_target(msg) -> float | None:
    """The altitude (m above the anchor) a SET_POSITION_TARGET_LOCAL_NED asks for; None if it
    sets no z; raises TargetRefused for another frame or a non-finite z."""
    return _coordinate(msg, "z", Z_IGNORE, -1.0)


def lateral_from_position_target(msg) -> float | None:
    """The lateral position (model Y = NED east, m) it asks for; None if it sets no y."""
    return _coordinate(msg, "y", Y_IGNORE, 1.0)


def _coordinate(msg, name: str, ignore_bit: int, sign: float) -> float | None:
    if msg.type_mask & ignore_bit:
        return None
    if msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
        raise TargetRefused(f"FC: position target frame {msg.coordinate_frame} refused")
    value = getattr(msg, name)
    if not math.isfinite(value):
        raise TargetRefused(f"FC: position target {name} not finite")
    return sign * float(value)


def sets_more_than_flown(msg) -> bool:
    """Whether the message also sets what is not flown (x, velocities, accelerations, yaw)."""
    return (msg.type_mask | Z_IGNORE | Y_IGNORE) & Z_ONLY != Z_ONLY | Y_IGNORE


def altitude_from_change_altitude(param1: float, param2: float, home_alt_m: float,
                                  what: str = "change altitude") -> float:
    """The altitude above the anchor MAV_CMD_DO_CHANGE_ALTITUDE (or, `what` says, another
    command with an altitude and its frame) asks for; raises TargetRefused."""
    if not (math.isfinite(param1) and math.isfinite(param2)):
        raise TargetRefused(f"FC: {what}: not a number")
    frame = int(param2)
    if frame in ABOVE_HOME:
        return float(param1)
    if frame in ABOVE_SEA_LEVEL:
        return float(param1) - home_alt_m
    raise TargetRefused(f"FC: {what}: frame {frame} refused")


def position_target_message(mav, boot_ms: int, altitude_m: float,
                            lateral_m: float = math.nan):
    """POSITION_TARGET_LOCAL_NED for the active altitude target (and lateral one, if any)."""
    lateral = math.isfinite(lateral_m)
    return mav.position_target_local_ned_encode(boot_ms, mavlink.MAV_FRAME_LOCAL_NED,
                                                ZY_ONLY if lateral else Z_ONLY, 0.0,
                                                lateral_m if lateral else 0.0, -altitude_m,
                                                0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
