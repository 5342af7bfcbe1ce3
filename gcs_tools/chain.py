"""A scenario through the full MAVLink chain: SITL and flight controller as real processes, this
process as the scripted ground station and logger.

Order of a run (`Chain`: start, step..., stop): pick free ports and bind the station's two
sockets; resolve the scenario into what the SITL takes (a parameter file, a fault file, the
trim pitch: the SITL knows nothing of scenarios); start the SITL (it trims and holds its clock
at t = 0) and read its trim; start the flight controller with its integrators at the trim's
brakes and the scenario's gains (or the user's own, `fc_command`); fly, each step applying the
actions that are due; stop both processes; close the logs. A process that dies, a divergence
or a stalled clock ends the run with the reason. `run_chain` flies a scenario to its duration
(`autogyro run`); the flight API (gcs_tools/flight.py) steps the same `Chain` from a thread
of its own and sends its user's commands in between, with the SITL flying until stopped.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path

from flight_controller.autopilot import Autopilot
from flight_controller.modes import GAIN_PARAMETERS
from mavlink_io.conventions import wind_from_direction_deg
from mavlink_io.endpoint import MavlinkEndpoint, free_udp_ports, mavlink
from mavlink_io.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, LOOPBACK
from sitl.model.params import params_to_dict

from . import processes
from .flight_log import FlightLog
from .ground_station import ScriptedStation
from .interrupt import deferred_interrupt
from .memory_watch import MemoryWatch
from .scenario import Scenario
from .scene import SCHEMAS, Scene
from .tlog import TelemetryLog
from .toml_out import toml_text

STALL_S = 30.0  # wall seconds without simulated time advancing that end the run
FIRST_ANSWER_S = 120.0  # ... before a user's flight controller (--fc-command) first answers
ESTIMATE_RATE_HZ = 100.0
REFERENCE_RATE_HZ = 50.0  # ATTITUDE_TARGET: the active reference the series and checks use
INTERRUPTED = "interrupted"  # the failure of a run ended by Ctrl-C
POLL_S = 0.01  # the station's receive wait per step, wall seconds


@dataclass(frozen=True)
class ChainOptions:
    """How a chain run flies (the scenario says what it flies)."""

    speed: str = "max"  # "max": lockstep as fast as it goes; "N": N x real time
    station_ports: tuple[int, ...] = ()  # more stations the flight controller sends to
    fc_command: str | None = None  # the user's flight controller instead of autogyro-fc
    open_ended: bool = False  # the SITL gets no duration: it flies until stop()
    log_split_mb: float = 512.0  # the log rolls over past this size (0: never)
    log_split_s: float = 0.0  # ... or past this much simulated time (0: never)


class ChainFailure(RuntimeError):
    """The run cannot go on (a process died, the clock stalled); the message says why."""


@dataclass(frozen=True)
class ChainResult:
    log_path: Path
    failure: str | None  # None: the run reached its duration with both processes healthy
    sim_time_s: float
    wall_time_s: float
    sitl_stats: dict
    fc_stats: dict
    station_resends: int
    statustexts: list
    tlog_path: Path | None = None
    station_events: list = field(default_factory=list)  # what other stations changed
    log_files: tuple = ()  # the log's files: (log_path,), or its parts if it rolled over
    memory: dict | None = None  # memory_watch.MemoryWatch.summary() of the three processes

    @property
    def logs(self) -> tuple:
        return self.log_files or (self.log_path,)


def git_revision(root: Path) -> str:
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _versions() -> dict[str, str]:
    names = ("autogyro-sitl", "numpy", "numba", "scipy", "pymavlink", "filterpy", "mcap")
    versions = {"python": platform.python_version()}
    for name in names:
        try:
            versions[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def _metadata(scenario: Scenario, options: ChainOptions,
              ports: dict) -> dict[str, dict[str, str]]:
    root = Path(__file__).resolve().parents[1]
    return {"scenario": {"name": scenario.name, "text": scenario.source_text},
            "run": {"seed": str(scenario.seed), "speed": options.speed,
                    "git_revision": git_revision(root),
                    "flight_controller": options.fc_command or "autogyro-fc",
                    "mavlink_dialect": "common (MAVLink 2)", "clock": "simulation time, ns",
                    **{f"port_{k}": str(v) for k, v in ports.items()}},
            "versions": _versions()}


def _gains(scenario: Scenario) -> dict[str, float]:
    """The scenario's gains by MAVLink parameter name."""
    autopilot = Autopilot(scenario.gains)
    return {name: autopilot.gain(field_name) for name, (_, field_name) in GAIN_PARAMETERS.items()}


