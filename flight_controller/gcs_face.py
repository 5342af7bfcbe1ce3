"""The flight controller's MAVLink face for ground stations (first part).

Identity sysid 1, compid 1, MAV_TYPE_KITE (there is no autogyro type), MAV_AUTOPILOT_GENERIC;
HEARTBEAT custom_mode in PX4's layout with main mode 6 (offboard) since the reference comes
from outside. Sent to UDP 14550 and 14540 (+10 x instance) and to every station heard from, at
wall-clock rates (telemetry is for people and stations, whatever the simulation speed):
HEARTBEAT 1 Hz, ATTITUDE 50 Hz (the estimate), ATTITUDE_TARGET 10 Hz (the active reference).
In: SET_ATTITUDE_TARGET sets (beta_r, xi_r, chi_r) through MODEL.md §8 (pitch = beta, roll =
-xi, yaw = -chi), honouring type_mask bit 7 (ignore attitude); a zero quaternion or a reference
outside the limits is refused with a STATUSTEXT. COMMAND_LONG: ARM/DISARM (400) and
PREFLIGHT_STORAGE (245, param1 = 1 saves the parameters when a file is configured) are
acknowledged; other commands get MAV_RESULT_UNSUPPORTED. The parameter protocol (every gain,
see parameters.py); MISSION_REQUEST_LIST -> MISSION_COUNT 0; PING and TIMESYNC answered.
Still to come with the flight-controller issue: the rest of INTERFACES.md's commands and
telemetry, and the MAVProxy/MAVSDK/QGroundControl compatibility tests.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sitl import conventions
from sitl.link import MavlinkEndpoint, mavlink

from .parameters import ParameterTable

PX4_OFFBOARD = 6 << 16
IGNORE_ATTITUDE = 128
IGNORE_RATES = 7  # type_mask bits 0-2: the body rates are not part of the target
LIMITS_DEG = {"beta": (0.0, 15.0), "xi": (-10.0, 10.0), "chi": (-30.0, 30.0)}


class GroundStationFace:
    def __init__(self, fc, options):
        self.fc = fc
        self.link = MavlinkEndpoint(bind_host=options.host, system_id=1, component_id=1)
        self.targets = {(options.host, port) for port in options.gcs_ports}
        self._next = {"heartbeat": 0.0, "attitude": 0.0, "target": 0.0}
        self.params = ParameterTable(fc)
        self.param_file = getattr(options, "param_file", None)

    def _send(self, msg) -> None:
        buf = msg.pack(self.link.mav)
        for address in self.targets:
            self.link.send_bytes(buf, address)

    def _due(self, what: str, now: float, rate_hz: float) -> bool:
        if now < self._next[what]:
            return False
        self._next[what] = now + 1.0 / rate_hz
        return True

    def service(self, sim_time_s: float) -> None:
        """Answers what arrived and sends what is due."""
        for msg, address, _ in self.link.receive(0.0):
            self.targets.add(address)
            self.handle(msg, address)
        now = time.monotonic()
        boot_ms = int(sim_time_s * 1000) & 0xFFFFFFFF
        mav = self.link.mav
        if self._due("heartbeat", now, 1.0):
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            if self.fc.armed:
                base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            self._send(mav.heartbeat_encode(mavlink.MAV_TYPE_KITE, mavlink.MAV_AUTOPILOT_GENERIC,
                                            base, PX4_OFFBOARD, mavlink.MAV_STATE_ACTIVE))
        if self.fc.ekf.initialised and self._due("attitude", now, 50.0):
            roll, pitch, yaw = self.fc.ekf.euler
            self._send(mav.attitude_encode(boot_ms, roll, pitch, yaw, 0.0, 0.0, 0.0))
        if self._due("target", now, 10.0):
            roll, pitch, yaw = conventions.euler_from_model(*self.fc.reference_rad)
            q = conventions.quaternion_from_euler(roll, pitch, yaw)
            self._send(mav.attitude_target_encode(boot_ms, IGNORE_RATES,
                                                  [float(c) for c in q], 0.0, 0.0, 0.0, 0.0))

    def handle(self, msg, address) -> None:
        kind = msg.get_type()
        mav = self.link.mav
        if kind == "SET_ATTITUDE_TARGET":
            self._set_attitude_target(msg, address)
        elif kind == "COMMAND_LONG":
            self._command(msg, address)
        elif kind == "PARAM_REQUEST_LIST" and msg.target_component in (0, 1):
            for index, name in enumerate(self.params.names):
                self._param_value(name, index, address)
        elif kind == "PARAM_REQUEST_READ" and msg.target_component in (0, 1):
            name = _text(msg.param_id)
            names = self.params.names
            if not name and 0 <= msg.param_index < len(names):
                name = names[msg.param_index]
            if name in names:
                self._param_value(name, names.index(name), address)
        elif kind == "PARAM_SET" and msg.target_component in (0, 1):
            name = _text(msg.param_id)
            if name in self.params.names:
                self.params.set(name, float(msg.param_value))
                self._param_value(name, self.params.names.index(name), address)
        elif kind == "MISSION_REQUEST_LIST":
            self.link.send(mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                    0, getattr(msg, "mission_type", 0)), address)
        elif kind == "PING" and msg.target_system == 0:
            self.link.send(mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(),
                                           msg.get_srcComponent()), address)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            now_ns = time.monotonic_ns()
            self.link.send(mav.timesync_encode(now_ns, msg.ts1), address)

    def _param_value(self, name: str, index: int, address) -> None:
        self.link.send(self.link.mav.param_value_encode(
            name.encode(), self.params.get(name), mavlink.MAV_PARAM_TYPE_REAL32,
            len(self.params.names), index), address)

    def _set_attitude_target(self, msg, address) -> None:
        if msg.target_system not in (0, 1) or msg.type_mask & IGNORE_ATTITUDE:
            return
        q = np.asarray(msg.q, dtype=float)
        if not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-6:
            self.statustext("FC: SET_ATTITUDE_TARGET refused: zero or invalid quaternion",
                            address)
            return
        xi, beta, chi = conventions.model_from_euler(*conventions.euler_from_quaternion(q))
        values = {"xi": math.degrees(xi), "beta": math.degrees(beta), "chi": math.degrees(chi)}
        for name, value in values.items():
            low, high = LIMITS_DEG[name]
            if not low <= value <= high:
                self.statustext(f"FC: {name}_r {value:.1f} deg outside [{low:g}, {high:g}]",
                                address)
                return
        self.fc.reference_rad = [xi, beta, chi]

    def _command(self, msg, address) -> None:
        if msg.target_system not in (0, 1):
            return
        result = mavlink.MAV_RESULT_UNSUPPORTED
        if msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.fc.armed = msg.param1 >= 0.5
            result = mavlink.MAV_RESULT_ACCEPTED
        elif msg.command == mavlink.MAV_CMD_PREFLIGHT_STORAGE and round(msg.param1) == 1:
            if self.param_file:
                self.params.save(self.param_file)
                result = mavlink.MAV_RESULT_ACCEPTED
            else:
                result = mavlink.MAV_RESULT_DENIED
        self.link.send(self.link.mav.command_ack_encode(msg.command, result), address)

    def statustext(self, text: str, address=None) -> None:
        msg = self.link.mav.statustext_encode(mavlink.MAV_SEVERITY_WARNING, text.encode()[:50])
        if address is not None:
            self.link.send(msg, address)
        self._send(msg)

    def forward_statustext(self, msg) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
        self.statustext(text)

    def close(self) -> None:
        self.link.close()


def _text(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return raw.rstrip("\x00")
