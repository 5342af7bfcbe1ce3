"""`autogyro bench`: how fast the model runs, and the step-size study that chose its step.

Timings come from compiled loops (no Python between evaluations), best of several repeats, on
one core. The figures printed here are the ones quoted in the README and the issue notes.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from mavlink_io.endpoint import free_udp_ports
from sitl.model import layout
from sitl.model.derivative import evaluate
from sitl.model.model import DivergenceError, Model
from sitl.model.packing import N_OUT, OUT_INFLOW_PASSES
from sitl.model.params import VehicleParams, load_params
from sitl.model.simulation import reference_solution, simulate
from sitl.model.states import representative_state

DEFAULT_SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "wind_step.toml"
DEFAULT_DT_S = 0.01  # chosen by the step-size study (docs/step_size.md)


@njit(cache=True)
def _evaluate_many(n, x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades,
                   free):
    xdot = np.empty(x.shape[0])
    out = np.zeros(N_OUT)
    passes = 0.0
    for _ in range(n):
        evaluate(x, u, wind, p, hub_pos, spin, frame_inertia, elem_s, elem_ds, n_blades, free,
                 xdot, out)
        passes += out[OUT_INFLOW_PASSES]
    return passes / n


@dataclass(frozen=True)
class BenchResult:
    us_per_derivative: float
    us_per_step: float
    dt_s: float
    inflow_passes: float

    @property
    def real_time_factor(self) -> float:
        return self.dt_s / (self.us_per_step * 1e-6)


def _best_of(repeats: int, fun) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fun()
        best = min(best, time.perf_counter() - start)
    return best


def run_benchmark(dt_s: float = DEFAULT_DT_S, sim_seconds: float = 20.0, repeats: int = 3,
                  n_evaluations: int = 20000, params: VehicleParams | None = None) -> BenchResult:
    """Times f and the RK4 step on a flying state (after 2 s of flight, so the flaps move)."""
    model = Model(params)
    wind, u = model.default_wind, np.zeros(layout.N_ROTORS)
    x = model.advance(representative_state(model.params), 0.0, dt_s, int(2.0 / dt_s), u, wind).x
    args = model._args()
    _evaluate_many(1, x, u, wind, *args)  # compile, or load from the cache
    per_eval = _best_of(repeats, lambda: _evaluate_many(n_evaluations, x, u, wind, *args))
    passes = _evaluate_many(100, x, u, wind, *args)
    n_steps = int(round(sim_seconds / dt_s))
    per_run = _best_of(repeats, lambda: model.advance(x, 0.0, dt_s, n_steps, u, wind))
    return BenchResult(per_eval / n_evaluations * 1e6, per_run / n_steps * 1e6, dt_s, passes)


def step_size_errors(final: np.ndarray, ref: np.ndarray) -> dict:
    """The study's error measures between two states."""
    err = np.abs(np.asarray(final) - np.asarray(ref))
    return {"position_m": float(err[layout.POSITION].max()),
            "attitude_deg": float(np.degrees(err[layout.ATTITUDE].max())),
            "flap_deg": float(np.degrees(err[layout.THETA.ravel()].max())),
            "rotor_speed_rad_s": float(err[layout.PSI_DOT].max())}


def step_study_rows(t_end_s: float = 10.0, steps_ms=(2.5, 5.0, 10.0, 20.0, 50.0, 100.0)):
    """RK4 error after t_end against solve_ivp (DOP853, rtol = atol = 1e-11), one dict per step;
    a step that diverges gives NaN errors."""
    model = Model()
    x0 = representative_state()
    ref = reference_solution(model, x0, t_end_s, t_eval=[t_end_s], rtol=1e-11, atol=1e-11).x[-1]
    rows = []
    for dt_ms in steps_ms:
        dt = dt_ms / 1000.0
        try:
            final = simulate(model, x0, t_end_s, dt, sample_every=int(round(t_end_s / dt))).x[-1]
            errors = step_size_errors(final, ref)
        except DivergenceError:
            errors = dict.fromkeys(("position_m", "attitude_deg", "flap_deg",
                                    "rotor_speed_rad_s"), float("nan"))
        rows.append({"dt_ms": float(dt_ms), **errors})
    return rows


def step_size_table(rows) -> str:
    """The study as a markdown table."""
    lines = ["| dt (ms) | position (m) | attitude (deg) | flap (deg) | rotor speed (rad/s) |",
             "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['dt_ms']:g} | {r['position_m']:.1e} | {r['attitude_deg']:.1e} "
                     f"| {r['flap_deg']:.1e} | {r['rotor_speed_rad_s']:.1e} |")
    return "\n".join(lines)


PLAIN_RESPONDER = Path(__file__).resolve().parents[1] / "examples" / "pymavlink_fc.py"


