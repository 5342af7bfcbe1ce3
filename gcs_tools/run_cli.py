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
import json
import time
from pathlib import Path

import numpy as np

from .chain import INTERRUPTED, run_chain
from .errors import UsageError
from .flight_log import json_safe
from .log_series import estimator_error, series_from_log
from .offline import SIGNALS, run_offline
from .plots import attitude_figure, estimator_figure, rotor_figure
from .progress import Progress
from .run_folder import claim, keep_unfinished_log
from .scenario import Scenario, load_scenario
from .verdict import evaluate_check, summarize

EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a Ctrl-C


def _speed(text: str) -> str:
    if text != "max":
        try:
            if not float(text) > 0.0:
                raise ValueError
        except ValueError:
            raise argparse.ArgumentTypeError(f"--speed {text!r}: a number > 0 or 'max'") from None
    return text


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        port = 0
    if not 1024 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"--station-port {text!r}: a UDP port in [1024, 65535]")
    return port


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario",
                        help="scenario file (TOML), e.g. scenarios/paper_pitch_step.toml")
    parser.add_argument("--offline", action="store_true",
                        help="model and controller in one process, controller fed the true "
                             "attitude (no processes, no MAVLink; the reference for the chain)")
    parser.add_argument("--speed", type=_speed, metavar="max|N",
                        help="chain runs: max = lockstep as fast as it goes (default), N = N x "
                             "real time (1 = real time, for connecting MAVProxy or QGC)")
    parser.add_argument("--station-port", type=_port, action="append",
                        metavar="PORT",
                        help="chain runs: the flight controller also sends its telemetry to "
                             "this UDP port on 127.0.0.1, so a person can watch and command "
                             "with QGroundControl (14550) or `mavproxy.py --master "
                             "udpin:127.0.0.1:14550`; repeatable")
    parser.add_argument("--out", metavar="DIR",
                        help="output directory (default: runs/<scenario name>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def draw_figures(series: dict, out: Path, title: str, estimate: dict | None = None) -> None:
    attitude_figure(series, out / "attitude_control.png", title)
    rotor_figure(series, out / "rotor_states.png", title)
    if estimate is not None and estimate["t_s"].size > 1:
        estimator_figure(series, estimate, out / "estimator.png", title)


class RunError(UsageError):
    """Options that do not go together; one line."""


def _check_options(args) -> None:
    if args.offline:
        for option, given in (("--speed", args.speed), ("--station-port", args.station_port)):
            if given:
                raise RunError(f"{option} is for runs through the chain; --offline has no "
                               f"processes and runs as fast as it can")


def main(args: argparse.Namespace) -> int:
    _check_options(args)
    scenario = load_scenario(args.scenario, SIGNALS)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    lock = claim(out)
    try:
        return _run(args, scenario, out)
    finally:
        lock.close()


def _run(args, scenario: Scenario, out: Path) -> int:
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
        summary, series, estimate, title = _chain(scenario, out, args.speed or "max", progress,
                                                  tuple(args.station_port or ()))
    progress.close()
    summary["outcome"] = outcome(summary)
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=2) + "\n")
    if series is not None and series["t_s"].size > 1:
        draw_figures(series, out, title, estimate)
    _report(summary, out)
    if summary.get("interrupted"):
        return EXIT_INTERRUPTED
    return 0 if summary["passed"] else 1


def outcome(summary: dict) -> str:
    """controlled (every check holds), degraded (flying, some check fails), crashed (the
    model left its physical range, or a process died, with the reason), or interrupted (Ctrl-C
    before the end: its checks are judged only where their windows were flown)."""
    if summary.get("interrupted"):
        return "interrupted"
    if summary.get("diverged"):
        return f"crashed: {summary['diverged']}"
    if summary.get("failure"):
        return f"crashed: {summary['failure']}"
    return "controlled" if summary.get("passed") else "degraded"


def _judged(scenario: Scenario, series: dict, divergence=None) -> dict:
    checks = [evaluate_check(c, series, scenario.record_interval_s) for c in scenario.checks]
    if series["t_s"].size < 2:  # nothing flown to summarise
        return {"scenario": scenario.name, "duration_s": 0.0, "checks": checks,
                "diverged": None if divergence is None else str(divergence), "passed": False}
    return summarize(scenario, series, checks, divergence=divergence)


