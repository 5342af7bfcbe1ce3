"""The scripted ground station of a chain run: listens to the flight controller and the SITL's
truth stream, logs every frame, and applies the scenario's actions at their simulated times.

Simulated time is the truth stream's time_boot_ms (the SITL owns the clock). Every frame on
the link to the flight controller also goes to the run's .tlog (gcs_tools/tlog.py). An action
due at t is sent when the first truth sample at or after t arrives; its send time is logged in
/events. Commands go out the way a person's station sends them (gcs_tools/actions.py says which
key becomes which command):
    Reference                SET_ATTITUDE_TARGET to the flight controller (the MAVLink frame
                             map of docs/model.md), resent until its ATTITUDE_TARGET echo agrees
    Parameter                PARAM_SET to the flight controller or to the SITL's truth port,
                             resent until its PARAM_VALUE echo agrees
    AltitudeTarget           SET_POSITION_TARGET_LOCAL_NED (z only, z = -altitude), resent until
                             a POSITION_TARGET_LOCAL_NED echo agrees (or reports a new target:
                             the flight controller flies an unreachable one at the nearest)
    LateralTarget            SET_POSITION_TARGET_LOCAL_NED (y only), resent until the echo's y
                             agrees
    ModeChange               MAV_CMD_DO_SET_MODE with the mode's custom_mode, resent until the
                             HEARTBEAT reports it
    WinchCommand             MAV_CMD_DO_WINCH to the winch (component 169) through the flight
                             controller, resent (confirmation + 1: the winch does it once) until
                             its COMMAND_ACK; a refusal is logged in /events
A newer command of another kind of target replaces an unconfirmed one (an attitude target
selects attitude mode, an altitude target or mode change another), so a late resend cannot
undo it.

What the vehicle was told, whoever told it: the active reference is the one the flight
controller reports (ATTITUDE_TARGET, logged on /controller; the live /truth records carry the
latest). Other stations (a person's MAVProxy or QGroundControl on --station-port) may command
too; the latest command wins, component by component: the scenario's actions change only what
they name, so a station's beta_r holds until the scenario next sets beta_r. What another
station changed is an event (/events, source "station", and the summary's station_events): a
reference the flight controller reports that no command of this run's explains (in a mode
whose reference is the station's target, attitude), a parameter whose PARAM_VALUE arrives
unasked with a new value (the flight controller announces every change; the SITL announces the
SIM_* changed through the flight controller), a mode change (HEARTBEAT), and a scenario action
that replaces a station's value.
"""

from __future__ import annotations

import math
import select
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from flight_controller.modes import ATTITUDE, MODES
from flight_controller.position_targets import Y_IGNORE, Z_IGNORE, Z_ONLY
from mavlink_io import conventions
from mavlink_io.conventions import model_direction_deg
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.identity import (
    FC_COMPONENT_ID,
    ROTOR_NAMES,
    SITL_COMPONENT_ID,
    SYSTEM_ID,
    TETHER_TENSION_NAME,
)
from mavlink_io.step_clock import StepClock
from sitl.winch_link import WINCH_ACTIONS

from .actions import (
    ACTIONS,
    AltitudeTarget,
    LateralTarget,
    ModeChange,
    Parameter,
    Reference,
    WinchCommand,
    winch_command,
)
from .flight_log import FlightLog, json_bytes, wire_record
from .scene import SCENE, TRANSFORMS, Scene
from .tlog import TelemetryLog

RESEND_S = 0.5
KEPT_EVENTS = 500  # status texts and station events kept for the summary (the latest)
SCENE_INTERVAL_S = 0.5
ECHO_TOLERANCE = {"attitude": math.radians(0.01), "param": 1e-4, "altitude": 1e-5,
                  "lateral": 1e-5, "mode": 0.0}
MODE_KINDS = ("altitude", "lateral", "mode")  # commands that leave attitude mode
WINCH_ACTION_IDS = {name: number for number, name in WINCH_ACTIONS.items()}
WINCH_VALUES = {"WINCH_L": "winch_length_m", "WINCH_V": "winch_speed_m_s",
                "WINCH_T": "winch_tension_n", "WINCH_P": "winch_power_w",
                "WINCH_E": "winch_energy_j", "TETHER_ON": "tether_attached"}
