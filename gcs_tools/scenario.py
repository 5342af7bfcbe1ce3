"""Scenario files: what to fly, what to change when, and what must hold. TOML, validated on load.

    name = "paper_pitch_step"
    description = "..."
    duration_s = 4000
    seed = 1

    [vehicle]                         # optional: the tables of a parameter file
    tether = { length_m = 1000 }

    [initial]
    beta_ref_deg = 4.5                # trim here; the pitch reference starts here

    [controller]                      # optional: rate and any mode's gains (kp_beta, ...)
    rate_hz = 100

    [simulation]                      # optional
    dt_ms = 10
    record_interval_s = 0.1

    [[actions]]                       # in time order; each sets one or more of the keys
    t_s = 2000                        #   of gcs_tools/actions.py: beta_ref_deg, xi_ref_deg,
    beta_ref_deg = 5.0                #   chi_ref_deg, wind_speed_m_per_s,
                                      #   wind_direction_deg, any [controller] gain,
                                      #   altitude_m, lateral_m, mode (a name: "attitude",
                                      #   "altitude"), winch_reel_m (+ winch_speed_m_s),
                                      #   winch_rate_m_s, winch_action ("lock", "relaxed")

    [[faults]]                        # optional vehicle faults (sitl/vehicle_faults.py)
    t_s = 300                         # onset; duration_s = 20 ends it (default: for ever)
    kind = "brake_stuck"              # brake_stuck (rotor, torque_nm), brake_dead (rotor),
    rotor = "A"                       #   sensor_stuck / sensor_dropout (sensor = "imu",
    torque_nm = -0.8                  #   "magnetometer", "barometer"), gps_outage,
                                      #   gust (speed_m_s), tether_break, tether_snag,
                                      #   winch_runaway

    [[checks]]                        # stat of a signal over [from_s, to_s] within [min, max]
    name = "beta holds before the step"
    signal = "beta_error_deg"
    stat = "mean_abs"                 # mean, mean_abs, max, min, max_abs, final, std
    from_s = 1800
    to_s = 2000
    max = 0.05

A scenario is data: nothing in it is executed, and it names no files (its name, which names
the outputs, is letters, digits, '_' and '-' only).
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from flight_controller.attitude import GainError
from flight_controller.autopilot import default_gains, gains_with
from flight_controller.modes import GAIN_FIELDS
from sitl.model.params import ParameterError, VehicleParams, params_from_dict
from sitl.vehicle_faults import FaultError, parse_faults

from .actions import ACTIONS, winch_command

NAME_PATTERN = re.compile(r"[A-Za-z0-9_-]{1,64}")
STATS = ("mean", "mean_abs", "max", "min", "max_abs", "final", "std")
ACTION_KEYS = tuple(ACTIONS)


class ScenarioError(ValueError):
    """A scenario file is invalid; the message names the field and what is allowed."""


@dataclass(frozen=True)
class Action:
    t_s: float
    changes: dict  # subset of ACTION_KEYS -> value


@dataclass(frozen=True)
class Check:
    name: str
    signal: str
    stat: str
    from_s: float
    to_s: float
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration_s: float
    seed: int
    params: VehicleParams
    beta_ref_deg: float
    rate_hz: float
    gains: dict  # mode name -> its gains (flight_controller.autopilot.default_gains)
    dt_s: float
    record_interval_s: float
    actions: tuple[Action, ...] = ()
    checks: tuple[Check, ...] = ()
    faults: tuple = ()  # VehicleFault
    source_text: str = field(default="", repr=False)

    @property
    def steps_per_control(self) -> int:
        return int(round(1.0 / (self.rate_hz * self.dt_s)))

    def first_action_time(self, key: str) -> float | None:
        return next((a.t_s for a in self.actions if key in a.changes), None)


def _number(where: str, value: Any, low: float, high: float, unit: str = "") -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where} = {value!r}: expected a number")
    if not math.isfinite(value) or not low <= value <= high:
        raise ScenarioError(f"{where} = {value!r}{' ' + unit if unit else ''} is out of range "
                            f"[{low:g}, {high:g}]")
    return float(value)


def _table(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise ScenarioError(f"[{key}] must be a table")
    return value


def _only(where: str, table: Mapping[str, Any], allowed) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ScenarioError(f"{where}: unknown key {unknown[0]!r}; allowed: {', '.join(allowed)}")


def _name(value: Any) -> str:
    """The scenario's name names its output files, so it may not name a path."""
    if not isinstance(value, str) or not NAME_PATTERN.fullmatch(value):
        raise ScenarioError(f"name = {value!r}: 1-64 letters, digits, '_' or '-' (it becomes "
                            f"the log's file name)")
    return value


