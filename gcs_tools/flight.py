"""Flights from Python: start a chain, command it, wait in simulated time, read its state, stop.

    from gcs_tools.flight import Flight

    with Flight.from_trim(beta_deg=4.5) as flight:     # or Flight.from_scenario("my.toml")
        flight.set_attitude(beta_deg=5.5)
        flight.wait(60)                                 # simulated seconds
        print(flight.state().beta_deg)
    print(flight.result.outcome, flight.result.out)     # the same directory as `autogyro run`

The chain is the one `autogyro run` flies (gcs_tools/chain.py): the SITL and the flight
controller (autogyro-fc, or yours: `fc_command`) as processes on free ports, this process the
ground station and logger. A thread of the flight's own keeps the station running (receiving,
logging, applying a scenario's timeline at its simulated times), so the simulation flies on
while your code runs, as a vehicle would: `wait` and `wait_until` count simulated time, and a
command acts at the simulated time it is sent (logged in /events). The SITL is given no
duration: it flies until `stop()`, which leaves the run's directory as `autogyro run` does
(log, .tlog, figures, summary.json). The context manager stops it whatever happens inside;
a flight never stopped is stopped when the interpreter exits.
"""

from __future__ import annotations

import atexit
import math
import select
import tempfile
import threading
import weakref
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from mavlink_io.identity import ROTOR_NAMES

from . import processes
from .actions import ACTIONS
from .chain import POLL_S, Chain, ChainFailure, ChainOptions
from .offline import SIGNALS
from .scenario import Scenario, load_scenario, scenario_from_dict, with_seed
from .toml_out import toml_text

OPEN_ENDED_S = 1e7  # a flight from parameters has no duration until it is stopped
WAKE_S = 0.5  # wall seconds a waiter sleeps at most between looks at the clock
_RUNNING: weakref.WeakSet = weakref.WeakSet()


class FlightError(RuntimeError):
    """The flight cannot go on (a process died, the clock stalled, it never started); the
    message says why and where the run's directory is."""


class FlightTimeout(FlightError, TimeoutError):
    """wait_until's condition did not come true within its simulated time."""


@dataclass(frozen=True)
class FlightState:
    """The latest truth from the SITL's stream and telemetry from the flight controller."""

    t_s: float  # simulated time
    beta_deg: float  # pitch, roll, yaw of the frame (the model's angles)
    xi_deg: float
    chi_deg: float
    x_m: float  # position of the frame's centre C from the anchor: downwind, lateral, up
    y_m: float
    z_m: float
    vx_m_s: float
    vy_m_s: float
    vz_m_s: float
    tension_n: float  # tether tension at C
    rotor_speed_rad_s: tuple[float, ...]  # rotors A, B, D, E
    brakes_nm: tuple[float, ...]  # u_1..u_4 as applied
    wind_speed_m_s: float  # as commanded
    reference_deg: tuple[float, float, float]  # (xi_r, beta_r, chi_r) the station commands
    estimate_deg: tuple[float, float, float] | None  # the flight controller's (xi, beta, chi)

    @property
    def beta_error_deg(self) -> float:
        return self.beta_deg - self.reference_deg[1]


@dataclass(frozen=True)
class FlightResult:
    """What stop() leaves: the run's directory and its summary (summary.json)."""

    out: Path
    passed: bool  # every check of the scenario holds and the chain stayed healthy
    outcome: str  # controlled, degraded, or crashed: reason
    summary: dict
    log_path: Path
    tlog_path: Path | None


