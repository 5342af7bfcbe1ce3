"""The flight controller's MAVLink face for ground stations.

Identity: system 1, component 1, MAV_TYPE_KITE (there is no autogyro type),
MAV_AUTOPILOT_GENERIC; HEARTBEAT's custom_mode is the active mode's (modes/: attitude mode is
main mode 6, offboard, in PX4's layout, since the reference comes from outside). Sent to UDP
14550 and 14540 (+10 x instance) and to every station that sends HEARTBEATs (at most 8), at
wall-clock rates (telemetry is for people and stations, whatever the simulation speed), each
changeable by SET_MESSAGE_INTERVAL: HEARTBEAT and SYS_STATUS 1 Hz, ATTITUDE 50 Hz (the
estimate), ATTITUDE_TARGET 10 Hz (the active reference), GLOBAL_POSITION_INT,
LOCAL_POSITION_NED, VFR_HUD and NAMED_VALUE_FLOAT (rotor speeds, tether tension, torques,
regenerated power) 5 Hz, GPS_RAW_INT and EXTENDED_SYS_STATE 1 Hz; HOME_POSITION and
AUTOPILOT_VERSION on request (REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES).
In: SET_ATTITUDE_TARGET sets the target (beta_r, xi_r, chi_r) through the MAVLink frame map
(pitch = beta, roll = -xi, yaw = -chi; docs/model.md), honouring type_mask bit 7 (ignore
attitude); a zero quaternion or a reference outside the limits is refused with a STATUSTEXT.
COMMAND_LONG and COMMAND_INT: REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES,
SET_MESSAGE_INTERVAL, DO_SET_MODE (accepted; param2 naming a registered mode's custom_mode
selects it), ARM/DISARM and PREFLIGHT_STORAGE (param1 = 1 saves the parameters when a file is
configured) are acknowledged; other commands get MAV_RESULT_UNSUPPORTED. The parameter protocol
(mavlink_io.parameters, the table in parameters.py); MISSION_REQUEST_LIST -> MISSION_COUNT 0;
PING and TIMESYNC answered; FILE_TRANSFER_PROTOCOL refused with a NAK. A station silent for
GCS_TIMEOUT_S is reported lost (the reference is held) and regained when heard again.
"""

from __future__ import annotations

import math
import time

import numpy as np

from mavlink_io import conventions, signing
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, saturate_int16
from mavlink_io.hil import RAD_S_TO_RPM
from mavlink_io.identity import FC_COMPONENT_ID, ROTOR_RPM_NAMES, SYSTEM_ID, TETHER_TENSION_NAME
from mavlink_io.parameters import ParameterServer

from .modes import BY_CUSTOM_MODE
from .parameters import REFERENCE_LIMITS_DEG, ParameterTable

IGNORE_ATTITUDE = mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE  # type_mask bit 7
FTP_NAK, FTP_ERROR_UNKNOWN_COMMAND = 129, 7
IGNORE_RATES = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
SENSORS_PRESENT = (mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
                   | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
                   | mavlink.MAV_SYS_STATUS_SENSOR_GPS)
MAX_STATIONS = 8
STATUSTEXT_PER_S = 5  # more in one second are dropped and counted (a flood cannot echo)
DEFAULT_RATES_HZ = {  # message id -> Hz; SET_MESSAGE_INTERVAL changes these
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0, mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 50.0, mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: 10.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 5.0, mavlink.MAVLINK_MSG_ID_VFR_HUD: 5.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 0.0, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION: 0.0,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 5.0,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0, mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
}