def _write_gains(scenario: Scenario, path: Path) -> None:
    path.write_text(json.dumps(_gains(scenario), indent=1) + "\n")


def starting_parameters(scenario: Scenario) -> dict[str, float]:
    """The parameters the run starts its processes with, by MAVLink name: the gains and the
    SITL's SIM_*. The station knows them from the start, so the flight controller's first
    PARAM_VALUE of one (it announces the SIM_* once the SITL has told them) is no news, and
    only a value another station set is reported as such."""
    env = scenario.params.environment
    return {**_gains(scenario), "SIM_WIND_SPD": env.wind_speed_m_per_s,
            "SIM_WIND_DIR": wind_from_direction_deg(env.wind_direction_deg),
            "SIM_WIND_SHEAR": env.wind_shear_exponent, "SIM_TETHER_FAIL": 0.0}


def write_sitl_inputs(scenario: Scenario, out: Path) -> tuple[Path, Path]:
    """The scenario as the SITL takes it: its vehicle parameters and its faults, as files."""
    params, faults = out / "sitl_params.toml", out / "sitl_faults.toml"
    params.write_text(toml_text(params_to_dict(scenario.params)))
    faults.write_text(toml_text({"faults": [f.table() for f in scenario.faults]}))
    return params, faults


def run_chain(scenario: Scenario, out: Path, speed: str = "max",
              progress: Callable[[float, float], None] | None = None,
              station_ports: tuple[int, ...] = (), fc_command: str | None = None,
              log_split_mb: float = ChainOptions.log_split_mb,
              log_split_s: float = ChainOptions.log_split_s) -> ChainResult:
    """Flies the scenario to its duration. station_ports: more UDP ports the flight controller
    sends telemetry to (a person's MAVProxy or QGroundControl, e.g. 14550); the log rolls over
    past log_split_mb or log_split_s (0: never)."""
    chain = Chain(scenario, out, ChainOptions(speed, tuple(station_ports), fc_command,
                                              log_split_mb=log_split_mb,
                                              log_split_s=log_split_s), progress)
    with deferred_interrupt() as interrupted:  # never inside a log write: a half record
        try:
            chain.start()
            chain.fly(interrupted)
        except (processes.ProcessError, ChainFailure) as err:
            chain.failure = str(err)  # Ctrl-C reaches the children too: they die of it
        except KeyboardInterrupt:  # off the main thread, where it cannot be deferred
            chain.failure = INTERRUPTED
        finally:
            if interrupted():
                chain.failure = INTERRUPTED
            result = chain.stop()
    return result


def _stats(path: Path) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


