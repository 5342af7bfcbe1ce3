"""`autogyro run SCENARIO`: fly a scenario, write the time series, figures and summary.json."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from .offline import SIGNALS, run_offline
from .plots import attitude_figure, rotor_figure
from .scenario import ScenarioError, load_scenario
from .verdict import evaluate_check, json_safe, summarize


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario file (TOML), e.g. scenarios/paper_pitch_step.toml")
    parser.add_argument("--offline", action="store_true",
                        help="model and controller in one process, controller fed the true "
                             "attitude (the only mode until the MAVLink chain lands)")
    parser.add_argument("--out", metavar="DIR",
                        help="output directory (default: runs/<scenario name>)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


class _Progress:
    """Progress on stderr: simulated time, real-time factor, current beta. A bar redrawn in
    place on a terminal; a line every tenth of the run otherwise (logs stay readable)."""

    def __init__(self, duration: float, enabled: bool):
        self.duration, self.enabled = duration, enabled
        self.tty = sys.stderr.isatty()
        self.start = time.perf_counter()
        self.last_draw = -1.0
        self.next_line = 0.0

    def __call__(self, t: float, beta_deg: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        text = (f"{t:7.0f}/{self.duration:.0f} s  {t / max(now - self.start, 1e-9):5.0f}x "
                f"real time  beta {beta_deg:6.3f} deg")
        if self.tty and (now - self.last_draw >= 0.2 or t >= self.duration):
            self.last_draw = now
            bar = "#" * int(30 * t / self.duration)
            sys.stderr.write(f"\r[{bar:<30}] {text}")
            sys.stderr.flush()
        elif not self.tty and t >= self.next_line:
            self.next_line += self.duration / 10.0
            sys.stderr.write(f"  {text}\n")

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")


def main(args: argparse.Namespace) -> int:
    if not args.offline:
        raise ScenarioError("the full MAVLink chain is not available yet: run with --offline")
    scenario = load_scenario(args.scenario, SIGNALS)
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    out.mkdir(parents=True, exist_ok=True)
    progress = _Progress(scenario.duration_s, not args.quiet)
    start = time.perf_counter()
    result = run_offline(scenario, progress)
    progress.close()
    wall = time.perf_counter() - start
    series = result.timeseries
    np.savez_compressed(out / "timeseries.npz", **series)
    checks = [evaluate_check(c, series) for c in scenario.checks]
    summary = summarize(scenario, series, checks, divergence=result.divergence)
    summary["wall_time_s"] = wall
    summary["real_time_factor"] = float(series["t_s"][-1]) / wall
    summary["trim"] = {"rotor_speed_rad_s": result.trim.rotor_speed_rad_s.tolist(),
                       "x_c_m": float(result.trim.x[0]), "z_c_m": float(result.trim.x[2]),
                       "pitch_moment_residual_nm": float(result.trim.mean_moment_nm[1])}
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=2) + "\n")
    (out / "scenario.toml").write_text(scenario.source_text)
    title = f"{scenario.name}: offline, controller on true attitude"
    attitude_figure(series, out / "attitude_control.png", title)
    rotor_figure(series, out / "rotor_states.png", title)
    _report(summary, out)
    return 0 if summary["passed"] else 1


def _report(summary: dict, out: Path) -> None:
    for check in summary["checks"]:
        mark = "PASS" if check["passed"] else "FAIL"
        print(f"{mark}  {check['name']}: {check['stat']} of {check['signal']} over "
              f"{check['window_s'][0]:g}-{check['window_s'][1]:g} s = {check['value']:.4g}")
    if summary["diverged"]:
        print(f"FAIL  run diverged: {summary['diverged']}")
    print(f"{summary['duration_s']:.0f} s simulated in {summary['wall_time_s']:.1f} s "
          f"({summary['real_time_factor']:.0f}x real time); results in {out}/")