def _gains(table: Mapping[str, Any]) -> tuple[float, dict]:
    _only("[controller]", table, ["rate_hz", *GAIN_FIELDS])
    rate = _number("[controller] rate_hz", table.get("rate_hz", 100.0), 1.0, 1000.0, "Hz")
    changes = {k: _number(f"[controller] {k}", v, GAIN_FIELDS[k].metadata["min"],
                          GAIN_FIELDS[k].metadata["max"], GAIN_FIELDS[k].metadata["unit"])
               for k, v in table.items() if k != "rate_hz"}
    try:
        return rate, gains_with(default_gains(), changes)
    except GainError as err:
        raise ScenarioError(str(err)) from None


def _action_value(where: str, value: Any, key) -> float | str:
    """A number in the key's range, or for a key with choices one of them."""
    if not key.choices:
        return _number(where, value, key.low, key.high)
    if value not in key.choices:
        raise ScenarioError(f"{where} = {value!r}; allowed: {', '.join(key.choices)}")
    return value


def _action(index: int, raw: Any, duration: float) -> Action:
    where = f"[[actions]] #{index + 1}"
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"{where} must be a table")
    _only(where, raw, ["t_s", *ACTION_KEYS])
    if "t_s" not in raw:
        raise ScenarioError(f"{where}: missing t_s (the simulated time of the action, s)")
    t = _number(f"{where} t_s", raw["t_s"], 0.0, duration, "s")
    changes = {k: _action_value(f"{where} {k}", v, ACTIONS[k])
               for k, v in raw.items() if k != "t_s"}
    if not changes:
        raise ScenarioError(f"{where} changes nothing; set one of {', '.join(ACTION_KEYS)}")
    try:
        winch_command(changes)
    except ValueError as err:
        raise ScenarioError(f"{where}: {err}") from None
    return Action(t, changes)


def _check(index: int, raw: Any, duration: float, signals) -> Check:
    where = f"[[checks]] #{index + 1}"
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"{where} must be a table")
    _only(where, raw, ["name", "signal", "stat", "from_s", "to_s", "min", "max"])
    signal = raw.get("signal")
    if signal not in signals:
        raise ScenarioError(f"{where} signal = {signal!r}; known signals: {', '.join(signals)}")
    stat = raw.get("stat", "mean")
    if stat not in STATS:
        raise ScenarioError(f"{where} stat = {stat!r}; allowed: {', '.join(STATS)}")
    start = _number(f"{where} from_s", raw.get("from_s", 0.0), 0.0, duration, "s")
    end = _number(f"{where} to_s", raw.get("to_s", duration), start, duration, "s")
    bounds = {k: _number(f"{where} {k}", raw[k], -1e12, 1e12) for k in ("min", "max") if k in raw}
    if not bounds:
        raise ScenarioError(f"{where} needs min, max or both")
    name = str(raw.get("name", f"{stat} of {signal}"))
    return Check(name, signal, stat, start, end, bounds.get("min"), bounds.get("max"))