Y_ONLY = (Z_ONLY | Z_IGNORE) & ~Y_IGNORE  # SET_POSITION_TARGET_LOCAL_NED with only y set
REFERENCE_NAMES = ("xi_ref_deg", "beta_ref_deg", "chi_ref_deg")
IGNORE_RATES_AND_THRUST = (mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                           | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                           | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
                           | mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE)


@dataclass
class Pending:
    """A command not yet confirmed by its echo."""

    kind: str  # "attitude", "param", "altitude" or "mode"
    target: str  # "fc" or "sitl"
    name: str
    value: float | list
    sent_wall: float = 0.0
    sends: int = 0


@dataclass
class Counters:
    truth_samples: int = 0
    estimate_samples: int = 0
    resends: int = 0
    # the latest of each, in fixed memory (the log's /events keeps them all)
    statustexts: deque = field(default_factory=lambda: deque(maxlen=KEPT_EVENTS))
    station_events: deque = field(default_factory=lambda: deque(maxlen=KEPT_EVENTS))


class ScriptedStation:
    def __init__(self, log: FlightLog, scene: Scene, gcs: MavlinkEndpoint,
                 truth: MavlinkEndpoint, reference_deg: list[float], wind_speed: float,
                 wind_direction_deg: float, record_interval_s: float = 0.1,
                 tlog: TelemetryLog | None = None):
        self.log, self.scene, self.gcs, self.truth_link = log, scene, gcs, truth
        self.tlog = tlog
        self.reference_deg = list(reference_deg)  # [xi_r, beta_r, chi_r]
        self.wind_speed, self.wind_direction = wind_speed, wind_direction_deg
        self.t_s = 0.0
        self.truth: dict = {}
        self.values: dict[str, float] = {}
        self.estimate: dict[str, float] = {}  # the flight controller's latest ATTITUDE, deg
        self.active_reference_deg: list[float] | None = None  # its ATTITUDE_TARGET echo
        self.fc_address = None
        self.sitl_address = None
        self.pending: list[Pending] = []
        self.counters = Counters()
        self.active_deg: list[float] | None = None  # the reference the FC reports
        self.reference_confirmed = False  # the FC has echoed this run's first reference
        self.custom_mode: int | None = None  # the FC's mode (HEARTBEAT)
        self.altitude_target_m = math.nan  # the FC's POSITION_TARGET_LOCAL_NED echo
        self.commanded_mode: int | None = None  # the mode this run's latest command selects
        self.parameters: dict[str, float] = {}  # last known values, by MAVLink name
        self.by_station: dict[str, float] = {}  # what another station set, not yet replaced
        self.record_interval_s = record_interval_s
        self._next_record = 0.0
        self._next_scene = 0.0
        self.clock = gcs.clock = truth.clock = StepClock()  # per poll, by stage

    # --- receiving ------------------------------------------------------------------------
    def poll(self, timeout_s: float) -> None:
        """Handles everything that arrived within timeout_s (on either link)."""
        clock = self.clock
        select.select([self.gcs.sock, self.truth_link.sock], [], [], timeout_s)
        for msg, address, _ in self.truth_link.receive(0.0):
            self.sitl_address = address
            self._log_frame("truth", "rx", msg)
            clock.lap("log")
            self._on_truth(msg)
            clock.lap("handle")
        for msg, address, _ in self.gcs.receive(0.0):
            if msg.get_srcSystem() == SYSTEM_ID and msg.get_srcComponent() == FC_COMPONENT_ID:
                self.fc_address = address
            self._log_frame("gcs", "rx", msg)
            clock.lap("log")
            self._on_fc(msg)
            clock.lap("handle")
        self._resend_due()
        clock.lap("handle")
        clock.step()

    @property
    def t_ns(self) -> int:
        return int(round(self.t_s * 1e9))

    def _log_frame(self, link: str, direction: str, msg) -> None:
        t_ns = self.t_ns
        frame = bytes(msg.get_msgbuf())
        self.log.write(f"/mavlink/raw/{link}/{direction}", t_ns, frame, encoding="mavlink")
        if link == "gcs" and self.tlog is not None:
            self.tlog.write(self.t_s, frame)
        self.log.write(f"/mavlink/{link}/{direction}/{msg.get_type()}", t_ns,
                       json_bytes(wire_record(msg)))

    def _on_truth(self, msg) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            self.t_s = max(self.t_s, msg.time_boot_ms * 1e-3)
            xi, beta, chi = conventions.model_from_euler(msg.roll, msg.pitch, msg.yaw)
            self.truth.update(xi_deg=math.degrees(xi), beta_deg=math.degrees(beta),
                              chi_deg=math.degrees(chi))
            if "x_c_m" in self.truth and "tension_n" in self.truth and \
                    self.t_s >= self._next_record - 1e-9:
                self._next_record = self.t_s + self.record_interval_s
                self._emit_truth()
        elif kind == "LOCAL_POSITION_NED":
            x, y, z = conventions.from_ned((msg.x, msg.y, msg.z))
            vx, vy, vz = conventions.from_ned((msg.vx, msg.vy, msg.vz))
            self.truth.update(x_c_m=float(x), y_c_m=float(y), z_c_m=float(z),
                              vx_m_s=float(vx), vy_m_s=float(vy), vz_m_s=float(vz))
        elif kind == "NAMED_VALUE_FLOAT":
            self._on_value(mavlink_text(msg.name), float(msg.value))
        elif kind == "PARAM_VALUE":
            self._parameter_echo(mavlink_text(msg.param_id), float(msg.param_value))
        elif kind == "STATUSTEXT":
            self._statustext("sitl", msg)

    def _on_value(self, name: str, value: float) -> None:
        self.values[name] = value
        if name == TETHER_TENSION_NAME:
            self.truth["tension_n"] = value
        elif name[:1] == "U" and name[1:].isdigit():
            self.truth[f"u{name[1:]}_nm"] = value
        elif name in WINCH_VALUES:
            self.truth[WINCH_VALUES[name]] = value
        else:
            for prefix, key in (("OMEGA_", "omega_{}_rad_s"), ("THRUST_", "thrust_{}_n"),
                                ("MU_", "mu_{}")):
                if name.startswith(prefix) and name[len(prefix):] in ROTOR_NAMES:
                    self.truth[key.format(name[len(prefix):])] = value

    def _emit_truth(self) -> None:
        record = dict(self.truth)
        record["t_s"] = self.t_s
        beta_ref = (self.active_deg or self.reference_deg)[1]  # the latest the FC reported
        record["beta_ref_deg"] = beta_ref
        record["beta_error_deg"] = record["beta_deg"] - beta_ref
        record["wind_speed_m_per_s"] = self.wind_speed
        record["z_target_m"] = self.altitude_target_m
        record["z_error_m"] = record.get("z_c_m", math.nan) - self.altitude_target_m
        self.log.record("/truth", self.t_ns, record)
        self.counters.truth_samples += 1
        if self.t_s >= self._next_scene:
            self._next_scene = self.t_s + SCENE_INTERVAL_S
            self.log.record("/scene/transforms", self.t_ns,
                            self.scene.transforms(self.t_s, record), schema=TRANSFORMS)
            self.log.record("/scene/vehicle", self.t_ns, self.scene.update(self.t_s, record),
                            schema=SCENE)

    def _on_fc(self, msg) -> None:
        kind = msg.get_type()
        if kind == "ATTITUDE":
            xi, beta, chi = conventions.model_from_euler(msg.roll, msg.pitch, msg.yaw)
            self.estimate = {"xi_deg": math.degrees(xi), "beta_deg": math.degrees(beta),
                             "chi_deg": math.degrees(chi)}
            self.log.record("/estimate", self.t_ns, {"t_s": msg.time_boot_ms * 1e-3,
                                                     **self.estimate})
            self.counters.estimate_samples += 1
        elif kind == "ATTITUDE_TARGET":
            roll, pitch, yaw = conventions.euler_from_quaternion(msg.q)
            active = [math.degrees(a) for a in conventions.model_from_euler(roll, pitch, yaw)]
            self.active_reference_deg = active
            self.log.record("/controller", self.t_ns, {
                "t_s": msg.time_boot_ms * 1e-3, "xi_ref_deg": active[0],
                "beta_ref_deg": active[1], "chi_ref_deg": active[2]})
            if self._confirm("fc", "attitude", active):
                self.reference_confirmed = True
            self._watch_reference(active)
            self.active_deg = active
        elif kind == "NAMED_VALUE_FLOAT":
            self.log.record("/controller", self.t_ns, {
                "t_s": msg.time_boot_ms * 1e-3, mavlink_text(msg.name): float(msg.value)})
        elif kind == "PARAM_VALUE":
            self._parameter_echo(mavlink_text(msg.param_id), float(msg.param_value))
        elif kind == "STATUSTEXT":
            self._statustext("fc", msg)
        elif kind == "HEARTBEAT" and msg.get_srcComponent() == FC_COMPONENT_ID:
            self._watch_mode(msg.custom_mode)
            self._confirm("fc", "mode", msg.custom_mode)
            if msg.custom_mode == ATTITUDE.custom_mode:
                self.altitude_target_m = math.nan  # no altitude target is flown
        elif kind == "COMMAND_ACK" and msg.command == mavlink.MAV_CMD_DO_WINCH:
            self._winch_answer(msg.result)
        elif kind == "POSITION_TARGET_LOCAL_NED":
            self._altitude_echo(-float(msg.z))
            if not msg.type_mask & Y_IGNORE:
                self._confirm("fc", "lateral", float(msg.y))

    # --- what other stations did ------------------------------------------------------------
    def _station_event(self, what: str, **details) -> None:
        event = {"t_s": self.t_s, "what": what, **details}
        self.counters.station_events.append(event)
        self.log.record("/events", self.t_ns, {**event, "source": "station"})

    def _watch_reference(self, active: list[float]) -> None:
        """A reported reference no command of this run's explains: another station's target."""
        if (not self.reference_confirmed or self.custom_mode not in (None, ATTITUDE.custom_mode)
                or any(p.kind == "attitude" for p in self.pending)):
            return
        moved = [i for i in range(3) if abs(active[i] - self.reference_deg[i]) > 0.01]
        if not moved:
            return
        for i in moved:
            self.by_station[REFERENCE_NAMES[i]] = active[i]
        self.reference_deg = list(active)  # the target now; the scenario's next action merges
        self._station_event("reference set by another station: " + ", ".join(
            f"{REFERENCE_NAMES[i][:-8]}_r {active[i]:.2f} deg" for i in moved),
            reference_deg=list(active))

    def _watch_mode(self, custom_mode: int) -> None:
        if self.custom_mode is not None and custom_mode not in (self.custom_mode,
                                                                self.commanded_mode):
            mode = next((m.name for m in MODES.values() if m.custom_mode == custom_mode),
                        f"custom mode {custom_mode}")
            self._station_event(f"mode {mode}", mode=mode)
        self.custom_mode = custom_mode

    def _altitude_echo(self, altitude_m: float) -> None:
        """The FC's active altitude target: confirms the pending one if it agrees, or if it is a
        new target (an unreachable one is flown at the nearest reachable altitude)."""
        new = not abs(altitude_m - self.altitude_target_m) <= 1e-3
        self.altitude_target_m = altitude_m
        if not self._confirm("fc", "altitude", altitude_m) and new:
            self.pending = [p for p in self.pending if p.kind != "altitude"]

    def _parameter_echo(self, name: str, value: float) -> None:
        """A PARAM_VALUE: the echo of this run's command, or news of another station's."""
        if self._confirm(None, name, value):
            self.parameters[name] = value
            return
        before = self.parameters.get(name)
        if before is not None and abs(before - value) <= ECHO_TOLERANCE["param"] * max(
                1.0, abs(value)):
            return  # a repeated echo, nothing changed
        self.parameters[name] = value
        self.by_station[name] = value
        if name == "SIM_WIND_SPD":
            self.wind_speed = value  # recorded beside the truth
        elif name == "SIM_WIND_DIR":
            self.wind_direction = model_direction_deg(value)
        was = "" if before is None else f" (was {before:g})"
        self._station_event(f"{name} = {value:g} set by another station{was}", parameter=name,
                            value=value, was=before)

    def _statustext(self, source: str, msg) -> None:
        text = mavlink_text(msg.text)
        self.counters.statustexts.append(f"{source} t={self.t_s:.2f}: {text}")
        self.log.record("/events", self.t_ns, {"t_s": self.t_s, "source": source,
                                               "statustext": text})

    # --- sending --------------------------------------------------------------------------
    def apply(self, changes: dict, t_action_s: float) -> None:
        """Sends the commands for one scenario action (none: the current reference). Only what
        the action names changes: the other components of the reference stay as they are
        (another station's included)."""
        overrides = self._overrides(changes)
        event = {"t_s": self.t_s, "action_t_s": t_action_s, "changes": changes}
        self.log.record("/events", self.t_ns, {**event, **({"overrides": overrides}
                                                           if overrides else {})})
        if overrides:
            self._station_event(f"the scenario's action at {t_action_s:g} s replaces "
                                + ", ".join(f"{k} {v:g}" for k, v in overrides.items())
                                + " set by another station", overrides=overrides)
        reference_changed = not changes
        for key, value in changes.items():
            command = ACTIONS[key].chain
            if key == "wind_speed_m_per_s":
                self.wind_speed = value  # recorded beside the truth
            elif key == "wind_direction_deg":
                self.wind_direction = value
            self._note_mode(command, value)
            if isinstance(command, Reference):
                self.reference_deg[command.index] = value
                reference_changed = True
            elif isinstance(command, AltitudeTarget):
                self._queue(Pending("altitude", "fc", "altitude", float(value)))
            elif isinstance(command, LateralTarget):
                self._queue(Pending("lateral", "fc", "lateral", float(value)))
            elif isinstance(command, ModeChange):
                self._queue(Pending("mode", "fc", "mode", MODES[value].custom_mode))
            elif isinstance(command, Parameter):
                self._queue(Pending("param", command.target, command.name,
                                    command.to_param(value)))
        command = winch_command(changes)
        if command is not None:
            self._queue(Pending("winch", "fc", "winch", command))
        if reference_changed:
            self.commanded_mode = ATTITUDE.custom_mode
            self._queue(Pending("attitude", "fc", "attitude", list(self.reference_deg)))

    def _note_mode(self, command, value) -> None:
        """The mode a command selects (the latest kind of target chooses it), so that the
        HEARTBEAT's change is not taken for another station's."""
        selects = {Reference: "attitude", AltitudeTarget: "altitude", LateralTarget: "position"}
        name = value if isinstance(command, ModeChange) else selects.get(type(command))
        if name is not None:
            self.commanded_mode = MODES[name].custom_mode

    def _overrides(self, changes: dict) -> dict:
        """Which of another station's values this action replaces (and forgets them)."""
        replaced = {}
        for key in changes:
            command = ACTIONS[key].chain
            if isinstance(command, (AltitudeTarget, LateralTarget, ModeChange, WinchCommand)):
                continue
            name = (REFERENCE_NAMES[command.index] if isinstance(command, Reference)
                    else command.name)
            if name in self.by_station:
                replaced[name] = self.by_station.pop(name)
        return replaced

    def _queue(self, command: Pending) -> None:
        superseded = MODE_KINDS if command.kind == "attitude" else (
            ("attitude",) if command.kind in MODE_KINDS else ())
        self.pending = [p for p in self.pending
                        if (p.target, p.name) != (command.target, command.name)
                        and p.kind not in superseded]
        self.pending.append(command)
        self._send(command)

    def _send(self, command: Pending) -> None:
        link = self.gcs if command.target == "fc" else self.truth_link
        address = self.fc_address if command.target == "fc" else self.sitl_address
        if address is None:
            return  # not heard from yet: _resend_due tries again
        if command.kind in MODE_KINDS:
            msg = self._mode_message(link, command)
        elif command.kind == "winch":
            action, length, rate = command.value
            msg = link.mav.command_long_encode(SYSTEM_ID, mavlink.MAV_COMP_ID_WINCH,
                                               mavlink.MAV_CMD_DO_WINCH, min(command.sends, 255),
                                               1, WINCH_ACTION_IDS[action], length, rate, 0, 0, 0)
        elif command.kind == "attitude":
            xi, beta, chi = (math.radians(v) for v in command.value)
            q = conventions.quaternion_from_euler(*conventions.euler_from_model(xi, beta, chi))
            msg = link.mav.set_attitude_target_encode(int(self.t_s * 1000) & 0xFFFFFFFF,
                                                      SYSTEM_ID, FC_COMPONENT_ID,
                                                      IGNORE_RATES_AND_THRUST,
                                                      [float(c) for c in q], 0.0, 0.0, 0.0, 0.0)
        else:
            component = FC_COMPONENT_ID if command.target == "fc" else SITL_COMPONENT_ID
            msg = link.mav.param_set_encode(SYSTEM_ID, component, command.name.encode(),
                                            float(command.value),
                                            mavlink.MAV_PARAM_TYPE_REAL32)
        link.send(msg, address)
        self._log_frame("gcs" if command.target == "fc" else "truth", "tx", msg)
        if command.sends:
            self.counters.resends += 1
        command.sends += 1
        command.sent_wall = time.monotonic()

    def _mode_message(self, link, command: Pending):
        if command.kind in ("altitude", "lateral"):
            altitude = command.kind == "altitude"
            return link.mav.set_position_target_local_ned_encode(
                int(self.t_s * 1000) & 0xFFFFFFFF, SYSTEM_ID, FC_COMPONENT_ID,
                mavlink.MAV_FRAME_LOCAL_NED, Z_ONLY if altitude else Y_ONLY, 0.0,
                0.0 if altitude else command.value, -command.value if altitude else 0.0, 0.0,
                0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return link.mav.command_long_encode(SYSTEM_ID, FC_COMPONENT_ID,
                                            mavlink.MAV_CMD_DO_SET_MODE, 0,
                                            mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                            command.value, 0, 0, 0, 0, 0)

    def _winch_answer(self, result: int) -> None:
        """The winch's COMMAND_ACK ends the winch command's resends; a refusal is an event."""
        pending = [p for p in self.pending if p.kind == "winch"]
        if not pending:
            return
        self.pending.remove(pending[0])
        if result != mavlink.MAV_RESULT_ACCEPTED:
            self.log.record("/events", self.t_ns, {"t_s": self.t_s, "source": "winch",
                                                   "refused": list(pending[0].value),
                                                   "result": int(result)})

    def _resend_due(self) -> None:
        now = time.monotonic()
        for command in self.pending:
            if now - command.sent_wall >= RESEND_S:
                self._send(command)

    def _confirm(self, target: str | None, name: str, echoed) -> bool:
        """Removes the pending command the echo agrees with; True if there was one. A
        parameter's echo confirms it from either link (target None): the flight controller
        also announces the SITL's SIM_* changes."""
        for command in list(self.pending):
            if command.name != name or target not in (None, command.target):
                continue
            expected = np.radians(command.value) if command.kind == "attitude" else command.value
            got = np.radians(echoed) if command.kind == "attitude" else echoed
            if np.all(np.abs(np.asarray(expected) - np.asarray(got))
                      <= ECHO_TOLERANCE[command.kind] * np.maximum(1.0, np.abs(expected))):
                self.pending.remove(command)
                return True
        return False

    def request_rates(self, rates_hz: dict[int, float]) -> None:
        """SET_MESSAGE_INTERVAL on the flight controller (e.g. the estimate at 100 Hz)."""
        if self.fc_address is None:
            return
        for msg_id, hz in rates_hz.items():
            msg = self.gcs.mav.command_long_encode(SYSTEM_ID, FC_COMPONENT_ID,
                                                   mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                   msg_id, 1e6 / hz, 0, 0, 0, 0, 0)
            self.gcs.send(msg, self.fc_address)
            self._log_frame("gcs", "tx", msg)

    def heartbeat(self) -> None:
        """The station's own 1 Hz heartbeat (the flight controller's link-loss detection)."""
        for link, address in ((self.gcs, self.fc_address), (self.truth_link, self.sitl_address)):
            if address is not None:
                msg = link.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                                0, 0, mavlink.MAV_STATE_ACTIVE)
                link.send(msg, address)
                self._log_frame("gcs" if link is self.gcs else "truth", "tx", msg)