def _offline(scenario: Scenario, out: Path, progress) -> tuple[dict, dict, str]:
    start = time.perf_counter()
    result = run_offline(scenario, progress)
    wall = time.perf_counter() - start
    series = result.timeseries
    np.savez_compressed(out / "timeseries.npz", **series)
    summary = _judged(scenario, series, result.divergence)
    summary["mode"] = "offline"
    summary["interrupted"] = result.interrupted
    summary["passed"] = summary["passed"] and not result.interrupted
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = float(series["t_s"][-1]) / wall
    summary["trim"] = {"rotor_speed_rad_s": result.trim.rotor_speed_rad_s.tolist(),
                       "x_c_m": float(result.trim.x[0]), "z_c_m": float(result.trim.x[2]),
                       "pitch_moment_residual_nm": float(result.trim.mean_moment_nm[1])}
    return summary, series, f"{scenario.name}: offline, controller on true attitude"


def _chain(scenario: Scenario, out: Path, speed: str, progress, station_ports):
    result = run_chain(scenario, out, speed, progress, station_ports)
    series, estimate = series_from_log(result.log_path)
    summary = _judged(scenario, series, result.sitl_stats.get("diverged"))
    if series["t_s"].size >= 2:
        np.savez_compressed(out / "timeseries.npz", **series)
    summary["mode"] = "chain"
    summary["interrupted"] = result.failure == INTERRUPTED
    summary["failure"] = None if summary["interrupted"] else result.failure
    summary["passed"] = bool(summary.get("passed")) and result.failure is None
    summary["station_events"] = result.station_events
    summary["log"] = str(result.log_path)
    summary["wall_time_s"] = result.wall_time_s
    summary["real_time_factor"] = result.sim_time_s / max(result.wall_time_s, 1e-9)
    summary["chain"] = _chain_figures(result, series, estimate)
    title = f"{scenario.name}: full MAVLink chain, controller on the EKF estimate"
    return summary, (series if series["t_s"].size >= 2 else None), estimate, title


def _chain_figures(result, series: dict, estimate: dict) -> dict:
    sitl, fc = result.sitl_stats, result.fc_stats
    figures = {"sim_time_s": result.sim_time_s,
               "lockstep_real_time_factor": sitl.get("lockstep_real_time_factor"),
               "lockstep_resends": sitl.get("resends"), "lockstep_losses":
                   sitl.get("lockstep_losses"), "stale_controls": sitl.get("stale_controls"),
               "bad_frames": sitl.get("bad_frames"), "station_resends": result.station_resends,
               "control_period_p99_ms": fc.get("control_period_p99_ms"),
               "statustexts": result.statustexts[-20:]}
    if series["t_s"].size >= 2:
        figures["estimator_error_deg"] = estimator_error(series, estimate, after_s=10.0)
    return figures


def _report_check(check: dict) -> None:
    window = (f"{check['name']}: {check['stat']} of {check['signal']} over "
              f"{check['window_s'][0]:g}-{check['window_s'][1]:g} s")
    if check["passed"] is None:
        print(f"NOT REACHED  {window} (flown to {check['flown_to_s']:.1f} s)")
    else:
        print(f"{'PASS' if check['passed'] else 'FAIL'}  {window} = {check['value']:.4g}")


def _report(summary: dict, out: Path) -> None:
    for event in summary.get("station_events") or ():
        print(f"station  t = {event['t_s']:.1f} s: {event['what']}")
    for check in summary["checks"]:
        _report_check(check)
    if summary.get("diverged"):
        print(f"FAIL  run diverged: {summary['diverged']}")
    if summary.get("failure"):
        print(f"FAIL  {summary['failure']}")
    print(f"outcome: {summary['outcome']}")
    chain = summary.get("chain")
    if chain and "estimator_error_deg" in chain:
        e = chain["estimator_error_deg"]
        print(f"estimator RMS error: xi {e['xi_deg']['rms']:.4f}, beta {e['beta_deg']['rms']:.4f},"
              f" chi {e['chi_deg']['rms']:.4f} deg over {e['samples']} samples")
    print(f"{summary.get('duration_s', 0.0):.0f} s simulated in {summary['wall_time_s']:.1f} s "
          f"({summary.get('real_time_factor', 0.0):.1f}x real time); results in {out}/")