class Chain:
    """One chain run: start() the processes, step() the station, stop() everything (always)."""

    def __init__(self, scenario: Scenario, out: Path, options: ChainOptions = ChainOptions(),
                 progress: Callable[[float, float], None] | None = None):
        if options.fc_command and options.station_ports:
            raise ValueError("station ports go to autogyro-fc; with --fc-command the user's "
                             "flight controller decides where its telemetry goes")
        self.scenario, self.out, self.options, self.progress = scenario, out, options, progress
        self.failure: str | None = None
        self.station: ScriptedStation | None = None
        self.sitl = self.fc = None
        self._children: list[processes.Child] = []
        self._closables: list = []
        self._pending = list(scenario.actions)
        self._greeted = False
        self._next_beat = self._next_progress = 0.0
        self._last_t, self._last_advance = -1.0, time.monotonic()
        self._flight_start = time.perf_counter()
        self._result: ChainResult | None = None
        self.memory: MemoryWatch | None = None

    @property
    def t_s(self) -> float:
        return self.station.t_s if self.station is not None else 0.0

    def sockets(self) -> list:
        """The station's two sockets (a caller may wait on them without holding the chain)."""
        return [self.station.gcs.sock, self.station.truth_link.sock] if self.station else []

    # --- start and stop ---------------------------------------------------------------------
    def start(self) -> None:
        """Binds the station, starts the SITL (it trims) and the flight controller. Raises
        processes.ProcessError; call stop() in any case."""
        scenario, out = self.scenario, self.out
        self._open_station()
        params_file, faults_file = write_sitl_inputs(scenario, out)
        duration = None if self.options.open_ended else scenario.duration_s
        self.sitl = self._spawn(lambda: processes.start_sitl(
            params_file, faults_file, scenario.beta_ref_deg, scenario.seed, self.options.speed,
            self.ports["hil"], self.ports["truth"], out / "trim.json", duration,
            out / "sitl_stats.json"))
        trim = processes.read_trim(out / "trim.json")
        _write_gains(scenario, out / "fc_parameters.json")
        self.fc = self._spawn(lambda: self._start_fc(trim))
        self.memory = MemoryWatch({"station": os.getpid(), "sitl": self.sitl.popen.pid,
                                   "fc": self.fc.popen.pid}, csv_path=out / "memory.csv")
        self._flight_start = time.perf_counter()
        self._last_advance = time.monotonic()

    def _open_station(self) -> None:
        scenario, out = self.scenario, self.out
        hil_port, gcs_port, truth_port = free_udp_ports(3)
        self.ports = {"hil": hil_port, "gcs": gcs_port, "truth": truth_port}
        gcs = self._closing(MavlinkEndpoint(bind_port=gcs_port, system_id=GCS_SYSTEM_ID,
                                            component_id=GCS_COMPONENT_ID, what="ground station"))
        truth = self._closing(MavlinkEndpoint(bind_port=truth_port, system_id=GCS_SYSTEM_ID,
                                              component_id=GCS_COMPONENT_ID + 1,
                                              what="truth listener"))
        options = self.options
        self.log = self._closing(FlightLog(out / f"{scenario.name}.mcap",
                                           _metadata(scenario, options, self.ports),
                                           schemas=SCHEMAS,
                                           split_bytes=int(options.log_split_mb * 2**20) or None,
                                           split_s=options.log_split_s or None))
        self.tlog = self._closing(TelemetryLog(out / f"{scenario.name}.tlog"))
        env = scenario.params.environment
        self.station = ScriptedStation(self.log, Scene(scenario.params), gcs, truth,
                                       [0.0, scenario.beta_ref_deg, env.wind_direction_deg],
                                       env.wind_speed_m_per_s, env.wind_direction_deg,
                                       scenario.record_interval_s, tlog=self.tlog)
        self.station.parameters.update(starting_parameters(scenario))

    def _closing(self, thing):
        self._closables.append(thing)
        return thing

    def _spawn(self, start: Callable[[], processes.Child]) -> processes.Child:
        child = start()
        self._children.append(child)
        return child

    def _start_fc(self, trim: dict) -> processes.Child:
        scenario, out, options = self.scenario, self.out, self.options
        if options.fc_command:
            return processes.start_fc_command(options.fc_command, self.ports["hil"],
                                              self.ports["gcs"], LOOPBACK, out / "trim.json",
                                              out / "fc_command.log")
        return processes.start_fc(self.ports["hil"], [self.ports["gcs"], *options.station_ports],
                                  scenario.beta_ref_deg, scenario.rate_hz, trim["brakes_nm"],
                                  out / "fc_parameters.json", out / "fc_stats.json")

    def stop(self) -> ChainResult:
        """Stops the SITL first (it ends the lockstep), then the flight controller; closes the
        logs and sockets. Safe to call more than once, and after a failed start()."""
        if self._result is not None:
            return self._result
        if self.memory is not None:
            self.memory.sample(self.t_s, force=True)  # the last, before they stop
        codes = {c.name: (c.stop(), c.group) for c in self._children}
        for thing in self._closables:
            thing.close()
        wall = time.perf_counter() - self._flight_start
        failure = self.failure
        for name, (code, users) in codes.items():  # a user's program may die of our SIGTERM
            if code not in (0, None) and not users and failure is None:
                failure = f"{name} exited with code {code}"
        station = self.station
        log = getattr(self, "log", None)
        files = tuple(log.files) if log is not None and log.closed else ()
        self._result = ChainResult(
            files[0] if files else self.out / f"{self.scenario.name}.mcap", failure, self.t_s,
            wall,
            _stats(self.out / "sitl_stats.json"), _stats(self.out / "fc_stats.json"),
            station.counters.resends if station else 0,
            list(station.counters.statustexts) if station else [],
            self.out / f"{self.scenario.name}.tlog" if station else None,
            list(station.counters.station_events) if station else [], files,
            self.memory.summary() if self.memory is not None else None)
        return self._result

    # --- flying -------------------------------------------------------------------------------
    def fly(self, interrupted: Callable[[], bool] = lambda: False) -> None:
        """Flies to the scenario's duration (the scripted run), or until interrupted() (Ctrl-C,
        looked at between steps). Raises ChainFailure."""
        while self.t_s < self.scenario.duration_s - 0.05 and not interrupted():
            if self.step():
                break
        self._report_progress(force=True)

    def step(self, poll_s: float = POLL_S) -> bool:
        """One turn: receive for up to poll_s, heartbeat, first contact, the actions due,
        progress, health. True once the SITL has flown its duration; raises ChainFailure."""
        station = self.station
        station.poll(poll_s)
        now = time.monotonic()
        if now >= self._next_beat:
            station.heartbeat()
            self._next_beat = now + 1.0
        if not self._greeted and station.fc_address is not None:
            station.request_rates({mavlink.MAVLINK_MSG_ID_ATTITUDE: ESTIMATE_RATE_HZ,
                                   mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: REFERENCE_RATE_HZ})
            station.apply({}, 0.0)  # the initial reference, as the offline runner has it
            self._greeted = True
        while self._greeted and self._pending and self._pending[0].t_s <= station.t_s + 1e-9:
            action = self._pending.pop(0)
            station.apply(action.changes, action.t_s)
        self._report_progress()
        if self.memory is not None:
            self.memory.sample(station.t_s)
        self._check_clock(now)
        if self.sitl.returncode == 0 and not self.options.open_ended:
            station.poll(0.05)  # finished its duration: take what is still in flight
            if station.t_s >= self.scenario.duration_s - 0.1:
                return True
        self._check_children()
        return False

    def command(self, changes: dict) -> None:
        """Sends a scenario action now (keys of gcs_tools/actions.py, validated by the caller)."""
        self.station.apply(dict(changes), self.t_s)

    def _report_progress(self, force: bool = False) -> None:
        now = time.monotonic()
        if self.progress and (force or now >= self._next_progress):
            self.progress(self.t_s, self.station.truth.get("beta_deg", float("nan")))
            self._next_progress = now + 0.2

    def _check_clock(self, now: float) -> None:
        t = self.t_s
        if t > self._last_t:
            self._last_t, self._last_advance = t, now
            return
        limit = FIRST_ANSWER_S if t <= 0.0 and self.options.fc_command else STALL_S
        if now - self._last_advance > limit:
            raise ChainFailure(f"simulated time stalled at {t:.2f} s for {limit:.0f} s")

    def _check_children(self) -> None:
        for child in (self.sitl, self.fc):
            if child.returncode is not None:
                raise ChainFailure(f"{child.name} exited with code {child.returncode} at "
                                   f"t = {self.t_s:.2f} s:\n{child.tail()}")
