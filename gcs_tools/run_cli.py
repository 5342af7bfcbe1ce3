"""`autogyro run SCENARIO`: fly a scenario, write its log or time series, figures and summary.json.

Default: through the full MAVLink chain (SITL and flight controller as real processes, this
process the scripted ground station, everything logged to MCAP). --offline: model and
controller in one process, the controller fed the true attitude (the reference the chain must
reproduce). The output folder is locked for the run (run_folder.py). Exit codes: 0 every check
passed, 1 a check failed or the run crashed, 2 bad input (one line on stderr), 130 interrupted
(Ctrl-C: the summary and figures of what was flown are still written, its outcome
`interrupted`, the checks it did not fly `not reached`).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from .chain import run_chain
from .errors import UsageError
from .offline import SIGNALS, run_offline
from .progress import Progress
from .run_folder import claim, keep_unfinished_log
from .run_outputs import chain_summary, judged, report, write_outputs
from .scenario import Scenario, load_scenario, with_seed

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a Ctrl-C


class RunError(UsageError):
    """Options that do not go together; one line."""


def parse_speed(text: str) -> str:
    if text != "max":
        try:
            if not float(text) > 0.0:
                raise ValueError
        except ValueError:
            raise argparse.ArgumentTypeError(f"--speed {text!r}: a number > 0 or 'max'") from None
    return text


def _seed(text: str) -> int:
    try:
        seed = int(text)
    except ValueError:
        seed = -1
    if seed < 0:
        raise argparse.ArgumentTypeError(f"--seed {text!r}: a whole number >= 0")
    return seed


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = 0
    if not 1024 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"--station-port {text!r}: a UDP port in [1024, 65535]")
    return port


def _split(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"{text!r}: a number >= 0 (0: never)")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario",
                        help="scenario file (TOML), e.g. scenarios/paper_pitch_step.toml")
    parser.add_argument("--offline", action="store_true",
                        help="model and controller in one process, controller fed the true "
                             "attitude (no processes, no MAVLink; the reference for the chain)")
    parser.add_argument("--speed", type=parse_speed, metavar="max|N",
                        help="chain runs: max = lockstep as fast as it goes (default), N = N x "
                             "real time (1 = real time, for connecting MAVProxy or QGC)")
    parser.add_argument("--station-port", type=_port, action="append",
                        metavar="PORT",
                        help="chain runs: the flight controller also sends its telemetry to "
                             "this UDP port on 127.0.0.1, so a person can watch and command "
                             "with QGroundControl (14550) or `mavproxy.py --master "
                             "udpin:127.0.0.1:14550`; repeatable")
    parser.add_argument("--seed", type=_seed, metavar="N",
                        help="sensor-noise and turbulence seed, instead of the scenario's")
    parser.add_argument("--fc-command", metavar="CMD",
                        help="chain runs: start CMD as the flight controller instead of "
                             "autogyro-fc; it finds the SITL's HIL port and the station's port "
                             "in AUTOGYRO_HIL_PORT and AUTOGYRO_GCS_PORT (host: "
                             "AUTOGYRO_SITL_HOST), or as {hil_port} and {gcs_port} in CMD "
                             "(docs/flight_api.md)")
    parser.add_argument("--log-split-mb", type=_split, default=512.0, metavar="MB",
                        help="chain runs: the MCAP log rolls over to a new file past this size "
                             "(NAME.001.mcap, NAME.002.mcap, ...; each a complete log; default "
                             "512, about 3 simulated hours; 0: never)")
    parser.add_argument("--log-split-s", type=_split, default=0.0, metavar="S",
                        help="chain runs: ... or past this much simulated time per file "
                             "(default 0: by size only)")
    parser.add_argument("--out", metavar="DIR",
                        help="output directory (default: runs/<scenario name>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    _check_options(args)
    scenario = load_scenario(args.scenario, SIGNALS)
    if args.seed is not None:
        scenario = with_seed(scenario, args.seed)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    lock = claim(out)
    try:
        return _run(args, scenario, out)
    finally:
        lock.close()


def _check_options(args: argparse.Namespace) -> None:
    if args.offline:
        for option, given in (("--speed", args.speed), ("--station-port", args.station_port),
                              ("--fc-command", args.fc_command)):
            if given:
                raise RunError(f"{option} is for runs through the chain; --offline has no "
                               f"processes and runs as fast as it can")
    if args.fc_command and args.station_port:
        raise RunError("--station-port is for autogyro-fc; with --fc-command your flight "
                       "controller decides where its telemetry goes")


def _run(args: argparse.Namespace, scenario: Scenario, out: Path) -> int:
    kept = keep_unfinished_log(out, scenario.name)
    if kept is not None:
        print(f"note: an earlier run's unfinished log was kept as {kept} "
              f"(`autogyro log recover {kept}` salvages it)")
    (out / "scenario.toml").write_text(scenario.source_text)
    progress = Progress(scenario.duration_s, not args.quiet)
    if args.offline:
        summary, series, title = _offline(scenario, out, progress)
        estimate = None
    else:
        result = run_chain(scenario, out, args.speed or "max", progress,
                           tuple(args.station_port or ()), args.fc_command,
                           args.log_split_mb, args.log_split_s)
        summary, series, estimate, title = chain_summary(scenario, out, result)
    progress.close()
    write_outputs(summary, out, series, title, estimate)
    report(summary, out)
    if summary.get("interrupted"):
        return EXIT_INTERRUPTED
    return 0 if summary["passed"] else 1


def _offline(scenario: Scenario, out: Path, progress) -> tuple[dict, dict, str]:
    start = time.perf_counter()
    result = run_offline(scenario, progress)
    wall = time.perf_counter() - start
    series = result.timeseries
    np.savez_compressed(out / "timeseries.npz", **series)
    summary = judged(scenario, series, result.divergence)
    summary["mode"] = "offline"
    summary["interrupted"] = result.interrupted
    summary["passed"] = summary["passed"] and not result.interrupted
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = float(series["t_s"][-1]) / wall
    summary["trim"] = {"rotor_speed_rad_s": result.trim.rotor_speed_rad_s.tolist(),
                       "x_c_m": float(result.trim.x[0]), "z_c_m": float(result.trim.x[2]),
                       "pitch_moment_residual_nm": float(result.trim.mean_moment_nm[1])}
    return summary, series, f"{scenario.name}: offline, controller on true attitude"


