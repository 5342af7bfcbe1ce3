"""The SITL process: integrates the model, samples the sensors, speaks the HIL link.

One loop, one thread. For each physics step k (dt = 4 ms, the 250 Hz IMU rate):
    sample sensors from the truth at t_k -> publish the truth -> obtain the controls for step
    k: the answer to the sensors of step k-1 -> send HIL_SENSOR(t_k) (+ HIL_GPS,
    HIL_STATE_QUATERNION when due) -> pace -> integrate to t_k+1 with those controls.
Controls act one physics step after their sensors (a transport delay of 4 ms, like a motor
command's latency on a real vehicle): the flight controller computes its answer to t_k while
the SITL integrates step k, so the two processes work at the same time instead of in turn,
and the trajectory is still fixed by the seed alone (docs/interfaces.md, Lockstep).
Controls, by mode:
- lockstep (once the flight controller has answered): before step k, wait for the
  HIL_ACTUATOR_CONTROLS echoing t_k-1, resending those sensors every `resend_s` (the flight
  controller has seen nothing newer, so a resend is never out of order); a lost packet costs a
  delay, never a deadlock. Batched (a flight controller that names its next tick with
  HIL_NEXT): the samples up to that tick's go in one datagram and its answer, due two steps
  later, is the only one waited for: the same trajectory (hil_outbox.py). If no answer comes
  within `lockstep_timeout_s` the brakes are released, it is reported, and the SITL runs free
  in real time until the flight controller answers again.
- before the first answer: by default simulated time is held at t = 0 (sensors re-sent) until
  the flight controller answers, so a run does not depend on when the flight controller
  started (step 0 flies the trim brakes, the first answer acts from step 1); with `free_run` it
  integrates in real time with the brakes released (PX4 style).
One flight controller at a time: while in lockstep, HIL frames from any other address are
ignored and counted (foreign_frames); after a lockstep loss whoever answers next becomes the
flight controller (a restarted one resumes control).
Speed: 1 = real time, N = N x real time, None (max) = as fast as the lockstep goes. The same
seed, parameters and initial state give the same trajectory at every speed. A paced run waits
once per PACE_SLICE_S of simulated time (20 ms: five steps run back to back, then both
processes sleep), so the simulation is never more than a slice ahead of the wall clock and the
processes wake 50 times a second instead of 250 (real time: about 40 % of a core for the
three processes together, docs/performance.md).
"""

from __future__ import annotations

import json
import math
import select
import signal
import sys
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from mavlink_io.endpoint import (
    MavlinkEndpoint,
    mavlink,
    mavlink_text,
    pack_in_sequence,
    spin_until_readable,
)
from mavlink_io.hil import (
    decode_controls,
    hil_gps,
    hil_sensor,
    instruments,
    state_quaternion,
    trim_brakes,
)
from mavlink_io.histogram import LatencyHistogram
from mavlink_io.identity import (
    HIL_NEXT_NAME,
    HIL_PORT,
    INSTRUMENTS_HZ,
    LOOPBACK,
    SITL_COMPONENT_ID,
    SPIN_S,
    SYSTEM_ID,
    TETHER_FAILURES,
    TRUTH_PORT,
    TRUTH_QUATERNION_HZ,
)
from mavlink_io.parameters import PARAMETER_MESSAGES, ParameterServer
from mavlink_io.step_clock import StepClock

from . import vehicle_faults, winch_link
from .failure_injection import InjectedFailures, command_arguments
from .hil_outbox import HilOutbox, Sent
from .model import winch
from .model.model import DivergenceError, Model, StepResult
from .model.packing import wind_vector
from .model.params import VehicleParams
from .model.turbulence import WindField
from .pacing import Pacer
from .sensors.registry import SensorParams
from .sensors.suite import SensorSuite, hil_sensor_values
from .truth import truth_from_step
from .truth_stream import TruthStream

PACE_SLICE_S = 0.02  # paced runs wait once per this much simulated time, not at every step
WINCH_STATUS_HZ = 5.0  # simulated time, on the HIL link (the flight controller relays it)
CATCH_UP = ("absolute schedule: after a late slice the next ones run at once until the "
            "simulation is due again; no simulated time is skipped")


