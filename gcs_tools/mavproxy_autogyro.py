"""A MAVProxy module for the autogyro:

    mavproxy.py --master udpin:127.0.0.1:14550 --load-module gcs_tools.mavproxy_autogyro

(or `module load gcs_tools.mavproxy_autogyro` at MAVProxy's prompt; it needs this repository
importable, as an install of it is).

- Modes. MAVProxy 1.8 knows the modes of ArduPilot and PX4 only, so for our flight controller
  (MAV_AUTOPILOT_GENERIC) its `mode` says "No mode mapping available" and its prompt
  "Mode(393216)". This module asks each vehicle of type KITE for its modes by the standard-modes
  protocol (AVAILABLE_MODES, flight_controller/mode_protocol.py) and gives them to MAVProxy:
  `mode` lists them, `mode ATTITUDE` selects one (MAV_CMD_DO_SET_MODE with its custom_mode), and
  the prompt and MAVProxy's "Mode ..." messages name it. The table comes from the vehicle, so a
  mode added to the flight controller appears here without an edit.
- `pitch DEG` sets the pitch reference beta_r (SET_ATTITUDE_TARGET), keeping the roll and yaw of
  the vehicle's active reference (its ATTITUDE_TARGET). MAVProxy's own `attitude` takes a
  quaternion and a thrust and sets all three angles: `attitude 0.998630 0 0.052336 0 0` is
  6 deg of pitch with roll and yaw 0 (the thrust is ignored by the flight controller).
"""

from __future__ import annotations

import math
import time

from MAVProxy.modules.lib import mp_module
from pymavlink import mavutil

from mavlink_io import conventions
from mavlink_io.identity import FC_COMPONENT_ID

mavlink = mavutil.mavlink
KITE = mavlink.MAV_TYPE_KITE
AVAILABLE_MODES = 435  # MAVLINK_MSG_ID_AVAILABLE_MODES (development dialect, in MAVProxy's "all")
ASK_EVERY_S = 2.0
IGNORE_RATES_AND_THRUST = 0x47  # ATTITUDE_TARGET_TYPEMASK: body rates and thrust ignored


class AutogyroModule(mp_module.MPModule):
    def __init__(self, mpstate):
        super().__init__(mpstate, "autogyro", "tethered autogyro: modes and pitch", public=True)
        self.modes: dict[int, str] = {}  # custom_mode -> name, as the vehicle lists them
        self.number_modes: int | None = None
        self.next_ask = 0.0
        self.reference_q: dict[int, list] = {}  # system id -> last ATTITUDE_TARGET quaternion
        self.asked_pitch: tuple[int, float] | None = None  # (system, deg) until it shows
        self.add_command("pitch", self.cmd_pitch, "set the pitch reference beta_r (deg)")

    # --- modes ----------------------------------------------------------------------------
    @property
    def have_modes(self) -> bool:
        return self.number_modes is not None and len(self.modes) >= self.number_modes

    def _ask_modes(self, system: int) -> None:
        now = time.monotonic()
        if self.have_modes or now < self.next_ask:
            return
        self.next_ask = now + ASK_EVERY_S
        self.master.mav.command_long_send(system, FC_COMPONENT_ID,
                                          mavlink.MAV_CMD_REQUEST_MESSAGE, 0, AVAILABLE_MODES,
                                          0, 0, 0, 0, 0, 0)

    def _mode_listed(self, m) -> None:
        name = m.mode_name if isinstance(m.mode_name, str) else m.mode_name.decode()
        self.modes[int(m.custom_mode)] = name.rstrip("\x00")
        self.number_modes = int(m.number_modes)
        if self.have_modes:
            mavutil.AP_MAV_TYPE_MODE_MAP[KITE] = dict(self.modes)  # what `mode` reads
            print(f"autogyro: modes {', '.join(self.modes.values())}")

    # --- pitch ----------------------------------------------------------------------------
    def cmd_pitch(self, args) -> None:
        try:
            beta_deg = float(args[0]) if len(args) == 1 else math.nan
        except ValueError:
            beta_deg = math.nan
        if not math.isfinite(beta_deg):
            print("usage: pitch DEG   (the pitch reference beta_r in degrees, nose up > 0)")
            return
        system = self.settings.target_system or self.master.target_system
        roll, _, yaw = (conventions.euler_from_quaternion(self.reference_q[system])
                        if system in self.reference_q else (0.0, 0.0, 0.0))
        q = conventions.quaternion_from_euler(roll, math.radians(beta_deg), yaw)
        self.master.mav.set_attitude_target_send(0, system, FC_COMPONENT_ID,
                                                 IGNORE_RATES_AND_THRUST,
                                                 [float(c) for c in q], 0.0, 0.0, 0.0, 0.0)
        self.asked_pitch = (system, beta_deg)
        print(f"autogyro: pitch reference {beta_deg:g} deg asked (roll "
              f"{math.degrees(roll):.2f}, yaw {math.degrees(yaw):.2f} deg kept)")

    def _reference(self, m) -> None:
        system = m.get_srcSystem()
        self.reference_q[system] = list(m.q)
        if self.asked_pitch and self.asked_pitch[0] == system:
            pitch = math.degrees(conventions.euler_from_quaternion(m.q)[1])
            if abs(pitch - self.asked_pitch[1]) < 0.01:
                print(f"autogyro: pitch reference {pitch:.2f} deg active")
                self.asked_pitch = None

    def mavlink_packet(self, m) -> None:
        kind = m.get_type()
        if kind == "HEARTBEAT" and m.type == KITE and m.get_srcComponent() == FC_COMPONENT_ID:
            self._ask_modes(m.get_srcSystem())
        elif kind == "AVAILABLE_MODES":
            self._mode_listed(m)
        elif kind == "ATTITUDE_TARGET" and m.get_srcComponent() == FC_COMPONENT_ID:
            self._reference(m)


def init(mpstate):
    """MAVProxy's entry point for a module."""
    return AutogyroModule(mpstate)
