"""The flight-controller process: HIL sensors in, navigation EKF, the paper's PI braking loops,
HIL_ACTUATOR_CONTROLS out, and a MAVLink face for ground stations.

The flight controller's clock is the last HIL_SENSOR time_usec (the SITL owns time). Control
starts once the EKF has settled (attitude 1-sigma below 0.1 deg on every axis, or after
SETTLE_LIMIT_S at the latest); until then the brakes hold their initial (trim) values, so the
filter's start-up transient never reaches the vehicle. The initial brakes are --initial-brakes
if given, else the trim's steady braking the SITL tells on the HIL link (TRIM_U1..TRIM_U4,
before its first sensors); without either it warns and starts with the brakes released.

Sensor loss (the documented safe state): with no HIL_SENSOR for sensor_timeout_s (wall) the
flight controller says so by STATUSTEXT and, having nothing to answer, stops commanding; the
SITL then releases the brakes after its lockstep timeout (braking released = the rotors simply
autorotate, the vehicle's passive state). When sensors return after a gap of more than
SENSOR_GAP_S of simulated time the estimator is restarted and the controller holds its last
torques until the filter has settled again, then resumes from its integrators.

Sensor faults (sensor_health.py): a stuck or silent magnetometer, barometer or GPS is left out
of the filter until it is healthy again (the attitude rests on the others); a stuck or silent
IMU leaves nothing to propagate on, so the torques are held and, once it is back, the estimator
restarts and control resumes when it has settled. Each transition is reported by STATUSTEXT.
HIL_SENSOR is answered with the controls for its time_usec: the first sample and each control
tick's after the tick, with a HIL_NEXT naming the next tick (batched lockstep), or with
`batched_lockstep` off every sample, before the filter runs on it (docs/interfaces.md,
Lockstep); a resent (duplicate) sample gets the same answer again, or is passed over, without
touching the filter or the integrators; time going backwards means
the SITL restarted, so the filter and the integrators are reset. The controller runs at its own
rate (100 Hz by default) on the estimate, holding its torques between updates.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from mavlink_io import conventions
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.hil import encode_controls, next_tick
from mavlink_io.histogram import LatencyHistogram
from mavlink_io.identity import (
    FC_COMPONENT_ID,
    GCS_PORTS,
    HIL_PORT,
    HOME,
    LOOPBACK,
    ROTOR_RPM_NAMES,
    SITL_COMPONENT_ID,
    SPIN_S,
    SYSTEM_ID,
    TETHER_TENSION_NAME,
    TRIM_BRAKE_NAMES,
)
from mavlink_io.sensors import BY_NAME, HIL_SENSOR_SPECS
from mavlink_io.step_clock import StepClock

from .attitude import AttitudeGains
from .autopilot import Autopilot
from .estimator import EstimatorParams, NavigationEkf
from .gcs_face import GroundStationFace
from .modes import Estimate
from .sensor_health import SensorHealth
from .sim_relay import SimRelay
from .sitl_commands import SitlCommands

SETTLE_LIMIT_S = 30.0  # simulated seconds after the filter starts: control even if unsettled
SPIN_STREAK = 10  # quick sensor arrivals in a row that mean the lockstep runs flat out
SERVICE_S = 0.001  # stations are served this often: telemetry rates are wall-clock anyway
MAX_PROPAGATE_S = 0.02  # the filter predicts at least this often, whatever the sensor rates
SENSOR_GAP_S = 0.25  # a jump in sensor time larger than this restarts the estimator


@dataclass(frozen=True)
class FcOptions:
    sitl_port: int = HIL_PORT  # final values: the command line applies --instance
    host: str = LOOPBACK
    gcs_ports: tuple = GCS_PORTS
    control_rate_hz: float = 100.0
    beta_ref_deg: float = 4.5
    armed: bool = True
    home: tuple = HOME
    initial_brakes_nm: tuple | None = None  # (u_1, u_3 = u_4): integrators start there
    duration_s: float | None = None  # stop after this much simulated time (None: until told)
    idle_exit_s: float | None = None  # stop after this long without sensors, once started
    param_file: str | None = None  # where MAV_CMD_PREFLIGHT_STORAGE saves the parameters
    gcs_timeout_s: float = 5.0  # ground station silent this long (wall) = link lost
    signing_key: bytes | None = None  # MAVLink 2 signing on the ground-station link
    sensor_timeout_s: float = 0.5  # no HIL_SENSOR this long (wall) = sensors lost
    system_id: int = SYSTEM_ID  # 1 + instance unless given
    failure_injection: bool = True  # SYS_FAILURE_EN: a simulator is for injecting failures
    batched_lockstep: bool = True  # answer the control ticks' samples only (HIL_NEXT, above)


CHECKED_FIELDS = tuple(f for spec in HIL_SENSOR_SPECS for f in spec.watched)


def _finite_sensor(msg) -> bool:
    return all(math.isfinite(getattr(msg, name)) for name in CHECKED_FIELDS)


class FlightController:
    def __init__(self, options: FcOptions, gains: AttitudeGains = AttitudeGains(),
                 estimator: EstimatorParams = EstimatorParams()):
        self.options, self.estimator_params = options, estimator
        self.hil = MavlinkEndpoint(remote=(options.host, options.sitl_port),
                                   bind_host=options.host, system_id=options.system_id,
                                   component_id=FC_COMPONENT_ID)
        self.autopilot = Autopilot({"attitude": gains}, options.control_rate_hz,
                                   (0.0, math.radians(options.beta_ref_deg), 0.0))
        self.clock = self.hil.clock = StepClock()  # per HIL_SENSOR, by stage
        self.relay = SimRelay(self.hil)
        self.sitl_commands = SitlCommands(self.hil)
        self.face = GroundStationFace(self, options, self.relay, self.sitl_commands)
        self.trim_brakes_nm: list[float | None] = [None] * 4  # as the SITL tells them
        self.warnings: list[str] = []  # said once each, on stderr and by STATUSTEXT
        self.armed = options.armed
        self.gps_report = None  # the last HIL_GPS, for GPS_RAW_INT
        self.rotor_rpm: list[float] | None = None  # the generators' tachometers, rpm
        self.tether_tension_n: float | None = None  # the load cell at C
        self.foreign_hil_frames = 0
        self.sensors_lost = False
        self.sensor_losses = 0
        self.estimator_restarts = 0
        self.rejected_sensor_frames = 0  # HIL_SENSOR with a non-finite reading
        self._stop = False
        self._quick_sensors = 0  # HIL_SENSORs in a row that came within SPIN_S of the last
        self.reset()

    def reset(self) -> None:
        self.ekf = NavigationEkf(self.estimator_params)
        self.health = SensorHealth()
        self._last_imu_usec: int | None = None
        self.autopilot.reset(self._initial_brakes())
        self.controlling = False
        self.time_usec: int | None = None
        self.ekf_start_usec: int | None = None
        self.reply: list | None = None  # the last answer, sent again to a resent sample
        self.replied_usec: int | None = None  # the sample it answered
        self.window_usec: int | None = None  # batched: the first sample after that answer
        self.next_control_usec: int | None = None  # the next control tick (from the first
        # sample on: the next multiple of the control period after it)
        self.last_gps = None
        self.control_periods = LatencyHistogram()  # wall-clock s between control updates
        self._last_control_wall: float | None = None
        self.control_sim_periods: dict[int, int] = {}  # simulated us between updates: count
        self._last_control_usec: int | None = None

    def _initial_brakes(self) -> np.ndarray | None:
        """--initial-brakes, else the SITL's trim once it has told all four, else None."""
        brakes = self.options.initial_brakes_nm
        if brakes is None:
            trim = self.trim_brakes_nm
            return None if None in trim else np.array(trim)
        u1, u_lateral = brakes
        return np.array([u1, 0.0, u_lateral, u_lateral])

    def _trim_brake(self, name: str, value: float) -> None:
        """TRIM_Ui from the SITL: once all four are known, the integrators start there."""
        index = TRIM_BRAKE_NAMES.index(name)
        known = None not in self.trim_brakes_nm
        self.trim_brakes_nm[index] = value
        if known or None in self.trim_brakes_nm:
            return
        if self.options.initial_brakes_nm is None:
            if not self.controlling:
                self.autopilot.reset(self._initial_brakes())
        elif np.max(np.abs(self._initial_brakes() - self.trim_brakes_nm)) > 0.005:
            self.warn("--initial-brakes differ from the SITL's trim "
                      f"({', '.join(f'{u:.3f}' for u in self.trim_brakes_nm)} Nm)",
                      "FC: --initial-brakes differ from the trim")

    def warn(self, text: str, statustext: str) -> None:
        """Once: on stderr, and to the stations as a STATUSTEXT (at most 50 characters)."""
        if text in self.warnings:
            return
        self.warnings.append(text)
        try:
            print(f"autogyro-fc: warning: {text}", file=sys.stderr, flush=True)
        except (BrokenPipeError, ValueError):
            pass
        self.face.statustext(statustext)

    @property
    def u(self) -> np.ndarray:
        """The braking torques u_1..u_4 now commanded (held between control updates)."""
        return self.autopilot.u

    # --- the loop -------------------------------------------------------------------------
    def stop(self, *_args) -> None:
        self._stop = True

    def run(self) -> None:
        next_beat = next_service = 0.0
        last_sensor_wall = None
        while not self._stop:
            now = time.monotonic()
            if now >= next_beat:
                self.hil.send(self.hil.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_GENERIC, mavlink.MAV_AUTOPILOT_GENERIC, 0, 0,
                    mavlink.MAV_STATE_ACTIVE))
                next_beat = now + 1.0
            sensors = False
            for msg, address, _ in self.hil.receive(0.05, spin_s=self._spin_s()):
                if address != self.hil.remote:
                    self.foreign_hil_frames += 1  # only the SITL speaks on the HIL link
                    continue
                sensors = sensors or msg.get_type() == "HIL_SENSOR"
                self._on_hil(msg)
            if sensors:  # counted per arrival, not per sample: a batch's samples come at once
                now = time.monotonic()
                quick = last_sensor_wall is not None and now - last_sensor_wall < SPIN_S
                self._quick_sensors = self._quick_sensors + 1 if quick else 0
                last_sensor_wall = now
            if now >= next_service:  # the stations' side, at most every SERVICE_S (wall)
                next_service = now + SERVICE_S
                if last_sensor_wall is not None:
                    self.relay.service()  # the SITL is there: learn its SIM_* parameters
                self.face.service(self.sim_time_s)
                self._watch_sensors(last_sensor_wall)
            self.clock.lap("stations")
            if self._done(last_sensor_wall):
                break

    def _spin_s(self) -> float:
        """Spin for the next sensors only in a run as fast as the lockstep goes: once the last
        SPIN_STREAK arrivals of sensors all came within SPIN_S of each other. A paced run (its
        slices of a few steps, then a pause) never gets there and sleeps, leaving the core
        free."""
        return SPIN_S if self._quick_sensors >= SPIN_STREAK else 0.0

    def _on_hil(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HIL_SENSOR":
            self.on_sensor(msg)
        elif kind == "HIL_GPS":
            self.last_gps = self.gps_report = msg
        elif kind == "NAMED_VALUE_FLOAT":
            self._instrument(mavlink_text(msg.name), float(msg.value))
        elif kind == "STATUSTEXT":
            self.face.forward_statustext(msg)
        elif kind == "PARAM_VALUE" and msg.get_srcComponent() == SITL_COMPONENT_ID:
            self.face.relayed_value(*self.relay.on_value(msg))
        elif kind == "WINCH_STATUS":
            self.sitl_commands.on_status(msg)
        elif kind == "COMMAND_ACK":
            self.face.sitl_answer(msg)

    def _watch_sensors(self, last_sensor_wall) -> None:
        if last_sensor_wall is None or self.sensors_lost:
            return
        silent = time.monotonic() - last_sensor_wall
        if silent > self.options.sensor_timeout_s:
            self.sensors_lost = True
            self.sensor_losses += 1
            self.face.statustext(f"FC: sensors lost at t = {self.sim_time_s:.1f} s, "
                                 f"not commanding")

    def _instrument(self, name: str, value: float) -> None:
        if name in TRIM_BRAKE_NAMES:
            if math.isfinite(value) and -1.0 <= value <= 0.0:
                self._trim_brake(name, value)
        elif name == TETHER_TENSION_NAME:
            self.tether_tension_n = value
        elif name in ROTOR_RPM_NAMES:
            rpm = self.rotor_rpm or [0.0] * 4
            rpm[ROTOR_RPM_NAMES.index(name)] = value
            self.rotor_rpm = rpm

    def _done(self, last_sensor_wall) -> bool:
        opts = self.options
        if opts.duration_s is not None and self.sim_time_s >= opts.duration_s - 1e-9:
            return True
        return (opts.idle_exit_s is not None and last_sensor_wall is not None
                and time.monotonic() - last_sensor_wall > opts.idle_exit_s)

    @property
    def sim_time_s(self) -> float:
        return 0.0 if self.time_usec is None else self.time_usec * 1e-6

    # --- one sensor sample ------------------------------------------------------------------
    def on_sensor(self, msg) -> None:
        t = int(msg.time_usec)
        if self._resent(t):
            return
        if self.time_usec is None and self._initial_brakes() is None:
            self.warn("no trim brakes (the SITL told none and no --initial-brakes was given): "
                      "the integrators start released, expect a transient",
                      "FC: no trim brakes, starting released")
        if self.sensors_lost:
            self.sensors_lost = False
            self.face.statustext(f"FC: sensors back at t = {t * 1e-6:.1f} s")
        if self.time_usec is not None and t < self.time_usec:
            self.face.statustext("FC: sensor time went backwards, filter reset")
            self.reset()
        elif self.time_usec is not None and (t - self.time_usec) * 1e-6 > SENSOR_GAP_S:
            self._restart_estimator((t - self.time_usec) * 1e-6)
        if self.replied_usec == self.time_usec:
            self.window_usec = t
        self.time_usec = t
        clock = self.clock
        clock.lap("other messages")
        batched = self.options.batched_lockstep
        if not batched:
            self._answer(t)
            clock.lap("reply")
        if _finite_sensor(msg):
            self._observe(msg, t * 1e-6)
            clock.lap("sensor health")
            self._estimate(msg, t)
            clock.lap("estimator")
        else:  # a broken reading never reaches the filter; the step is still answered
            self.rejected_sensor_frames += 1
        if self.controlling and not self.health.healthy("imu"):
            self.controlling = False  # nothing to propagate on: hold the torques
        if not self.controlling and self._ready_to_control(t):
            self.controlling = True
            self.face.statustext(f"FC: estimator settled at t = {t * 1e-6:.1f} s, control on")
        first = self.next_control_usec is None  # the first sample is no tick
        tick = not first and t >= self.next_control_usec
        if tick and self.controlling:
            self._control()
        if first or tick:
            self._schedule_next_tick(t)
        clock.lap("control")
        if batched and (first or tick):  # the first answer: the initial brakes, as sample by
            self._answer(t, next_tick(self.hil.mav, t, self.next_control_usec))  # sample
            clock.lap("reply")
        clock.step()

    def _schedule_next_tick(self, t_usec: int) -> None:
        """The ticks keep to the control period's grid (100 Hz on average: 8 or 12 ms apart on
        the 4 ms samples), whether the control law is on or not, so they fall on the same
        samples however control started (batched lockstep announces them)."""
        period = int(round(1e6 / self.autopilot.rate_hz))
        self.next_control_usec = (t_usec // period + 1) * period

    def _resent(self, t: int) -> bool:
        """A sample seen before: the SITL resends what it has no answer to. The answered one
        gets the same answer again; the others of a resent batch are passed over. Neither
        touches the filter or the integrators."""
        if self.time_usec is None or t > self.time_usec:
            return False
        if t == self.replied_usec and self.reply is not None:
            self._send_reply()
            return True
        if t == self.time_usec:  # no tick's, yet the SITL waits for it (out of step after a
            self._answer(t, next_tick(self.hil.mav, t, self.next_control_usec))  # lockstep
            return True  # loss): answered now, with the tick that brings it back in step
        window = self.time_usec if self.window_usec is None else self.window_usec
        return window <= t

    def _answer(self, t_usec: int, *before) -> None:
        """The answer to the sample of t_usec, with the torques of the last control tick.
        Sample by sample it goes out before the filter and the control law work on the sample:
        the SITL integrates while they run, and a tick's new torques go out with the next
        answer. Batched, only a tick's sample is answered, after its tick, with the HIL_NEXT
        that names the next (docs/interfaces.md, Lockstep: the flight controller's side)."""
        brakes = self.u if self.armed else np.zeros(4)
        self.reply = [*before, encode_controls(self.hil.mav, t_usec, brakes, armed=self.armed)]
        self.replied_usec = t_usec
        self._send_reply()

    def _send_reply(self) -> None:
        if len(self.reply) == 1:
            self.hil.send(self.reply[0])
        elif self.hil.remote is not None:  # one datagram: HIL_NEXT, then the answer
            self.hil.send_bytes(b"".join(self.hil.pack(m) for m in self.reply), self.hil.remote)

    def _restart_estimator(self, gap_s: float, why: str = "") -> None:
        """After a gap the filter's state is stale: start it again, hold the torques meanwhile."""
        reason = why or f"{gap_s:.1f} s sensor gap"
        self.face.statustext(f"FC: {reason}, estimator restarted")
        self.ekf = NavigationEkf(self.estimator_params)
        self.controlling = False
        self.ekf_start_usec = None
        self.estimator_restarts += 1

    def _ready_to_control(self, t_usec: int) -> bool:
        if not self.ekf.initialised or not self.health.healthy("imu"):
            return False
        if self.ekf_start_usec is None:
            self.ekf_start_usec = t_usec
        return self.ekf.settled or (t_usec - self.ekf_start_usec) * 1e-6 >= SETTLE_LIMIT_S

    def _observe(self, msg, t_s: float) -> None:
        health = self.health
        for spec in HIL_SENSOR_SPECS:
            if msg.fields_updated & spec.fresh_bits:
                health.observe(spec.name, t_s, tuple(getattr(msg, f) for f in spec.watched))
        gps = self.last_gps
        if gps is not None and gps.fix_type >= 3 and gps.time_usec == self.time_usec:
            health.observe("gps", t_s, tuple(getattr(gps, f) for f in BY_NAME["gps"].watched))
        imu_was_healthy = health.healthy("imu")
        for event in health.update(t_s):
            self.face.statustext(f"FC: {event}")
        if not imu_was_healthy and health.healthy("imu"):
            self._restart_estimator(0.0, "IMU back")

    def _estimate(self, msg, t_usec: int) -> None:
        accel = (msg.xacc, msg.yacc, msg.zacc)
        mag = (msg.xmag, msg.ymag, msg.zmag)
        gps, health = self.last_gps, self.health
        self.last_gps = None
        gps_ok = (gps is not None and gps.time_usec == t_usec  # this sample's fix (a resent
                  and gps.fix_type >= 3 and health.healthy("gps"))  # datagram repeats one)
        if not self.ekf.initialised:
            if gps_ok and health.healthy("imu") and health.healthy("magnetometer"):
                self.ekf.initialise(accel, mag, self._gps_position(gps), self._gps_velocity(gps))
                self._last_imu_usec = t_usec
            return
        if not self._fresh_and_healthy(msg, "imu"):
            return  # no propagation on a stale or stuck IMU (control is held meanwhile)
        dt = (t_usec - self._last_imu_usec) * 1e-6
        self._last_imu_usec = t_usec
        self.ekf.accumulate_imu((msg.xgyro, msg.ygyro, msg.zgyro), accel, dt)
        mag_ok = self._fresh_and_healthy(msg, "magnetometer")
        baro_ok = self._fresh_and_healthy(msg, "barometer")
        if not (mag_ok or baro_ok or gps_ok or self.ekf.pending_s >= MAX_PROPAGATE_S):
            return  # the filter runs when it has news (100 Hz); the controller propagates too
        ekf = self.ekf
        ekf.propagate()
        parts = ekf.mag_parts(mag) if mag_ok else []
        if baro_ok:
            parts += ekf.baro_parts(msg.pressure_alt - self.options.home[2])
        if gps_ok:
            parts += ekf.gps_parts(self._gps_position(gps), self._gps_velocity(gps))
        ekf.update(parts)  # the tick's news fused at once

    def _fresh_and_healthy(self, msg, sensor: str) -> bool:
        """The HIL_SENSOR carries a fresh reading of `sensor`, and the sensor is healthy."""
        return bool(msg.fields_updated & BY_NAME[sensor].fresh_bits) and \
            self.health.healthy(sensor)

    def _gps_position(self, gps) -> np.ndarray:
        return conventions.ned_from_geodetic(gps.lat * 1e-7, gps.lon * 1e-7, gps.alt * 1e-3,
                                             *self.options.home)

    @staticmethod
    def _gps_velocity(gps) -> np.ndarray:
        return np.array([gps.vn, gps.ve, gps.vd]) * 0.01

    def _control(self) -> None:
        now = time.monotonic()
        if self._last_control_wall is not None:
            self.control_periods.add(now - self._last_control_wall)
            period = self.time_usec - self._last_control_usec
            self.control_sim_periods[period] = self.control_sim_periods.get(period, 0) + 1
        self._last_control_wall = now
        self._last_control_usec = self.time_usec
        ekf = self.ekf
        ekf.propagate()  # usually nothing left: the magnetometer samples with the controller
        tension = math.nan if self.tether_tension_n is None else self.tether_tension_n
        self.autopilot.update(Estimate(np.array(conventions.model_from_euler(*ekf.euler)),
                                       conventions.from_ned(ekf.position_ned),
                                       conventions.from_ned(ekf.velocity_ned), tension))

    def close(self) -> None:
        self.hil.close()
        self.face.close()