@dataclass(frozen=True)
class SitlOptions:
    """Final values: the command line turns --instance into ports (identity.instance_port)."""

    speed: float | None = 1.0  # None = as fast as possible
    seed: int = 0
    dt_s: float = 0.004
    host: str = LOOPBACK
    hil_port: int = HIL_PORT
    truth_port: int = TRUTH_PORT
    resend_s: float = 0.02
    lockstep_timeout_s: float = 1.0
    free_run: bool = False
    duration_s: float | None = None
    faults: tuple = ()  # vehicle_faults.VehicleFault (the --faults file)
    system_id: int = SYSTEM_ID  # 1 + instance unless given
    progress_s: float = 0.0  # a progress line on stderr every this many wall seconds (0: none)


@dataclass
class SitlStats:
    steps: int = 0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    lockstep_steps: int = 0
    lockstep_wall_s: float = 0.0  # wall time from the first lockstep step to the end
    resends: int = 0
    sensor_datagrams: int = 0  # sent, resends not counted: one a step, or one a tick batched
    lockstep_losses: int = 0
    stale_controls: int = 0
    clamped_controls: int = 0
    overruns: int = 0
    max_lag_s: float = 0.0
    max_gap_s: float = 0.0
    paced_waits: int = 0  # pacing points (one per PACE_SLICE_S of simulated time when paced)
    overrun_rate: float = 0.0  # overruns per paced wait
    lag_ms: dict = field(default_factory=dict)  # pacing lag: count, mean, p50, p99, max
    catch_up: str = CATCH_UP
    bad_frames: int = 0
    foreign_frames: int = 0  # HIL frames from another address while in lockstep, ignored
    rejected_param_sets: int = 0
    injected_failures: int = 0  # MAV_CMD_INJECT_FAILURE accepted
    winch_commands: int = 0  # MAV_CMD_DO_WINCH accepted
    winch_energy_j: float = 0.0  # mechanical energy the winch made (T v integrated)
    winch_electrical_energy_j: float = 0.0
    tether_broke_at_s: float | None = None
    diverged: str | None = None
    us_per_step: dict = field(default_factory=dict)  # the loop's stages (mavlink_io.step_clock)
    final_state: list = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    @property
    def lockstep_real_time_factor(self) -> float:
        """Simulated seconds per wall second while in lockstep (start-up excluded)."""
        dt = self.sim_time_s / self.steps if self.steps else 0.0
        return self.lockstep_steps * dt / self.lockstep_wall_s if self.lockstep_wall_s else 0.0