class GroundStationFace:
    def __init__(self, fc, options):
        self.fc = fc
        self.link = MavlinkEndpoint(bind_host=options.host, system_id=SYSTEM_ID,
                                    component_id=FC_COMPONENT_ID)
        if options.signing_key is not None:
            signing.enable(self.link.mav, options.signing_key)
        self.targets = {(options.host, port) for port in options.gcs_ports}
        self._next: dict[int, float] = {}
        self.rates = dict(DEFAULT_RATES_HZ)
        self.home = options.home
        self.boot_ms = 0
        self.params = ParameterTable(fc)
        self.param_server = ParameterServer(self.link, self.params, FC_COMPONENT_ID)
        self.param_file = options.param_file
        self.gcs_timeout_s = options.gcs_timeout_s
        self.reference_limits_deg = dict(REFERENCE_LIMITS_DEG)
        self.last_station_heartbeat: float | None = None  # wall clock
        self.station_lost = False
        self._text_second, self._texts_this_second = -1, 0
        self.dropped_statustexts = 0

    def _send(self, msg) -> None:
        buf = msg.pack(self.link.mav)
        for address in self.targets:
            self.link.send_bytes(buf, address)

    def service(self, sim_time_s: float) -> None:
        """Answers what arrived and sends what is due (wall-clock rates)."""
        for msg, address, _ in self.link.receive(0.0):
            if msg.get_type() == "HEARTBEAT":
                self._add_station(address)
            self.handle(msg, address)
        now = time.monotonic()
        self.boot_ms = int(sim_time_s * 1000) & 0xFFFFFFFF
        for msg_id, rate in self.rates.items():
            if rate > 0.0 and now >= self._next.get(msg_id, 0.0):
                self._next[msg_id] = now + 1.0 / rate
                for msg in self._messages(msg_id):
                    self._send(msg)
        self._watch_stations(now)

    def _add_station(self, address) -> None:
        """Stations that send HEARTBEATs get the telemetry (replies go to any sender); at most
        MAX_STATIONS, the configured ports first, so a crowd of senders cannot load the link."""
        if address in self.targets or len(self.targets) >= MAX_STATIONS:
            return
        self.targets.add(address)

    def _messages(self, msg_id: int) -> list:
        """What msg_id stands for now: usually one message, several NAMED_VALUE_FLOATs."""
        if msg_id == mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:
            return self._named_values()
        msg = self._build(msg_id)
        return [] if msg is None else [msg]

    def _named_values(self) -> list:
        fc, mav = self.fc, self.link.mav
        values = {f"U{i + 1}": float(u) for i, u in enumerate(fc.u)}
        if fc.rotor_rpm is not None:
            values.update(zip(ROTOR_RPM_NAMES, fc.rotor_rpm))
            omega = [abs(r) / RAD_S_TO_RPM for r in fc.rotor_rpm]
            values["P_REGEN"] = float(sum(abs(u) * w for u, w in zip(fc.u, omega)))
        if fc.tether_tension_n is not None:
            values[TETHER_TENSION_NAME] = fc.tether_tension_n
        return [mav.named_value_float_encode(self.boot_ms, name.encode(), value)
                for name, value in values.items()]

    def _watch_stations(self, now: float) -> None:
        if self.last_station_heartbeat is None:
            return
        silent = now - self.last_station_heartbeat > self.gcs_timeout_s
        if silent and not self.station_lost:
            self.station_lost = True
            self.statustext(f"FC: ground station lost, holding beta_r "
                            f"{math.degrees(self.fc.autopilot.reference_rad[1]):.2f} deg")
        elif not silent and self.station_lost:
            self.station_lost = False
            self.statustext("FC: ground station regained")

    def _build(self, msg_id: int):
        """The message msg_id as it stands now, or None if there is nothing to say yet."""
        mav, fc, boot_ms = self.link.mav, self.fc, self.boot_ms
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            if fc.armed:
                base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
            return mav.heartbeat_encode(mavlink.MAV_TYPE_KITE, mavlink.MAV_AUTOPILOT_GENERIC,
                                        base, fc.autopilot.mode.custom_mode,
                                        mavlink.MAV_STATE_ACTIVE)
        if msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET:
            roll, pitch, yaw = conventions.euler_from_model(*fc.autopilot.reference_rad)
            q = conventions.quaternion_from_euler(roll, pitch, yaw)
            return mav.attitude_target_encode(boot_ms, IGNORE_RATES, [float(c) for c in q],
                                              0.0, 0.0, 0.0, 0.0)
        if msg_id == mavlink.MAVLINK_MSG_ID_SYS_STATUS:
            sensors = SENSORS_PRESENT
            return mav.sys_status_encode(sensors, sensors, sensors, 0, 0, -1, -1, 0, 0, 0, 0, 0,
                                         0)
        if msg_id == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
            lat, lon, alt = self.home
            return mav.home_position_encode(int(lat * 1e7), int(lon * 1e7), int(alt * 1000),
                                            0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0)
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT)
            return mav.autopilot_version_encode(caps, 1, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
                                                0)
        if msg_id == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            return mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED,
                                                 mavlink.MAV_LANDED_STATE_IN_AIR)
        if msg_id == mavlink.MAVLINK_MSG_ID_GPS_RAW_INT:
            return self._gps_raw()
        if not fc.ekf.initialised:
            return None
        roll, pitch, yaw = fc.ekf.euler
        if msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE:
            return mav.attitude_encode(boot_ms, roll, pitch, yaw, 0.0, 0.0, 0.0)
        n, e, d = fc.ekf.position_ned
        vn, ve, vd = fc.ekf.velocity_ned
        if msg_id == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            return mav.local_position_ned_encode(boot_ms, n, e, d, vn, ve, vd)
        if msg_id == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            lat, lon, alt = conventions.geodetic_from_ned(n, e, d, *self.home)
            return mav.global_position_int_encode(
                boot_ms, int(lat * 1e7), int(lon * 1e7), int(alt * 1000), int(-d * 1000),
                saturate_int16(vn * 100), saturate_int16(ve * 100), saturate_int16(vd * 100),
                int(math.degrees(yaw) % 360 * 100))
        if msg_id == mavlink.MAVLINK_MSG_ID_VFR_HUD:
            speed = math.hypot(vn, ve)
            return mav.vfr_hud_encode(speed, speed, int(math.degrees(yaw) % 360), 0,
                                      -d + self.home[2], -vd)
        return None

    def _gps_raw(self):
        gps = self.fc.gps_report
        if gps is None:
            return None
        return self.link.mav.gps_raw_int_encode(gps.time_usec, gps.fix_type, gps.lat, gps.lon,
                                                gps.alt, gps.eph, gps.epv, gps.vel, gps.cog,
                                                gps.satellites_visible)

    def handle(self, msg, address) -> None:
        kind = msg.get_type()
        mav = self.link.mav
        if kind == "HEARTBEAT" and msg.type == mavlink.MAV_TYPE_GCS:
            self.last_station_heartbeat = time.monotonic()
        elif kind == "SET_ATTITUDE_TARGET":
            self._set_attitude_target(msg, address)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(msg, address)
        elif kind == "FILE_TRANSFER_PROTOCOL":
            self._ftp_nak(msg, address)
        elif kind.startswith("PARAM_"):
            self.param_server.handle(msg, address)
        elif kind == "MISSION_REQUEST_LIST":
            self.link.send(mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                    0, getattr(msg, "mission_type", 0)), address)
        elif kind == "PING" and msg.target_system == 0:
            self.link.send(mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(),
                                           msg.get_srcComponent()), address)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            now_ns = time.monotonic_ns()
            self.link.send(mav.timesync_encode(now_ns, msg.ts1), address)

    def _ftp_nak(self, msg, address) -> None:
        """No file system here: every FTP request is refused, so stations fall back at once
        (MAVProxy to the parameter protocol)."""
        request = bytes(msg.payload)
        payload = bytearray(251)
        payload[0:3] = request[0:3]  # seq, session
        payload[3] = FTP_NAK
        payload[4] = 1  # size of the data: one error code
        payload[5] = request[3] if len(request) > 3 else 0  # the refused opcode
        payload[12] = FTP_ERROR_UNKNOWN_COMMAND
        self.link.send(self.link.mav.file_transfer_protocol_encode(
            0, msg.get_srcSystem(), msg.get_srcComponent(), list(payload)), address)

    def _set_attitude_target(self, msg, address) -> None:
        if msg.target_system not in (0, SYSTEM_ID) or msg.type_mask & IGNORE_ATTITUDE:
            return
        q = np.asarray(msg.q, dtype=float)
        if not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-6:
            self.statustext("FC: attitude target refused: zero quaternion")
            return
        xi, beta, chi = conventions.model_from_euler(*conventions.euler_from_quaternion(q))
        values = {"xi": math.degrees(xi), "beta": math.degrees(beta), "chi": math.degrees(chi)}
        for name, value in values.items():
            low, high = self.reference_limits_deg[name]
            if not low <= value <= high:
                self.statustext(f"FC: {name}_r {value:.1f} deg outside [{low:g}, {high:g}]")
                return
        self.fc.autopilot.set_target([xi, beta, chi])

    def _command(self, msg, address) -> None:
        if msg.target_system not in (0, SYSTEM_ID):
            return
        result = mavlink.MAV_RESULT_UNSUPPORTED
        if msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            replies = self._messages(int(msg.param1)) if int(msg.param1) in self.rates else []
            result = mavlink.MAV_RESULT_ACCEPTED if replies else mavlink.MAV_RESULT_DENIED
            self.link.send(self.link.mav.command_ack_encode(msg.command, result), address)
            for reply in replies:
                self.link.send(reply, address)
            return
        if msg.command == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self.link.send(self.link.mav.command_ack_encode(msg.command,
                                                            mavlink.MAV_RESULT_ACCEPTED), address)
            self.link.send(self._build(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION), address)
            return
        if msg.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._set_interval(int(msg.param1), msg.param2)
        elif msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            mode = BY_CUSTOM_MODE.get(int(msg.param2))
            if mode is not None:
                self.fc.autopilot.set_mode(mode.name)
            result = mavlink.MAV_RESULT_ACCEPTED
        elif msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.fc.armed = msg.param1 >= 0.5
            result = mavlink.MAV_RESULT_ACCEPTED
        elif msg.command == mavlink.MAV_CMD_PREFLIGHT_STORAGE and round(msg.param1) == 1:
            if self.param_file:
                self.params.save(self.param_file)
                result = mavlink.MAV_RESULT_ACCEPTED
            else:
                result = mavlink.MAV_RESULT_DENIED
        self.link.send(self.link.mav.command_ack_encode(msg.command, result), address)

    def _set_interval(self, msg_id: int, interval_us: float) -> int:
        if msg_id not in self.rates or not math.isfinite(interval_us):
            return mavlink.MAV_RESULT_DENIED
        if interval_us == 0:
            self.rates[msg_id] = DEFAULT_RATES_HZ[msg_id]
        elif interval_us < 0:
            self.rates[msg_id] = 0.0
        else:
            self.rates[msg_id] = min(1e6 / interval_us, 100.0)
        return mavlink.MAV_RESULT_ACCEPTED

    def statustext(self, text: str) -> None:
        """To every station, at most STATUSTEXT_PER_S a second."""
        second = int(time.monotonic())
        if second != self._text_second:
            self._text_second, self._texts_this_second = second, 0
        self._texts_this_second += 1
        if self._texts_this_second > STATUSTEXT_PER_S:
            self.dropped_statustexts += 1
            return
        self._send(self.link.mav.statustext_encode(mavlink.MAV_SEVERITY_WARNING,
                                                   text.encode()[:50]))

    def forward_statustext(self, msg) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
        self.statustext(text)

    def close(self) -> None:
        self.link.close()
