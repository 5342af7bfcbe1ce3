"""`autogyro-sitl` (also `python -m sitl`): the SITL process's command line."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from mavlink_io.endpoint import PortInUseError
from mavlink_io.identity import (
    HIL_PORT,
    MAX_INSTANCE,
    TRUTH_PORT,
    instance_error,
    instance_port,
    instance_system_id,
    sysid_error,
)

from . import __version__
from .model.params import ParameterError, VehicleParams, load_params
from .model.trim import TrimError
from .process import (
    Sitl,
    SitlOptions,
    ignore_late_stops,
    install_signal_handlers,
    report,
    stats_json,
)
from .trim_cache import cached_trim
from .vehicle_faults import FaultError, load_faults


def _speed(text: str) -> float | None:
    if text == "max":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speed {text!r}: a number > 0 or 'max'") from None
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"--speed {text!r}: must be > 0 (or 'max')")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="autogyro-sitl",
        description="The SITL process: integrates the 52-state tethered-autogyro model from trim, "
                    "simulates noisy IMU, magnetometer, barometer and GPS, and speaks MAVLink: "
                    f"HIL_SENSOR/HIL_GPS to the flight controller on UDP {HIL_PORT} (it listens), "
                    f"braking torques back in HIL_ACTUATOR_CONTROLS, ground truth and SIM_* "
                    f"parameters on its own stream to UDP {TRUTH_PORT}.")
    p.add_argument("--version", action="version", version=f"autogyro-sitl {__version__}")
    p.add_argument("--params", metavar="FILE",
                   help="vehicle parameter file (TOML; `autogyro params` lists every key)")
    p.add_argument("--faults", metavar="FILE",
                   help="vehicle faults to inject: a TOML file of [[faults]] tables, as in a "
                        "scenario (brake_stuck, brake_dead, sensor_stuck, sensor_dropout, "
                        "gps_outage, gust)")
    p.add_argument("--beta", type=float, default=4.5, metavar="DEG",
                   help="trim pitch, deg (default 4.5)")
    p.add_argument("--speed", type=_speed, default=1.0, metavar="N|max",
                   help="1 = real time (default), N = N x real time, max = as fast as the "
                        "flight controller answers")
    p.add_argument("--instance", type=int, default=0, metavar="N",
                   help=f"vehicle N of several (0-{MAX_INSTANCE}, default 0): system id 1 + N, "
                        f"HIL port {HIL_PORT} + N, truth port {TRUTH_PORT} + N")
    p.add_argument("--sysid", type=int, metavar="ID",
                   help="MAVLink system id, exactly (default 1 + instance; give the flight "
                        "controller the same)")
    p.add_argument("--seed", type=int, default=0, metavar="N",
                   help="sensor-noise and turbulence seed (default 0)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="stop after S simulated seconds (default: run until SIGINT/SIGTERM)")
    p.add_argument("--dt-ms", type=float, default=4.0, metavar="MS",
                   help="physics step = IMU period, ms (default 4: 250 Hz)")
    p.add_argument("--hil-port", type=int, metavar="PORT",
                   help=f"HIL port, exactly (default {HIL_PORT} + instance)")
    p.add_argument("--truth-port", type=int, metavar="PORT",
                   help=f"where the truth stream goes, exactly (default {TRUTH_PORT} + "
                        f"instance)")
    p.add_argument("--free-run", action="store_true",
                   help="integrate in real time before the flight controller answers (default: "
                        "hold the clock at 0 until it does, for reproducible runs)")
    p.add_argument("--lockstep-timeout", type=float, default=1.0, metavar="S",
                   help="after S s without an answer, release the brakes and run free (default 1)")
    p.add_argument("--resend-ms", type=float, default=20.0, metavar="MS",
                   help="in lockstep, resend a step's sensors after MS ms without its answer "
                        "(default 20)")
    p.add_argument("--progress", type=float, default=10.0, metavar="S",
                   help="a progress line on stderr every S wall seconds (default 10; 0: none)")
    p.add_argument("--stats", metavar="FILE", help="write the run's statistics as JSON")
    p.add_argument("--trim-file", metavar="FILE",
                   help="write the trim (state, steady brakes, rotor speeds) as JSON before "
                        "the ready line, so a flight controller can start its integrators there")
    return p


def _write_trim(path: str, start) -> None:
    Path(path).write_text(json.dumps({
        "beta_deg": start.beta_deg, "wind_m_s": start.wind_m_s,
        "brakes_nm": start.brakes_nm.tolist(),
        "rotor_speed_rad_s": start.rotor_speed_rad_s.tolist(),
        "x": start.x.tolist()}) + "\n")


def _initial(args) -> tuple[VehicleParams, tuple]:
    """Parameters and vehicle faults."""
    params = load_params(args.params) if args.params else VehicleParams()
    return params, load_faults(args.faults) if args.faults else ()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        for problem in (instance_error(args.instance),
                        sysid_error(instance_system_id(args.instance, args.sysid))):
            if problem:
                raise ParameterError(problem)
        if args.progress < 0.0:
            raise ParameterError(f"--progress {args.progress}: must be >= 0 s")
        if not 0.1 <= args.dt_ms <= 20.0:
            raise ParameterError(f"--dt-ms {args.dt_ms}: must be in [0.1, 20]")
        if not 1.0 <= args.resend_ms <= 1000.0:
            raise ParameterError(f"--resend-ms {args.resend_ms}: must be in [1, 1000]")
        params, faults = _initial(args)
        start = cached_trim(params, args.beta)
        options = SitlOptions(speed=args.speed, seed=args.seed, dt_s=args.dt_ms / 1000.0,
                              hil_port=instance_port(HIL_PORT, args.instance, args.hil_port),
                              truth_port=instance_port(TRUTH_PORT, args.instance,
                                                       args.truth_port),
                              free_run=args.free_run,
                              lockstep_timeout_s=args.lockstep_timeout,
                              resend_s=args.resend_ms / 1000.0,
                              duration_s=args.duration, faults=faults,
                              system_id=instance_system_id(args.instance, args.sysid),
                              progress_s=args.progress)
        sitl = Sitl(params, start.x, options, brakes_nm=start.brakes_nm)
    except (ParameterError, FaultError, TrimError, PortInUseError, ValueError) as err:
        print(f"autogyro-sitl: error: {err}", file=sys.stderr)
        return 2
    install_signal_handlers(sitl)
    if args.trim_file:
        _write_trim(args.trim_file, start)
    print(f"autogyro-sitl: ready, HIL on UDP {options.host}:{sitl.hil.port}, truth to "
          f"{options.host}:{options.truth_port} from port {sitl.truth_link.port}",
          file=sys.stderr, flush=True)
    try:
        stats = sitl.run()
    finally:
        sitl.close()
        ignore_late_stops()
    if args.stats:  # first: the console may be gone (a killed parent's pipe)
        Path(args.stats).write_text(stats_json(stats) + "\n")
    try:
        report(stats)
    except BrokenPipeError:
        pass
    return 3 if stats.diverged else 0


if __name__ == "__main__":
    sys.exit(main())