class Sitl:
    """The process's state; `run()` flies until the duration, a divergence or stop()."""

    def __init__(self, params: VehicleParams, x0: np.ndarray, options: SitlOptions,
                 sensor_params: SensorParams | None = None, brakes_nm=None):
        self.params, self.options = params, options
        self.model = Model(params)
        rate = round(1.0 / options.dt_s)
        self.suite = SensorSuite(sensor_params or SensorParams(), physics_rate_hz=rate,
                                 gravity_m_s2=params.environment.gravity_m_per_s2)
        self.rng = np.random.default_rng(options.seed)
        self.sensor_state = self.suite.initial_state(self.rng)
        self.hil = MavlinkEndpoint(bind_port=options.hil_port, bind_host=options.host,
                                   system_id=options.system_id, component_id=SITL_COMPONENT_ID,
                                   what="SITL HIL link", option="--instance or --hil-port")
        self.truth_link = MavlinkEndpoint(remote=(options.host, options.truth_port),
                                          bind_host=options.host, system_id=options.system_id,
                                          component_id=SITL_COMPONENT_ID)
        env = params.environment
        self.stream = TruthStream(self.truth_link, env.wind_speed_m_per_s, env.wind_direction_deg,
                                  home=self._home(), system_id=options.system_id,
                                  wind_shear=env.wind_shear_exponent)
        # the SIM_* parameters on the HIL link too: the flight controller relays them to stations
        self.hil_params = ParameterServer(self.hil, self.stream.parameters, SITL_COMPONENT_ID,
                                          options.system_id)
        self.wind_field = WindField(env.turbulence_sigma_m_per_s, env.turbulence_length_m,
                                    options.dt_s, np.random.default_rng([options.seed, 1]),
                                    split_gust=env.wind_profile != "uniform")
        self.wind = wind_vector(env.wind_speed_m_per_s, env.wind_direction_deg)
        self.winch = winch.initial(params.tether.length_m)
        self.winch_commands = winch_link.WinchCommands()
        self.winch_mav = mavlink.MAVLink(None, srcSystem=options.system_id,
                                         srcComponent=winch_link.WINCH_COMPONENT_ID)
        self.failures = InjectedFailures()
        self.tether_attached = True
        self._next_winch_status = 0.0
        self.x = np.asarray(x0, dtype=float)
        self.k = 0
        self.u = np.zeros(4) if brakes_nm is None else np.asarray(brakes_nm, dtype=float)
        self.trim_brakes_nm = None if brakes_nm is None else self.u.copy()  # told to the FC
        self.lockstep = False
        self.fc_address = None
        self.stats = SitlStats()
        self.clock = self.hil.clock = StepClock()
        self._stop = False
        self._reported_clamp = False
        self._next_hil_heartbeat = 0.0
        self._next_quaternion = 0.0
        self._next_instruments = 0.0
        self._frozen: dict = {}  # stuck sensors' readings at onset
        self._heard_controls = False
        self.outbox = HilOutbox()  # the sensors sent, held, and the answer awaited
        self._early = None  # the first answer, taken while the clock was held
        self._lockstep_started = None
        self._next_progress = None
        xdot, out, _ = self.model.evaluate(self.x, self.u, self.wind)
        self._load_integrator(params, options.dt_s)
        self.winch = winch.advance(self.winch, params.winch, out,
                                   self.model.tether_weight_n_per_m, True, 0.0)
        self.truth = truth_from_step(StepResult(self.x, 0.0, out, xdot),
                                     self.model.wind_at_height(self.x[2], self.wind), self.u,
                                     self.winch)

    def _load_integrator(self, params: VehicleParams, dt: float) -> None:
        """Loads the integrator's compiled kernel (from Numba's cache, tens of ms) now, not in
        the first paced step, which would then run late. A model of its own keeps the memo
        clean; a start that diverges at once does so in the loop, which reports it."""
        try:
            Model(params).advance(self.x, 0.0, dt, 1, self.u, self.wind)
        except DivergenceError:
            pass

    def _follow_wind_shear(self) -> None:
        """A changed SIM_WIND_SHEAR takes effect from the next step (a model with that exponent:
        packing is cheap, the compiled kernels are shared)."""
        env = self.model.params.environment
        if self.stream.wind_shear != env.wind_shear_exponent:
            env = replace(env, wind_shear_exponent=self.stream.wind_shear)
            self.model = Model(replace(self.model.params, environment=env))

    def _follow_tether(self, faults, t: float) -> None:
        """The catenary of the coming step: the winch's length, or none once the tether broke
        (for good)."""
        if self.tether_attached and faults and vehicle_faults.tether_broken(faults, t):
            self.tether_attached = False
            self.stats.tether_broke_at_s = t
            self.model = self.model.with_tether(self.winch.length_m, False)
        elif self.winch.length_m != self.model.tether_length_m:  # the winch moved the line
            self.model = self.model.with_tether(self.winch.length_m, self.tether_attached)

    def _home(self):
        g = self.suite.params.gps
        return g.home_lat_deg, g.home_lon_deg, g.home_alt_m

    # --- the loop -------------------------------------------------------------------------
    def stop(self, *_args) -> None:
        self._stop = True

    def run(self) -> SitlStats:
        opts = self.options
        dt = opts.dt_s
        lock_pacer, free_pacer = Pacer(opts.speed), Pacer(1.0)
        slice_steps = max(1, round(PACE_SLICE_S / dt))
        start = time.monotonic()
        clock = self.clock
        while not self._stop:
            clock.start()
            t = self.k * dt
            if opts.duration_s is not None and t >= opts.duration_s - 1e-9:
                self._send_held_samples()
                break
            time_usec = int(round(t * 1e6))
            was_lockstep = self.lockstep
            faults = opts.faults + self.failures.faults if self.failures.active else opts.faults
            frame, self.sensor_state = self.suite.step(
                self.truth, self.k, self.rng, self.sensor_state,
                gps_outage=vehicle_faults.gps_outage(faults, t))
            if faults:
                frame, self._frozen = vehicle_faults.sensor_frame(faults, t, frame, self._frozen)
                for event in vehicle_faults.onsets(faults, t - dt, t):
                    self._statustext(f"SITL: {event}"[:50], mavlink.MAV_SEVERITY_WARNING)
            clock.lap("sensors")
            packets = self._sensor_packets(time_usec, frame)
            clock.lap("HIL pack")
            self.stream.publish(self.truth)  # before the wait: the flight controller works on
            clock.lap("truth stream")  # meanwhile
            outbox = self.outbox
            if outbox.answer_due(self.k, self.lockstep):  # this step's controls
                self._obtain_controls(outbox.sent)  # (the flight controller worked meanwhile)
                clock.lap("controls")
                if self._stop:
                    break
            outbox.add(self.k, time_usec, b"".join(packets))
            sent = outbox.take(self.lockstep)
            if sent is not None:
                self._send_to_fc(sent.datagram)
                self.stats.sensor_datagrams += 1
            clock.lap("HIL send")
            if not self.lockstep and not (opts.free_run or self.stats.lockstep_losses):
                self._hold_for_first_answer(outbox.sent)
                clock.lap("controls")
                if self._stop:
                    break
            pacer = lock_pacer if self.lockstep else free_pacer
            if self.lockstep != was_lockstep or not pacer.started:
                pacer.restart(t)
            if (self.k + 1) % slice_steps == 0:  # paced per slice: its steps run back to back
                pacer.wait_until(t + dt, slice_steps * dt)
            clock.lap("pacing")
            speed, direction = self.stream.wind
            self._follow_wind_shear()
            self.wind = self.wind_field.step(speed + vehicle_faults.gust_speed(faults, t),
                                             direction)
            applied = vehicle_faults.brakes(faults, t, self.u) if faults else self.u
            self._follow_tether(faults, t)
            clock.lap("wind and faults")
            try:
                step = self.model.advance(self.x, t, dt, 1, applied, self.wind)
            except DivergenceError as err:
                self.stats.diverged = str(err)
                self._statustext(f"SITL: {err}"[:50], mavlink.MAV_SEVERITY_CRITICAL)
                break
            clock.lap("physics")
            self.x = step.x
            self.winch = winch.advance(self.winch, self.params.winch, step.outputs,
                                       self.model.tether_weight_n_per_m, self.tether_attached, dt,
                                       *vehicle_faults.winch_faults(faults, t))
            self.truth = truth_from_step(step, self.model.wind_at_height(step.x[2], self.wind),
                                         applied, self.winch, self.tether_attached)
            self.k += 1
            if self.lockstep:
                self.stats.lockstep_steps += 1
                if self._lockstep_started is None:
                    self._lockstep_started = time.monotonic()
            self._progress(start)
            clock.lap("truth")
            clock.step()
        self._finish(start, lock_pacer, free_pacer)
        return self.stats

    def _progress(self, start: float) -> None:
        """A line on stderr every progress_s wall seconds: where the run is, and how it goes."""
        every = self.options.progress_s
        if not every:
            return
        now = time.monotonic()
        if self._next_progress is None:
            self._next_progress = now + every
        if now < self._next_progress:
            return
        self._next_progress = now + every
        t = self.k * self.options.dt_s
        s = self.stats
        state = "lockstep" if self.lockstep else "free run"
        try:
            print(f"autogyro-sitl: t = {t:.1f} s simulated, {t / (now - start):.1f}x real "
                  f"time, {state}, {s.resends} resends, {s.lockstep_losses} lockstep losses",
                  file=sys.stderr, flush=True)
        except (BrokenPipeError, ValueError):  # the console has gone: carry on quietly
            self.options = replace(self.options, progress_s=0.0)

    def _finish(self, start, *pacers) -> None:
        s = self.stats
        s.steps = self.k
        s.sim_time_s = self.k * self.options.dt_s
        s.wall_time_s = time.monotonic() - start
        if self._lockstep_started is not None:
            s.lockstep_wall_s = time.monotonic() - self._lockstep_started
        s.overruns = sum(p.overruns for p in pacers)
        s.max_gap_s = max(p.max_gap_s for p in pacers)
        lags = LatencyHistogram()
        for pacer in pacers:
            lags.merge(pacer.lags)
        s.max_lag_s = lags.max_s
        s.paced_waits = lags.count
        s.overrun_rate = s.overruns / lags.count if lags.count else 0.0
        s.lag_ms = lags.summary_ms()
        s.bad_frames = self.hil.counters.bad_frames + self.truth_link.counters.bad_frames
        s.rejected_param_sets = self.stream.rejected_param_sets
        s.final_state = self.x.tolist()
        s.winch_energy_j = self.winch.energy_j
        s.winch_electrical_energy_j = self.winch.electrical_energy_j
        s.us_per_step = self.clock.us_per_step()

    # --- the HIL link -------------------------------------------------------------------------
    def _sensor_packets(self, time_usec: int, frame) -> list[bytes]:
        mav, pack = self.hil.mav, self.hil.pack
        values = hil_sensor_values(frame, self.sensor_state)
        packets = []
        beat = self.truth.t_s + 1e-9 >= self._next_hil_heartbeat
        if beat and self.trim_brakes_nm is not None:  # before the sensors: control starts there
            packets.extend(pack(m) for m in trim_brakes(mav, time_usec, self.trim_brakes_nm))
        if frame.gps is not None:  # before the sensors: the fix is fused at its own sample
            packets.append(pack(hil_gps(mav, time_usec, frame.gps)))
        packets.append(pack(hil_sensor(mav, time_usec, values, frame.fields_updated)))
        t = self.truth.t_s
        if t + 1e-9 >= self._next_quaternion:
            self._next_quaternion = t + 1.0 / TRUTH_QUATERNION_HZ
            packets.append(pack(state_quaternion(mav, time_usec, self.truth, self._home(),
                                                 self.params.environment.gravity_m_per_s2)))
        if t + 1e-9 >= self._next_instruments:
            self._next_instruments = t + 1.0 / INSTRUMENTS_HZ
            packets.extend(pack(m) for m in instruments(
                mav, time_usec, self.truth.rotor_speeds_rad_s, self.truth.tether_tension_n))
        if t + 1e-9 >= self._next_winch_status:
            self._next_winch_status = t + 1.0 / WINCH_STATUS_HZ
            packets.append(pack_in_sequence(self.winch_mav, winch_link.status_message(
                self.winch_mav, time_usec, self.winch, self.params.winch,
                self.tether_attached)))
        if beat:
            self._next_hil_heartbeat = t + 1.0
            packets.append(pack(self._heartbeat()))
        return packets

    def _heartbeat(self):
        return self.hil.mav.heartbeat_encode(mavlink.MAV_TYPE_GENERIC,
                                             mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                             mavlink.MAV_STATE_ACTIVE)

    def _send_to_fc(self, datagram: bytes) -> None:
        """A step's frames in one datagram (a batch's steps too): MAVLink frames may share a
        UDP datagram, and each sendto costs more than packing."""
        if self.fc_address is not None:
            self.hil.send_bytes(datagram, self.fc_address)

    def _send_held_samples(self) -> None:
        """At the end of the flight the samples held for the next batch go out unanswered, so
        the flight controller's clock reaches the last step, as it does sample by sample."""
        sent = self.outbox.take(lockstep=False)
        if sent is not None:
            self._send_to_fc(sent.datagram)
            self.stats.sensor_datagrams += 1

    def _obtain_controls(self, sent: Sent) -> None:
        """The brakes for the coming step: the answer to the sensors sent last (HilOutbox says
        when it is due), waited for in lockstep, taken if already there in free run."""
        opts = self.options
        if self._early is not None and self._early.time_usec == sent.time_usec:
            controls, self._early = self._early, None  # came while the clock was held
        elif self.lockstep:
            controls = self._wait_for_controls(sent.time_usec, sent.datagram,
                                               opts.lockstep_timeout_s)
            if controls is None and not self._stop:
                self.lockstep = False
                self.u = np.zeros(4)
                self.outbox.lost()
                self.stats.lockstep_losses += 1
                self._statustext("SITL: flight controller silent, brakes released",
                                 mavlink.MAV_SEVERITY_WARNING)
        elif opts.free_run or self.stats.lockstep_losses:  # after a loss: carry on, in real time
            self._heard_controls = False
            controls = self._poll(0.0, sent.time_usec)
            self.lockstep = self._heard_controls  # from the next step on
        else:
            return
        if controls is not None:
            self.u = controls.brakes_nm
            self.outbox.answered(controls.next_tick_usec)

    def _hold_for_first_answer(self, sent: Sent) -> None:
        """Before the flight controller's first answer the clock is held here (sensors re-sent);
        the answer is kept for the next step (controls act one step after their sensors)."""
        self._early = self._wait_for_controls(sent.time_usec, sent.datagram, None)
        self.lockstep = self._early is not None

    def _wait_for_controls(self, time_usec: int, datagram: bytes, timeout_s):
        """The answer to the sample of time_usec, resending `datagram`; None on timeout or
        stop."""
        now = time.monotonic()
        deadline = None if timeout_s is None else now + timeout_s
        next_resend = now + self.options.resend_s
        next_beat = now + 1.0
        while not self._stop:
            now = time.monotonic()
            controls = self._poll(max(0.0, min(next_resend, next_beat) - now), time_usec)
            if controls is not None:
                return controls
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                return None
            if now >= next_resend:
                next_resend = now + self.options.resend_s
                if self.fc_address is not None:
                    self.stats.resends += 1
                    self._send_to_fc(datagram)
            if now >= next_beat:  # keep the truth stream alive while the clock is held
                next_beat = now + 1.0
                self.truth_link.send(self._heartbeat())
        return None

    def _poll(self, timeout_s: float, time_usec: int):
        """Handles whatever arrives on both sockets within timeout_s; returns matching controls.

        At --speed max it polls without sleeping for up to SPIN_S first, yielding the core
        between polls (see MavlinkEndpoint.receive); paced, it blocks (spinning was measured
        to cost more CPU than it saves at --speed 1)."""
        socks = [self.hil.sock, self.truth_link.sock]
        spin = SPIN_S if self.options.speed is None else 0.0
        ready = spin_until_readable(socks, min(spin, timeout_s))
        if not ready:
            ready, _, _ = select.select(socks, [], [], max(0.0, timeout_s - spin))
        if self.truth_link.sock in ready:  # SIM_*: the wind field reads them
            for name in self.stream.handle(self.truth_link.receive()):
                self._on_sim_parameter(name)
                if self.fc_address is not None:  # the flight controller relays them
                    self.hil_params.send_value(name, self.fc_address)
        if self.hil.sock not in ready:
            return None
        answer = next_tick = None
        for msg, address, _ in self.hil.receive():
            if self.lockstep and address != self.fc_address:
                self.stats.foreign_frames += 1  # one flight controller at a time (see run())
                continue
            kind = msg.get_type()
            if kind in PARAMETER_MESSAGES:
                name = self.hil_params.handle(msg, address)
                if name is not None:
                    self._on_sim_parameter(name)
                    self.stream.announce(name)  # changed through the flight controller
                continue
            if kind == "NAMED_VALUE_INT" and mavlink_text(msg.name) == HIL_NEXT_NAME:
                next_tick = int(msg.value)  # batched lockstep: about the answer after it
            elif kind == "HEARTBEAT" and msg.get_srcComponent() != SITL_COMPONENT_ID:
                self.fc_address = address
            elif kind in ("COMMAND_LONG", "COMMAND_INT"):
                self._command(msg, address)
            elif kind == "HIL_ACTUATOR_CONTROLS":
                self.fc_address = address
                self._heard_controls = True
                controls = decode_controls(msg, next_tick)
                next_tick = None
                if controls.time_usec != time_usec:
                    self.stats.stale_controls += 1
                    continue
                self._note_clamped(controls.clamped)
                answer = controls
        return answer

    def _on_sim_parameter(self, name: str) -> None:
        """SIM_TETHER_FAIL acts from the next step (the wind parameters are read every step)."""
        if name == "SIM_TETHER_FAIL":
            self.failures.set_tether(TETHER_FAILURES[self.stream.tether_failure],
                                     (self.k + 1) * self.options.dt_s)

    def _command(self, msg, address) -> None:
        """DO_WINCH (for the winch, component 169) and INJECT_FAILURE (for the vehicle), as the
        flight controller relays them from its stations; answered by COMMAND_ACK."""
        if msg.target_system not in (0, self.options.system_id):
            return
        t = (self.k + 1) * self.options.dt_s  # acts from the next step (sampled already)
        if msg.command == mavlink.MAV_CMD_DO_WINCH:
            self.winch, result, why = self.winch_commands.handle(
                msg, self.winch, self.params.winch, self.tether_attached)
            self.stats.winch_commands += result == mavlink.MAV_RESULT_ACCEPTED
            mav = self.winch_mav
        elif msg.command == mavlink.MAV_CMD_INJECT_FAILURE:
            args = command_arguments(msg)
            result, why = (mavlink.MAV_RESULT_DENIED, "failure: parameters not numbers") \
                if args is None else self.failures.inject(*args, t, self.u)
            self.stats.injected_failures += result == mavlink.MAV_RESULT_ACCEPTED
            mav = self.hil.mav
        else:
            return
        ack = mav.command_ack_encode(msg.command, result, 0, 0, msg.get_srcSystem(),
                                     msg.get_srcComponent())
        self.hil.send_bytes(pack_in_sequence(mav, ack), address)
        if why:
            severity = (mavlink.MAV_SEVERITY_INFO if result == mavlink.MAV_RESULT_ACCEPTED
                        else mavlink.MAV_SEVERITY_WARNING)
            self._statustext(f"SITL: {why}"[:50], severity)

    def _note_clamped(self, clamped: int) -> None:
        if clamped:
            self.stats.clamped_controls += 1
            if not self._reported_clamp:
                self._reported_clamp = True
                self._statustext("SITL: actuator controls outside [-1, 0] clamped",
                                 mavlink.MAV_SEVERITY_WARNING)

    def _statustext(self, text: str, severity: int) -> None:
        msg = self.hil.mav.statustext_encode(severity, text.encode()[:50])
        if self.fc_address is not None:
            self.hil.send(msg, self.fc_address)
        self.stream.send(msg)

    def close(self) -> None:
        self.hil.close()
        self.truth_link.close()