class Flight:
    """One chain run driven from Python. Build it with from_trim() or from_scenario()."""

    def __init__(self, scenario: Scenario, out: str | Path | None = None, *,
                 speed: str | float = "max", fc_command: str | None = None,
                 station_ports: tuple[int, ...] = ()):
        """speed: "max" (lockstep, as fast as it goes) or N (N x real time)."""
        if fc_command and station_ports:
            raise ValueError("station_ports go to autogyro-fc; with fc_command your flight "
                             "controller decides where its telemetry goes")
        self.scenario = scenario
        self.out = Path(out) if out is not None else _fresh_run_dir(scenario.name)
        self.options = ChainOptions(_speed_text(speed), tuple(station_ports), fc_command,
                                    open_ended=True)
        self.result: FlightResult | None = None
        self._table: dict | None = None  # from_trim: the scenario as a table, duration open
        self._chain: Chain | None = None
        self._thread: threading.Thread | None = None
        self._cond = threading.Condition()
        self._stopping = threading.Event()
        self._failure: str | None = None

    @classmethod
    def from_scenario(cls, path: str | Path, out: str | Path | None = None, *,
                      seed: int | None = None, **options) -> Flight:
        """A scenario file's vehicle, initial pitch, gains, faults and timeline (its actions
        are sent at their times while the flight runs; its checks are judged at stop())."""
        scenario = load_scenario(path, SIGNALS)
        return cls(with_seed(scenario, seed) if seed is not None else scenario, out, **options)

    @classmethod
    def from_trim(cls, out: str | Path | None = None, *, beta_deg: float = 4.5,
                  vehicle: dict | None = None, controller: dict | None = None, seed: int = 0,
                  name: str = "flight", **options) -> Flight:
        """From trim at beta_deg: vehicle is a parameter file's tables ({"tether":
        {"length_m": 1500}}), controller a scenario's [controller] table (rate_hz, gains)."""
        table = {"name": name, "duration_s": OPEN_ENDED_S, "seed": seed,
                 "initial": {"beta_ref_deg": beta_deg}}
        if vehicle:
            table["vehicle"] = vehicle
        if controller:
            table["controller"] = controller
        flight = cls(scenario_from_dict(table, SIGNALS, toml_text(table)), out, **options)
        flight._table = table
        return flight

    # --- start and stop ---------------------------------------------------------------------
    def __enter__(self) -> Flight:
        return self.start()

    def __exit__(self, *exc_info) -> None:
        self.stop()

    def start(self) -> Flight:
        """Starts the processes and returns once the simulation is flying (the flight
        controller answers the SITL). Raises FlightError; nothing is left running then."""
        if self._chain is not None:
            raise FlightError("a Flight starts once; make a new one")
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "scenario.toml").write_text(self.scenario.source_text)
        self._chain = Chain(self.scenario, self.out, self.options)
        _RUNNING.add(self)
        try:
            self._chain.start()
            self._thread = threading.Thread(target=self._pump, daemon=True,
                                            name=f"autogyro station {self.scenario.name}")
            self._thread.start()
            self._wait_for(self._flying, "the simulation to start")
        except BaseException as err:
            self.stop()
            if isinstance(err, processes.ProcessError):
                raise FlightError(f"{err}\n(run directory: {self.out})") from None
            raise
        return self

    def stop(self) -> FlightResult | None:
        """Stops the processes, closes the logs, judges the scenario's checks and writes
        summary.json and the figures. Safe to call again (returns the same result)."""
        if self.result is not None or self._chain is None:
            return self.result
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)
        with self._cond:
            chain_result = self._chain.stop()
        _RUNNING.discard(self)
        from .run_outputs import chain_summary, write_outputs  # matplotlib: only when needed

        scenario = self._flown_scenario(chain_result.sim_time_s)
        summary, series, estimate, title = chain_summary(scenario, self.out, chain_result)
        summary["flown_by"] = "gcs_tools.flight"
        write_outputs(summary, self.out, series, title.replace("full MAVLink chain",
                                                               "flight API"), estimate)
        self.result = FlightResult(self.out, bool(summary["passed"]), summary["outcome"],
                                   summary, chain_result.log_path, chain_result.tlog_path)
        return self.result

    def _flown_scenario(self, t_s: float) -> Scenario:
        if self._table is None:
            return self.scenario
        table = {**self._table, "duration_s": max(round(t_s, 3), 1e-3)}
        (self.out / "scenario.toml").write_text(toml_text(table))
        return replace(self.scenario, duration_s=table["duration_s"])

    # --- the station's thread ---------------------------------------------------------------
    def _pump(self) -> None:
        chain = self._chain
        sockets = chain.sockets()
        try:
            while not self._stopping.is_set():
                select.select(sockets, [], [], POLL_S)  # without the lock: callers get it
                with self._cond:
                    chain.step(poll_s=0.0)
                    self._cond.notify_all()
        except (ChainFailure, processes.ProcessError) as err:
            self._fail(str(err))
        except Exception as err:  # noqa: BLE001 - a waiter must hear of it, not hang
            self._fail(f"the ground station stopped: {err!r}")

    def _fail(self, reason: str) -> None:
        with self._cond:
            self._failure = reason
            self._chain.failure = reason
            self._cond.notify_all()

    # --- reading ------------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Simulated time, s (the SITL's clock as the station last heard it)."""
        return self._chain.t_s if self._chain is not None else 0.0

    def state(self) -> FlightState:
        """The latest truth and telemetry (updated at the truth stream's rates: attitude 50 Hz,
        position 10 Hz, rotor speeds, brakes and tension 5 Hz)."""
        with self._cond:
            return self._snapshot()

    def _snapshot(self) -> FlightState:
        station = self._require_station()
        truth, nan = station.truth, math.nan
        estimate = station.estimate
        return FlightState(
            station.t_s, truth.get("beta_deg", nan), truth.get("xi_deg", nan),
            truth.get("chi_deg", nan), truth.get("x_c_m", nan), truth.get("y_c_m", nan),
            truth.get("z_c_m", nan), truth.get("vx_m_s", nan), truth.get("vy_m_s", nan),
            truth.get("vz_m_s", nan), truth.get("tension_n", nan),
            tuple(truth.get(f"omega_{r}_rad_s", nan) for r in ROTOR_NAMES),
            tuple(truth.get(f"u{i}_nm", nan) for i in range(1, 5)), station.wind_speed,
            tuple(station.reference_deg),
            tuple(estimate[k] for k in ("xi_deg", "beta_deg", "chi_deg")) if estimate else None)

    def _require_station(self):
        if self._chain is None or self._chain.station is None:
            raise FlightError("the flight has not started: call start() or use `with`")
        return self._chain.station

    def _flying(self) -> bool:
        truth = self._require_station().truth
        return self.t_s > 0.0 and all(k in truth for k in ("beta_deg", "x_c_m", "tension_n"))

    # --- waiting ------------------------------------------------------------------------------
    def wait(self, seconds: float) -> FlightState:
        """Returns once `seconds` of simulated time have passed; raises FlightError if the
        flight fails meanwhile."""
        if not seconds >= 0.0:
            raise ValueError(f"wait({seconds!r}): simulated seconds >= 0")
        target = self.t_s + seconds
        self._wait_for(lambda: self.t_s >= target - 1e-9, f"t = {target:.2f} s")
        return self.state()

    def wait_until(self, predicate: Callable[[FlightState], bool],
                   timeout: float) -> FlightState:
        """Returns the first state for which predicate(state) is true, looking at every
        update; raises FlightTimeout after `timeout` simulated seconds without one."""
        if not timeout >= 0.0:
            raise ValueError(f"wait_until(timeout={timeout!r}): simulated seconds >= 0")
        deadline = self.t_s + timeout
        seen = -1.0
        while True:
            state = self._next_state(seen)
            seen = state.t_s
            if predicate(state):
                return state
            if state.t_s >= deadline:
                raise FlightTimeout(f"the condition did not hold within {timeout:g} s of "
                                    f"simulated time (t = {state.t_s:.2f} s; run directory: "
                                    f"{self.out})")

    def _next_state(self, seen_t_s: float) -> FlightState:
        """The state once the clock has moved past seen_t_s (at once the first time)."""
        self._wait_for(lambda: self.t_s > seen_t_s, f"t > {seen_t_s:.2f} s")
        return self.state()

    def _wait_for(self, ready: Callable[[], bool], what: str) -> None:
        with self._cond:
            while not ready():
                if self._failure is not None:
                    raise FlightError(f"{self._failure}\n(while waiting for {what}; run "
                                      f"directory: {self.out})")
                if self._stopping.is_set():
                    raise FlightError(f"the flight was stopped (while waiting for {what})")
                self._cond.wait(WAKE_S)

    # --- commanding ---------------------------------------------------------------------------
    def set_attitude(self, *, beta_deg: float | None = None, xi_deg: float | None = None,
                     chi_deg: float | None = None) -> None:
        """The attitude reference (SET_ATTITUDE_TARGET, resent until the flight controller
        echoes it); components not given keep their value."""
        self.command(beta_ref_deg=beta_deg, xi_ref_deg=xi_deg, chi_ref_deg=chi_deg)

    def set_wind(self, *, speed_m_s: float | None = None,
                 direction_deg: float | None = None) -> None:
        """The SITL's mean wind (SIM_WIND_SPD, SIM_WIND_DIR; direction in the model's
        convention: the angle the wind blows toward, from +X toward +Y)."""
        self.command(wind_speed_m_per_s=speed_m_s, wind_direction_deg=direction_deg)

    def set_gains(self, **gains: float) -> None:
        """Controller gains by their scenario names (kp_beta=90, u_min_nm=-0.8, ...)."""
        self.command(**gains)

    def command(self, **changes: float | str | None) -> None:
        """Any scenario action (gcs_tools/actions.py: the key, its range), sent now; None
        values are left out."""
        changes = {k: v for k, v in changes.items() if v is not None}
        for key, value in changes.items():
            _validate(key, value)
        if not changes:
            return
        with self._cond:
            self._require_station()
            self._chain.command(changes)


