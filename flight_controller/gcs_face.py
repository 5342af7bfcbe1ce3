"""The flight controller's MAVLink face for ground stations.

Identity: system 1 + instance (or --sysid), component 1, MAV_TYPE_KITE (there is no autogyro
type), MAV_AUTOPILOT_GENERIC; HEARTBEAT's custom_mode is the active mode's (modes/: attitude
mode is main mode 6, offboard, in PX4's layout, since the reference comes from outside); the
modes' names and their selection by the standard-modes protocol are in mode_protocol.py. Sent
to the shared station port 14550 and to 14540 + instance and to every station that sends
HEARTBEATs (at most 8), at wall-clock rates (telemetry is for people and stations, whatever
the simulation speed), each changeable by SET_MESSAGE_INTERVAL: HEARTBEAT and SYS_STATUS 1 Hz
(the GEOFENCE bit healthy: no fence, none breached), the winch's WINCH_STATUS 5 Hz, ATTITUDE
50 Hz (the estimate; body rates are the gyro minus the EKF's bias), ATTITUDE_TARGET 10 Hz and
at once on a new target (the active reference), GLOBAL_POSITION_INT, LOCAL_POSITION_NED,
VFR_HUD and NAMED_VALUE_FLOAT (rotor speeds, tether tension, torques, regenerated power) 5 Hz,
GPS_RAW_INT and EXTENDED_SYS_STATE 1 Hz;
HOME_POSITION, AUTOPILOT_VERSION, AVAILABLE_MODES and CURRENT_MODE on request
(REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES). Only messages for this system (or for all,
0) are taken: vehicles sharing a station port are told apart by system id.
In: SET_ATTITUDE_TARGET sets the target (beta_r, xi_r, chi_r) through the MAVLink frame map
(pitch = beta, roll = -xi, yaw = -chi; docs/model.md), honouring type_mask bit 7 (ignore
attitude) and selecting attitude mode; a zero quaternion or a reference outside the limits is
refused with a STATUSTEXT. SET_POSITION_TARGET_LOCAL_NED with z set and MAV_CMD_DO_CHANGE_ALTITUDE
set the altitude target and select altitude hold (position_targets.py); with y set too (or y
alone) position hold (station keeping) at that y; a target outside ALT_Z_MIN..ALT_Z_MAX is
flown at the nearest of them, said by STATUSTEXT; POSITION_TARGET_LOCAL_NED (1 Hz, and at once
on a change) echoes the active target while altitude or position hold flies.
COMMAND_LONG and COMMAND_INT: REQUEST_MESSAGE, REQUEST_AUTOPILOT_CAPABILITIES,
SET_MESSAGE_INTERVAL, DO_SET_MODE and DO_SET_STANDARD_MODE (a registered mode is ACCEPTED and
selected, anything else DENIED), ARM/DISARM and PREFLIGHT_STORAGE (param1 = 1 saves the
parameters when a file is configured) are acknowledged; DO_WINCH and INJECT_FAILURE are carried
out by the SITL (sitl_commands.py: the winch's own COMMAND_ACK and WINCH_STATUS come back to
the stations; INJECT_FAILURE is DENIED while SYS_FAILURE_EN is 0); other commands get
MAV_RESULT_UNSUPPORTED. SYS_STATUS reports every sensor present and, as health, the flight
controller's own checks of each (sensor_health.py: a stuck or silent sensor is unhealthy).
The parameter protocol (mavlink_io.parameters, the table in
parameters.py, the SITL's SIM_* relayed by sim_relay.py); an applied change is announced to
every other station (PARAM_VALUE), as ArduPilot does; MISSION_REQUEST_LIST -> MISSION_COUNT 0;
a guided "fly to" (MISSION_ITEM(_INT) with current = 2, MAVProxy's `guided`) and
MAV_CMD_DO_REPOSITION set the altitude target from their altitude (the point is the tether's);
PING and TIMESYNC answered; FILE_TRANSFER_PROTOCOL refused with a NAK. A station silent for
GCS_TIMEOUT_S is reported lost (the reference is held) and regained when heard again.
"""

from __future__ import annotations

import math
import time

import numpy as np

from mavlink_io import conventions, signing
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text, saturate_int16
from mavlink_io.hil import RAD_S_TO_RPM
from mavlink_io.identity import FC_COMPONENT_ID, ROTOR_RPM_NAMES, TETHER_TENSION_NAME
from mavlink_io.parameters import ParameterServer

from . import mode_protocol
from . import position_targets as targets
from .autopilot import HOLDS_ALTITUDE
from .parameters import REFERENCE_LIMITS_DEG, ParameterTable
from .sim_relay import SimRelay
from .sitl_commands import SitlCommands

