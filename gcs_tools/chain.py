"""A scenario through the full MAVLink chain: SITL and flight controller as real processes, this
process as the scripted ground station and logger.

Order of a run: pick free ports and bind the station's two sockets; resolve the scenario into
what the SITL takes (a parameter file, a fault file, the trim pitch: the SITL knows nothing of
scenarios); start the SITL (it trims and holds its clock at t = 0) and read its trim; start the flight controller with its
integrators at the trim's brakes and the scenario's gains; fly, applying each action at its
simulated time; stop both processes; close the log. A process that dies, a divergence or a
stalled clock ends the run with the reason.
"""

from __future__ import annotations

import json
import platform
import subprocess
import time
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Callable

from flight_controller.autopilot import Autopilot
from flight_controller.modes import GAIN_PARAMETERS
from mavlink_io.endpoint import MavlinkEndpoint, free_udp_ports, mavlink
from mavlink_io.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID
from sitl.model.params import params_to_dict

from . import processes
from .flight_log import FlightLog
from .ground_station import ScriptedStation
from .scenario import Scenario
from .scene import SCHEMAS, Scene
from .toml_out import toml_text

STALL_S = 30.0  # wall seconds without simulated time advancing that end the run
ESTIMATE_RATE_HZ = 100.0
REFERENCE_RATE_HZ = 50.0  # ATTITUDE_TARGET: the active reference the series and checks use
INTERRUPTED = "interrupted"  # the failure of a run ended by Ctrl-C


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
    station_events: list = field(default_factory=list)  # what other stations changed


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


def _metadata(scenario: Scenario, speed: str, ports: dict) -> dict[str, dict[str, str]]:
    root = Path(__file__).resolve().parents[1]
    return {"scenario": {"name": scenario.name, "text": scenario.source_text},
            "run": {"seed": str(scenario.seed), "speed": speed, "git_revision": git_revision(root),
                    "mavlink_dialect": "common (MAVLink 2)", "clock": "simulation time, ns",
                    **{f"port_{k}": str(v) for k, v in ports.items()}},
            "versions": _versions()}


def _write_gains(scenario: Scenario, path: Path) -> None:
    autopilot = Autopilot(scenario.gains)
    path.write_text(json.dumps({name: autopilot.gain(field_name)
                                for name, (_, field_name) in GAIN_PARAMETERS.items()},
                               indent=1) + "\n")


def write_sitl_inputs(scenario: Scenario, out: Path) -> tuple[Path, Path]:
    """The scenario as the SITL takes it: its vehicle parameters and its faults, as files."""
    params, faults = out / "sitl_params.toml", out / "sitl_faults.toml"
    params.write_text(toml_text(params_to_dict(scenario.params)))
    faults.write_text(toml_text({"faults": [f.table() for f in scenario.faults]}))
    return params, faults


def run_chain(scenario: Scenario, out: Path, speed: str = "max",
              progress: Callable[[float, float], None] | None = None,
              station_ports: tuple[int, ...] = ()) -> ChainResult:
    """station_ports: more UDP ports the flight controller sends telemetry to (a person's
    MAVProxy or QGroundControl, e.g. 14550)."""
    hil_port, gcs_port, truth_port = free_udp_ports(3)
    ports = {"hil": hil_port, "gcs": gcs_port, "truth": truth_port}
    gcs = MavlinkEndpoint(bind_port=gcs_port, system_id=GCS_SYSTEM_ID,
                          component_id=GCS_COMPONENT_ID, what="ground station")
    truth = MavlinkEndpoint(bind_port=truth_port, system_id=GCS_SYSTEM_ID,
                            component_id=GCS_COMPONENT_ID + 1, what="truth listener")
    log = FlightLog(out / f"{scenario.name}.mcap", _metadata(scenario, speed, ports),
                    schemas=SCHEMAS)
    env = scenario.params.environment
    station = ScriptedStation(log, Scene(scenario.params), gcs, truth,
                              [0.0, scenario.beta_ref_deg, env.wind_direction_deg],
                              env.wind_speed_m_per_s, env.wind_direction_deg,
                              scenario.record_interval_s)
    children: list[processes.Child] = []
    start = time.perf_counter()
    failure = None
    try:
        params_file, faults_file = write_sitl_inputs(scenario, out)
        sitl = processes.start_sitl(params_file, faults_file, scenario.beta_ref_deg,
                                    scenario.seed, speed, hil_port, truth_port,
                                    out / "trim.json", scenario.duration_s,
                                    out / "sitl_stats.json")
        children.append(sitl)
        trim = processes.read_trim(out / "trim.json")
        _write_gains(scenario, out / "fc_parameters.json")
        fc = processes.start_fc(hil_port, [gcs_port, *station_ports], scenario.beta_ref_deg,
                                scenario.rate_hz, trim["brakes_nm"], out / "fc_parameters.json",
                                out / "fc_stats.json")
        children.append(fc)
        start = time.perf_counter()
        failure = _fly(station, scenario, sitl, fc, progress)
    except processes.ProcessError as err:
        failure = str(err)
    except KeyboardInterrupt:
        failure = INTERRUPTED
    finally:
        codes = {c.name: c.stop() for c in children}  # SITL first: it ends the lockstep
        log.close()
        gcs.close()
        truth.close()
    wall = time.perf_counter() - start
    for name, code in codes.items():
        if code not in (0, None) and failure is None:
            failure = f"{name} exited with code {code}"
    return ChainResult(log.path, failure, station.t_s, wall, _stats(out / "sitl_stats.json"),
                       _stats(out / "fc_stats.json"), station.counters.resends,
                       station.counters.statustexts, station.counters.station_events)


def _stats(path: Path) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


def _fly(station: ScriptedStation, scenario: Scenario, sitl, fc, progress) -> str | None:
    pending = list(scenario.actions)
    next_beat = next_progress = 0.0
    last_t, last_advance = -1.0, time.monotonic()
    rates_requested = False
    while True:
        station.poll(0.01)
        now = time.monotonic()
        if now >= next_beat:
            station.heartbeat()
            next_beat = now + 1.0
        if not rates_requested and station.fc_address is not None:
            station.request_rates({mavlink.MAVLINK_MSG_ID_ATTITUDE: ESTIMATE_RATE_HZ,
                                   mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET: REFERENCE_RATE_HZ})
            station.apply({}, 0.0)  # the initial reference, as the offline runner has it
            rates_requested = True
        t = station.t_s
        while pending and pending[0].t_s <= t + 1e-9:
            action = pending.pop(0)
            station.apply(action.changes, action.t_s)
        if progress and now >= next_progress:
            progress(t, station.truth.get("beta_deg", float("nan")))
            next_progress = now + 0.2
        if t > last_t:
            last_t, last_advance = t, now
        elif now - last_advance > STALL_S:
            return f"simulated time stalled at {t:.2f} s for {STALL_S:.0f} s"
        if t >= scenario.duration_s - 0.05:
            break
        if sitl.returncode == 0:  # finished its duration: take what is still in flight
            station.poll(0.05)
            if station.t_s >= scenario.duration_s - 0.1:
                break
        for child in (sitl, fc):
            if child.returncode is not None:
                return (f"{child.name} exited with code {child.returncode} at t = {t:.2f} s:\n"
                        f"{child.tail()}")
    if progress:
        progress(station.t_s, station.truth.get("beta_deg", float("nan")))
    return None