def _responder_command(responder: str, hil_port: int, gcs_port: int) -> list[str]:
    """The flight controller answering the SITL: the project's minimal one (its own spinning
    endpoint) or an outside one written with plain pymavlink (examples/pymavlink_fc.py)."""
    import sys

    if responder == "minimal":
        return [sys.executable, "-m", "sitl.minimal_fc", "--sitl-port", str(hil_port)]
    return [sys.executable, str(PLAIN_RESPONDER), "--hil-port", str(hil_port), "--gcs-port",
            str(gcs_port)]


def run_link_benchmark(sim_seconds: float, speed: str, responder: str = "minimal") -> dict:
    """SITL and a flight controller (see _responder_command) as real processes on loopback;
    the SITL's stats."""
    import json
    import subprocess
    import sys
    import tempfile

    hil, truth, gcs = free_udp_ports(3)
    with tempfile.TemporaryDirectory() as tmp:
        stats = f"{tmp}/stats.json"
        fc = subprocess.Popen(_responder_command(responder, hil, gcs),
                              stderr=subprocess.DEVNULL)
        try:
            sitl = subprocess.run([sys.executable, "-m", "sitl", "--hil-port", str(hil),
                                   "--truth-port", str(truth), "--speed", speed, "--duration",
                                   str(sim_seconds), "--stats", stats],
                                  capture_output=True, text=True)
        finally:
            if responder != "minimal":  # the minimal one exits once the sensors stop
                fc.terminate()
            fc.wait(timeout=30)
        if sitl.returncode != 0:
            raise SystemExit(f"autogyro bench: the SITL failed: {sitl.stderr.strip()}")
        with open(stats) as f:
            return json.load(f)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--dt", type=float, default=DEFAULT_DT_S * 1000.0, metavar="MS",
                        help="integration step in milliseconds (default: %(default)g)")
    parser.add_argument("--seconds", type=float, default=20.0,
                        help="simulated seconds per timed run (default: %(default)g)")
    parser.add_argument("--repeats", type=int, default=3,
                        help="timed repeats; the best is reported (default: %(default)d)")
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file (default: built-in)")
    parser.add_argument("--lockstep", type=float, metavar="S", nargs="?", const=20.0,
                        help="also time the SITL in lockstep for S simulated s (20), answered at "
                             "250 Hz by the project's minimal flight controller and then by an "
                             "outside one in plain pymavlink (examples/pymavlink_fc.py)")
    parser.add_argument("--realtime", type=float, metavar="S", nargs="?", const=60.0,
                        help="also run the SITL in real time for S s and report the largest gap "
                             "between simulated and wall time (60)")
    parser.add_argument("--chain", metavar="SCENARIO", nargs="?", const=str(DEFAULT_SCENARIO),
                        help="instead, fly SCENARIO through the real chain (SITL, flight "
                             "controller, logging station) and print each process's per-step "
                             "breakdown; the last line reads 'chain real-time factor: N' "
                             "(default scenario: scenarios/wind_step.toml, 600 s)")
    parser.add_argument("--speed", default="max", metavar="max|N",
                        help="with --chain: max = lockstep as fast as it goes (default), N = N x "
                             "real time (for the CPU a real-time run takes)")
    parser.add_argument("--step-study", action="store_true",
                        help="also print the step-size study (error vs step against solve_ivp)")


def main(args: argparse.Namespace) -> int:
    if args.dt <= 0 or args.seconds <= 0 or args.repeats < 1:
        raise SystemExit("autogyro bench: error: --dt and --seconds must be > 0, --repeats >= 1")
    params = load_params(args.params) if args.params else None
    if args.step_study:
        print("Step-size study: RK4 state error after 10 s from a flying state, against "
              "solve_ivp DOP853 (rtol = atol = 1e-11)")
        print(step_size_table(step_study_rows()))
        print()
    if args.realtime:
        rt = run_link_benchmark(args.realtime, "1")
        print(f"SITL real time: {rt['sim_time_s']:.1f} s, largest gap between simulated and "
              f"wall time {rt['max_gap_s'] * 1000:.2f} ms, {rt['overruns']} overruns")
    if args.lockstep:
        for responder, who in (("minimal", "the project's minimal flight controller"),
                               ("plain", "a plain-pymavlink flight controller "
                                         "(examples/pymavlink_fc.py)")):
            ls = run_link_benchmark(args.lockstep, "max", responder)
            print(f"SITL lockstep with {who}: {ls['lockstep_real_time_factor']:.1f}x real time "
                  f"({ls['lockstep_steps']} HIL_SENSOR/HIL_ACTUATOR_CONTROLS exchanges at "
                  f"250 Hz)")
    result = run_benchmark(args.dt / 1000.0, args.seconds, args.repeats, params=params)
    print(f"state derivative: {result.us_per_derivative:.1f} us per evaluation "
          f"({result.inflow_passes:.1f} blade-element passes over the 4 rotors)")
    print(f"RK4 step: {result.us_per_step:.1f} us per step (4 evaluations)")
    print(f"model real-time factor: {result.real_time_factor:.0f} at dt = {args.dt:g} ms")
    return 0