def scenario_from_dict(data: Mapping[str, Any], signals, source_text: str = "") -> Scenario:
    """Validates a parsed scenario; `signals` are the names checks may refer to."""
    top = ["name", "description", "duration_s", "seed", "vehicle", "initial", "controller",
           "simulation", "actions", "checks", "faults"]
    _only("scenario", data, top)
    if "duration_s" not in data:
        raise ScenarioError("duration_s is missing: the run's length in simulated seconds "
                            "(e.g. duration_s = 120)")
    duration = _number("duration_s", data["duration_s"], 1e-3, 1e7, "s")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed = {seed!r}: expected a whole number >= 0")
    try:
        params = params_from_dict(_table(data, "vehicle"))
    except ParameterError as err:
        raise ScenarioError(f"[vehicle] {err}") from None
    initial = _table(data, "initial")
    _only("[initial]", initial, ["beta_ref_deg"])
    beta = _number("[initial] beta_ref_deg", initial.get("beta_ref_deg", 4.5),
                   ACTIONS["beta_ref_deg"].low, ACTIONS["beta_ref_deg"].high)
    rate, gains = _gains(_table(data, "controller"))
    sim = _table(data, "simulation")
    _only("[simulation]", sim, ["dt_ms", "record_interval_s"])
    dt = _number("[simulation] dt_ms", sim.get("dt_ms", 10.0), 0.1, 100.0, "ms") / 1000.0
    steps = 1.0 / (rate * dt)
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ScenarioError(f"[controller] rate_hz = {rate:g}: the control period must be a "
                            f"whole number of integration steps (dt_ms = {dt * 1000:g})")
    record = _number("[simulation] record_interval_s", sim.get("record_interval_s", 0.1),
                     dt, duration, "s")
    raw_actions = data.get("actions", [])
    raw_checks = data.get("checks", [])
    raw_faults = data.get("faults", [])
    if not all(isinstance(r, list) for r in (raw_actions, raw_checks, raw_faults)):
        raise ScenarioError("actions, checks and faults must be arrays of tables ([[actions]], "
                            "[[checks]], [[faults]])")
    try:
        faults = parse_faults(raw_faults, duration)
    except FaultError as err:
        raise ScenarioError(str(err)) from None
    actions = tuple(sorted((_action(i, a, duration) for i, a in enumerate(raw_actions)),
                           key=lambda a: a.t_s))
    checks = tuple(_check(i, c, duration, signals) for i, c in enumerate(raw_checks))
    return Scenario(_name(data.get("name", "scenario")), str(data.get("description", "")),
                    duration, seed, params, beta, rate, gains, dt, record, actions, checks,
                    faults, source_text)


def _read(path: Path) -> str:
    if path.is_dir():
        shipped = sorted(p.name for p in path.glob("*.toml"))[:6]
        inside = f"; in it: {', '.join(shipped)}" if shipped else ""
        raise ScenarioError(f"{path} is a directory, not a scenario file{inside}")
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"scenario file {path}: cannot read it "
                            f"({getattr(err, 'strerror', None) or err})") from None


def load_scenario(path: str | Path, signals) -> Scenario:
    path = Path(path)
    text = _read(path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path}: not valid TOML ({err})") from None
    try:
        return scenario_from_dict(data, signals, text)
    except ScenarioError as err:
        raise ScenarioError(f"{path}: {err}") from None


def with_seed(scenario: Scenario, seed: int) -> Scenario:
    """The scenario flown with another seed (sensor noise and turbulence); its text says so, so
    the run directory's scenario.toml flies the same run again."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"seed {seed!r}: expected a whole number >= 0")
    return replace(scenario, seed=seed, source_text=seeded_text(scenario.source_text, seed))


def seeded_text(text: str, seed: int) -> str:
    """Scenario text with its top-level `seed` set (replaced, or added before the first table)."""
    lines = text.splitlines()
    top_end = next((i for i, line in enumerate(lines) if line.lstrip().startswith("[")),
                   len(lines))
    line = f"seed = {seed}"
    for i in range(top_end):
        if re.match(r"\s*seed\s*=", lines[i]):
            lines[i] = line
            break
    else:
        lines.insert(top_end, line)
    new = "\n".join(lines) + "\n"
    try:
        if tomllib.loads(new).get("seed") == seed:
            return new
    except tomllib.TOMLDecodeError:
        pass
    raise ScenarioError(f"cannot set seed = {seed} in the scenario's text (a multi-line string "
                        f"before the first table?); set it in the file")
