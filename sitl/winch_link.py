"""The winch's MAVLink face: component MAV_COMP_ID_WINCH (169) of the vehicle's system.

MAV_CMD_DO_WINCH (COMMAND_LONG or COMMAND_INT; param1 instance 1 or 0, param2 action, param3
length m, param4 rate m/s) is carried out by sitl/model/winch.py and answered by COMMAND_ACK
from component 169: ACCEPTED, DENIED (a target length outside the drum, a broken tether) or
UNSUPPORTED (an action this winch has not: DELIVER, HOLD, RETRACT, LOAD_LINE, ABANDON_LINE,
LOAD_PAYLOAD, meant for payload winches). A resend (confirmation > 0) of the command last carried
out is acknowledged again, not carried out twice: a relative length is reeled once.
WINCH_STATUS: line_length m, speed m/s (positive paying out), tension kg (MAVLink's unit: N /
g0), voltage and current of a nominal 48 V bus (current negative while generating),
temperature unknown (INT16_MAX), and the status flags below.
"""

from __future__ import annotations

import math

from mavlink_io.endpoint import mavlink
from mavlink_io.hil import STANDARD_GRAVITY_M_S2

from .model import winch

WINCH_COMPONENT_ID = mavlink.MAV_COMP_ID_WINCH  # 169
BUS_VOLTAGE_V = 48.0
UNKNOWN_TEMPERATURE = 32767
# MAV_WINCH_STATUS_FLAG (common.xml; the bundled pymavlink knows the first four only)
HEALTHY, FULLY_RETRACTED, MOVING, CLUTCH_ENGAGED, LOCKED = 1, 2, 4, 8, 16
RETRACTING = 256
WINCH_ACTIONS = {mavlink.WINCH_RELAXED: "relaxed",
                 mavlink.WINCH_RELATIVE_LENGTH_CONTROL: "relative_length",
                 mavlink.WINCH_RATE_CONTROL: "rate", mavlink.WINCH_LOCK: "lock"}
MOVING_M_S = 0.01


def status_flags(state: winch.WinchState, params, attached: bool) -> int:
    flags = 0
    if attached and not (state.snagged or state.runaway):
        flags |= HEALTHY
    if state.length_m <= params.min_length_m + 1e-6:
        flags |= FULLY_RETRACTED
    if abs(state.speed_m_s) > MOVING_M_S:
        flags |= MOVING
        if state.speed_m_s < 0.0:
            flags |= RETRACTING
    if state.action != "relaxed":
        flags |= CLUTCH_ENGAGED
    if state.action == "lock" and abs(state.speed_m_s) <= MOVING_M_S:
        flags |= LOCKED
    return flags


def status_message(mav, time_usec: int, state: winch.WinchState, params, attached: bool):
    electrical_w = winch.electrical_power(state.power_w, params.efficiency)
    return mav.winch_status_encode(time_usec, state.length_m, state.speed_m_s,
                                   state.tension_n / STANDARD_GRAVITY_M_S2, BUS_VOLTAGE_V,
                                   -electrical_w / BUS_VOLTAGE_V, UNKNOWN_TEMPERATURE,
                                   status_flags(state, params, attached))


class WinchCommands:
    """DO_WINCH in, the new state and the COMMAND_ACK's result out (one winch: instance 1)."""

    def __init__(self):
        self._last: tuple | None = None  # (source, params) of the command last carried out

    def handle(self, msg, state: winch.WinchState, params, attached: bool):
        """(state, MAV_RESULT, why or None) for a DO_WINCH command."""
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        args = (msg.param1, msg.param2, msg.param3, msg.param4)
        if getattr(msg, "confirmation", 0) > 0 and self._last == (source, args):
            return state, mavlink.MAV_RESULT_ACCEPTED, None  # a resend: done already
        if msg.param1 not in (0.0, 1.0):  # NaN and infinities too: never round() them
            return state, mavlink.MAV_RESULT_DENIED, f"no winch {msg.param1:g} (only 1)"
        action = WINCH_ACTIONS.get(round(msg.param2)) if math.isfinite(msg.param2) else None
        if action is None:
            return state, mavlink.MAV_RESULT_UNSUPPORTED, f"winch action {msg.param2:g} unsupported"
        if not attached:
            return state, mavlink.MAV_RESULT_DENIED, "winch: the tether is broken"
        try:
            state = winch.command(state, params, action, msg.param3, msg.param4)
        except ValueError as err:
            return state, mavlink.MAV_RESULT_DENIED, str(err)
        self._last = (source, args)
        return state, mavlink.MAV_RESULT_ACCEPTED, None