def _validate(key: str, value) -> None:
    action = ACTIONS.get(key)
    if action is None:
        raise ValueError(f"unknown command {key!r}; known: {', '.join(ACTIONS)}")
    if action.choices:
        if value not in action.choices:
            raise ValueError(f"{key} = {value!r}: one of {', '.join(action.choices)}")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not action.low <= value <= action.high:
        raise ValueError(f"{key} = {value!r}: a number in [{action.low:g}, {action.high:g}] "
                         f"{action.unit}")


def _speed_text(speed: str | float) -> str:
    if speed == "max":
        return "max"
    if isinstance(speed, bool) or not isinstance(speed, (int, float, str)):
        raise ValueError(f"speed {speed!r}: 'max' or a number > 0")
    try:
        value = float(speed)
    except ValueError:
        value = math.nan
    if not value > 0.0 or math.isinf(value):
        raise ValueError(f"speed {speed!r}: 'max' or a number > 0")
    return repr(value)


def _fresh_run_dir(name: str) -> Path:
    root = Path("runs")
    root.mkdir(exist_ok=True)
    return Path(tempfile.mkdtemp(prefix=f"{name}-", dir=root))


@atexit.register
def _stop_all() -> None:
    """Flights never stopped are stopped at exit (their logs closed, not left as .part)."""
    for flight in list(_RUNNING):
        flight.stop()