IGNORE_ATTITUDE = mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE  # type_mask bit 7
FTP_NAK, FTP_ERROR_UNKNOWN_COMMAND = 129, 7
IGNORE_RATES = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE)
SENSOR_BITS = {  # SYS_STATUS bits of each sensor the flight controller watches
    "imu": mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
    "magnetometer": mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG,
    "barometer": mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
    "gps": mavlink.MAV_SYS_STATUS_SENSOR_GPS}
SENSORS_PRESENT = sum(SENSOR_BITS.values())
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
    mode_protocol.MSG_ID_CURRENT_MODE: 0.0,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 1.0,  # while an altitude target is held
}
NO_FENCE_BREACHED = mavlink.MAV_SYS_STATUS_GEOFENCE  # health bit: MAVProxy reads it as "no breach"


class GroundStationFace:
    def __init__(self, fc, options, relay: SimRelay | None = None,
                 sitl_commands: SitlCommands | None = None):
        self.fc = fc
        self.system_id = options.system_id
        self.relay = relay
        self.sitl_commands = sitl_commands
        self.failure_injection_enabled = options.failure_injection
        self.link = MavlinkEndpoint(bind_host=options.host, system_id=self.system_id,
                                    component_id=FC_COMPONENT_ID)
        if options.signing_key is not None:
            signing.enable(self.link.mav, options.signing_key)
        self.targets = {(options.host, port) for port in options.gcs_ports}
        self._next: dict[int, float] = {}
        self.rates = dict(DEFAULT_RATES_HZ)
        self.home = options.home
        self.boot_ms = 0
        self.params = ParameterTable(fc)
        self.param_server = ParameterServer(self.link, self.params, FC_COMPONENT_ID,
                                            self.system_id)
        self.param_file = options.param_file
        self.gcs_timeout_s = options.gcs_timeout_s
        self.reference_limits_deg = dict(REFERENCE_LIMITS_DEG)
        self.last_station_heartbeat: float | None = None  # wall clock
        self.station_lost = False
        self._text_second, self._texts_this_second = -1, 0
        self.dropped_statustexts = 0

    def _send(self, msg) -> None:
        buf = self.link.pack(msg)
        for address in self.targets:
            self.link.send_bytes(buf, address)

    def _for_us(self, msg) -> bool:
        return msg.target_system in (0, self.system_id)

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
        status = self.sitl_commands.status_due() if self.sitl_commands else None
        if status is not None:
            frame = self.sitl_commands.as_winch(status, self.link.mav)
            for address in self.targets:
                self.link.send_bytes(frame, address)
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
            healthy = sum(bits for name, bits in SENSOR_BITS.items() if fc.health.healthy(name))
            return mav.sys_status_encode(sensors, sensors, healthy | NO_FENCE_BREACHED, 0, 0, -1,
                                         -1, 0, 0, 0, 0, 0, 0)
        if msg_id == mode_protocol.MSG_ID_CURRENT_MODE:
            return mode_protocol.current_mode(fc.autopilot.mode)
        if msg_id == mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED:
            return self._position_target()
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
            p, q, r = (float(w) for w in fc.ekf.rates_frd)
            return mav.attitude_encode(boot_ms, roll, pitch, yaw, p, q, r)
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

    def _position_target(self):
        """The active altitude target's echo, or None (no mode holds one)."""
        autopilot = self.fc.autopilot
        if autopilot.mode.name not in HOLDS_ALTITUDE or math.isnan(autopilot.altitude_target_m):
            return None
        return targets.position_target_message(self.link.mav, self.boot_ms,
                                               autopilot.altitude_target_m,
                                               autopilot.lateral_target_m)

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
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self._set_position_target(msg)
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(msg, address)
        elif kind == "FILE_TRANSFER_PROTOCOL":
            self._ftp_nak(msg, address)
        elif kind.startswith("PARAM_"):
            self._parameter(msg, address)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.current == 2:
            self._guided_waypoint(msg, address)
        elif kind == "MISSION_REQUEST_LIST" and self._for_us(msg):
            self.link.send(mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                    0, getattr(msg, "mission_type", 0)), address)
        elif kind == "PING" and msg.target_system == 0:
            self.link.send(mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(),
                                           msg.get_srcComponent()), address)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            now_ns = time.monotonic_ns()
            self.link.send(mav.timesync_encode(now_ns, msg.ts1), address)

    def _parameter(self, msg, address) -> None:
        relay = self.relay
        if (msg.get_type() == "PARAM_SET" and relay is not None and self._for_us(msg)
                and mavlink_text(msg.param_id) in self.params.relayed_names
                and msg.target_component in (0, FC_COMPONENT_ID)):
            relay.set(mavlink_text(msg.param_id), msg.param_value, address)
            return
        changed = self.param_server.handle(msg, address)
        if changed is not None:
            self.announce_parameter(changed, exclude=address)

    def announce_parameter(self, name: str, exclude=None) -> None:
        """A changed parameter's PARAM_VALUE to every station (but the one that changed it)."""
        for address in self.targets:
            if address != exclude:
                self.param_server.send_value(name, address)

    def relayed_value(self, name: str, changed: bool) -> None:
        """The SITL's PARAM_VALUE for one of its parameters: the answer to the stations that
        set it, and news for the others when it changed."""
        if name not in self.params.relayed_names:
            return
        asked = self.relay.answered(name)
        if asked is not None:
            self.param_server.send_value(name, asked)
        if changed:
            self.announce_parameter(name, exclude=asked)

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
        if not self._for_us(msg) or msg.type_mask & IGNORE_ATTITUDE:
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
        changed = list(self.fc.autopilot.target_rad) != [xi, beta, chi]
        mode = self.fc.autopilot.mode
        self.fc.autopilot.set_target([xi, beta, chi])  # selects attitude mode
        self._say_mode_if_changed(mode)
        if changed:  # reported at once (logs time it by this), not only at the 10 Hz rate
            self._send(self._build(mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET))

    def _set_position_target(self, msg) -> None:
        if not self._for_us(msg):
            return
        try:
            altitude = targets.altitude_from_position_target(msg)
            lateral = targets.lateral_from_position_target(msg)
        except targets.TargetRefused as err:
            self.statustext(str(err))
            return
        if altitude is None and lateral is None:
            return
        if targets.sets_more_than_flown(msg):
            self.fc.warn("a position target set more than z and y: only they are flown",
                         "FC: position target: only z and y flown")
        if lateral is None:
            self.fly_altitude(altitude)
        else:
            self.fly_position(math.nan if altitude is None else altitude, lateral)

    def _guided_waypoint(self, msg, address) -> None:
        """ArduPilot's guided "fly to" (a MISSION_ITEM with current = 2, MAVProxy's `guided LAT
        LON ALT`): its altitude becomes the altitude target, answered by MISSION_ACK."""
        if not self._for_us(msg):
            return
        ok = msg.command == mavlink.MAV_CMD_NAV_WAYPOINT and self._guided_altitude(
            msg.z, msg.frame, "guided") == mavlink.MAV_RESULT_ACCEPTED
        result = mavlink.MAV_MISSION_ACCEPTED if ok else mavlink.MAV_MISSION_ERROR
        self.link.send(self.link.mav.mission_ack_encode(msg.get_srcSystem(),
                                                        msg.get_srcComponent(), result,
                                                        getattr(msg, "mission_type", 0)),
                       address)

    def _guided_altitude(self, altitude: float, frame: int, what: str) -> int:
        """A guided target's altitude flown by altitude hold; where it is does not move a
        tethered vehicle (said once)."""
        try:
            altitude_m = targets.altitude_from_change_altitude(altitude, frame, self.home[2],
                                                               what)
        except targets.TargetRefused as err:
            self.statustext(str(err))
            return mavlink.MAV_RESULT_DENIED
        self.fc.warn(f"a {what} target: only its altitude is flown",
                     f"FC: {what}: only the altitude is flown")
        self.fly_altitude(altitude_m)
        return mavlink.MAV_RESULT_ACCEPTED

    def _change_altitude(self, msg) -> int:
        try:
            altitude = targets.altitude_from_change_altitude(msg.param1, msg.param2,
                                                             self.home[2])
        except targets.TargetRefused as err:
            self.statustext(str(err))
            return mavlink.MAV_RESULT_DENIED
        self.fly_altitude(altitude)
        return mavlink.MAV_RESULT_ACCEPTED

    def fly_altitude(self, altitude_m: float) -> None:
        """An altitude target: altitude hold, the target held to the reachable range (said by
        STATUSTEXT when it is not the one asked for), echoed at once."""
        autopilot = self.fc.autopilot
        mode, before = autopilot.mode, autopilot.altitude_target_m
        got = autopilot.set_altitude_target(altitude_m)
        self._say_mode_if_changed(mode)
        if abs(got - altitude_m) > 1e-3:
            self.statustext(f"FC: altitude {altitude_m:.0f} m out of reach, {got:.0f} m")
        if got != before:
            message = self._position_target()
            if message is not None:
                self._send(message)

    def fly_position(self, altitude_m: float, lateral_m: float) -> None:
        """Station keeping: position hold at altitude_m (NaN: the one it had) and lateral_m."""
        autopilot = self.fc.autopilot
        mode = autopilot.mode
        before = (autopilot.altitude_target_m, autopilot.lateral_target_m)
        got = autopilot.set_position_target(altitude_m, lateral_m)
        self._say_mode_if_changed(mode)
        if math.isfinite(altitude_m) and abs(got - altitude_m) > 1e-3:
            self.statustext(f"FC: altitude {altitude_m:.0f} m out of reach, {got:.0f} m")
        if (autopilot.altitude_target_m, autopilot.lateral_target_m) != before:
            message = self._position_target()
            if message is not None:
                self._send(message)

    def _say_mode_if_changed(self, before) -> None:
        mode = self.fc.autopilot.mode
        if mode is not before:
            self.statustext(f"FC: mode {mode_protocol.wire_name(mode)}")

    def _requested(self, param1: float, param2: float) -> list:
        """The messages REQUEST_MESSAGE asks for (none: DENIED)."""
        if not (math.isfinite(param1) and math.isfinite(param2)):
            return []
        if int(param1) == mode_protocol.MSG_ID_AVAILABLE_MODES:
            return mode_protocol.available_modes(int(param2))
        return self._messages(int(param1)) if int(param1) in self.rates else []

    def _select_mode(self, mode) -> int:
        if mode is None:
            return mavlink.MAV_RESULT_DENIED
        if mode is not self.fc.autopilot.mode:
            self.fc.autopilot.set_mode(mode.name)
            self.statustext(f"FC: mode {mode_protocol.wire_name(mode)}")
        return mavlink.MAV_RESULT_ACCEPTED

    def _command(self, msg, address) -> None:
        if not self._for_us(msg):
            return
        if self.sitl_commands is not None and self.sitl_commands.addressed(msg, self.system_id):
            self._relay_command(msg, address)
            return
        result = mavlink.MAV_RESULT_UNSUPPORTED
        if msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE:
            replies = self._requested(msg.param1, msg.param2)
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
            result = (self._set_interval(int(msg.param1), msg.param2)
                      if math.isfinite(msg.param1) else mavlink.MAV_RESULT_DENIED)
        elif msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            result = self._select_mode(mode_protocol.mode_for_set_mode(msg.param2, msg.param3))
        elif msg.command == mavlink.MAV_CMD_DO_SET_STANDARD_MODE:
            result = self._select_mode(mode_protocol.mode_for_standard(msg.param1))
        elif msg.command == mavlink.MAV_CMD_DO_CHANGE_ALTITUDE:
            result = self._change_altitude(msg)
        elif msg.command == mavlink.MAV_CMD_DO_REPOSITION:
            frame = getattr(msg, "frame", mavlink.MAV_FRAME_GLOBAL)  # COMMAND_LONG: AMSL
            result = self._guided_altitude(msg.param7 if msg.get_type() == "COMMAND_LONG"
                                           else msg.z, frame, "reposition")
        elif msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.fc.armed = msg.param1 >= 0.5
            result = mavlink.MAV_RESULT_ACCEPTED
        elif msg.command == mavlink.MAV_CMD_PREFLIGHT_STORAGE and round(msg.param1) == 1:
            result = self._save_parameters()
        self.link.send(self.link.mav.command_ack_encode(msg.command, result), address)

    def _relay_command(self, msg, address) -> None:
        """DO_WINCH and INJECT_FAILURE: the SITL carries them out (sitl_commands.py)."""
        if msg.command == mavlink.MAV_CMD_INJECT_FAILURE and not self.failure_injection_enabled:
            self.link.send(self.link.mav.command_ack_encode(msg.command,
                                                            mavlink.MAV_RESULT_DENIED), address)
            self.statustext("FC: failure injection off (SYS_FAILURE_EN 0)")
            return
        self.sitl_commands.forward(msg, address)

    def sitl_answer(self, msg) -> None:
        """The SITL's COMMAND_ACK to a relayed command, to the station that sent it."""
        station, answer = self.sitl_commands.on_ack(msg)
        if station is None:
            return
        if not isinstance(answer, int):  # the winch's own COMMAND_ACK
            self.link.send_bytes(self.sitl_commands.as_winch(answer, self.link.mav), station)
        else:
            self.link.send(self.link.mav.command_ack_encode(msg.command, answer), station)

    def _save_parameters(self) -> int:
        if not self.param_file:
            return mavlink.MAV_RESULT_DENIED
        try:
            self.params.save(self.param_file)
        except OSError as err:
            self.statustext(f"FC: parameters not saved: {err.strerror}")
            return mavlink.MAV_RESULT_FAILED
        return mavlink.MAV_RESULT_ACCEPTED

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
