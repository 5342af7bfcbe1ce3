"""Altitude targets as stations send them, and the echo of the active one (docs/interfaces.md).

- SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED (the origin is the home point, the
  tether's anchor) with z set (type_mask without Z_IGNORE): the altitude target is -z. x, y,
  velocities, accelerations and yaw are not flown (the tether decides x); a message that sets
  them is still taken for its z, and said so once by the face.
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
ABOVE_SEA_LEVEL = (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
ABOVE_HOME = (mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)


class TargetRefused(ValueError):
    """A target that cannot be flown; the message says why (a STATUSTEXT, <= 50 characters)."""


def altitude_from_position_target(msg) -> float | None:
    """The altitude (m above the anchor) a SET_POSITION_TARGET_LOCAL_NED asks for; None if it
    sets no z; raises TargetRefused for another frame or a non-finite z."""
    if msg.type_mask & Z_IGNORE:
        return None
    if msg.coordinate_frame != mavlink.MAV_FRAME_LOCAL_NED:
        raise TargetRefused(f"FC: position target frame {msg.coordinate_frame} refused")
    if not math.isfinite(msg.z):
        raise TargetRefused("FC: position target z not finite")
    return -float(msg.z)


def sets_more_than_z(msg) -> bool:
    """Whether the message also sets what is not flown (x, y, velocities, accelerations, yaw)."""
    return (msg.type_mask | Z_IGNORE) & Z_ONLY != Z_ONLY


def altitude_from_change_altitude(param1: float, param2: float, home_alt_m: float) -> float:
    """The altitude above the anchor MAV_CMD_DO_CHANGE_ALTITUDE asks for; raises TargetRefused."""
    if not (math.isfinite(param1) and math.isfinite(param2)):
        raise TargetRefused("FC: change altitude: not a number")
    frame = int(param2)
    if frame in ABOVE_HOME:
        return float(param1)
    if frame in ABOVE_SEA_LEVEL:
        return float(param1) - home_alt_m
    raise TargetRefused(f"FC: change altitude: frame {frame} refused")


def position_target_message(mav, boot_ms: int, altitude_m: float):
    """POSITION_TARGET_LOCAL_NED for the active altitude target."""
    return mav.position_target_local_ned_encode(boot_ms, mavlink.MAV_FRAME_LOCAL_NED, Z_ONLY,
                                                0.0, 0.0, -altitude_m, 0.0, 0.0, 0.0, 0.0,
                                                0.0, 0.0, 0.0, 0.0)