def stats_json(stats: SitlStats) -> str:
    data = asdict(stats)
    data["real_time_factor"] = stats.real_time_factor
    data["lockstep_real_time_factor"] = stats.lockstep_real_time_factor
    return json.dumps(data)


def install_signal_handlers(sitl: Sitl) -> None:
    """SIGINT and SIGTERM end the loop cleanly (stats written, sockets closed)."""
    signal.signal(signal.SIGINT, sitl.stop)
    signal.signal(signal.SIGTERM, sitl.stop)


def ignore_late_stops() -> None:
    """Once the loop is over, SIGINT and SIGTERM are ignored: the process is exiting anyway.
    CPython puts a Python handler back to the default while it finalizes, so a stop landing
    then (a runner ending the run just as the SITL reaches its --duration) would kill the
    exit with -15 instead of letting it end 0. An ignored signal stays ignored."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _ms(value) -> str:
    return "-" if value is None else f"{value:.2f} ms"


def report(stats: SitlStats, stream=sys.stderr) -> None:
    print(f"autogyro-sitl: {stats.sim_time_s:.2f} s simulated in {stats.wall_time_s:.2f} s "
          f"({stats.real_time_factor:.1f}x; {stats.lockstep_real_time_factor:.1f}x in lockstep), "
          f"{stats.lockstep_steps} lockstep steps, "
          f"{stats.resends} resends, {stats.lockstep_losses} lockstep losses, "
          f"{stats.overruns} overruns, lag p99 {_ms(stats.lag_ms.get('p99_ms'))}, "
          f"max lag {stats.max_lag_s * 1000:.2f} ms"
          + (f", DIVERGED: {stats.diverged}" if stats.diverged else ""), file=stream)
