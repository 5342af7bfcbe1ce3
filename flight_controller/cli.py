"""`autogyro-fc` (also `python -m flight_controller`): the flight controller's command line."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from pathlib import Path

import numpy as np

from mavlink_io import __version__, signing
from mavlink_io.endpoint import PortInUseError
from mavlink_io.identity import (
    HIL_PORT,
    MAX_INSTANCE,
    SCRIPT_PORT,
    STATION_PORT,
    instance_error,
    instance_port,
    instance_system_id,
    station_ports,
    sysid_error,
)

from .parameters import ParameterFileError, read_parameter_file
from .process import FcOptions, FlightController


class UsageError(ValueError):
    """A bad option or file: one line, exit 2."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="autogyro-fc",
        description="The flight controller: a navigation EKF on the SITL's HIL sensors, the "
                    "paper's PI braking loops on the estimate, braking torques back in "
                    f"HIL_ACTUATOR_CONTROLS, and a MAVLink face for ground stations on UDP "
                    f"{STATION_PORT} and {SCRIPT_PORT} (SET_ATTITUDE_TARGET sets the pitch "
                    f"reference). Exits 0 when stopped (SIGINT, SIGTERM, --duration), 2 on a bad "
                    f"option or file or a taken port.")
    p.add_argument("--version", action="version", version=f"autogyro-fc {__version__}")
    p.add_argument("--sitl-port", type=int, metavar="PORT",
                   help=f"the SITL's HIL port, exactly (default {HIL_PORT} + instance)")
    p.add_argument("--instance", type=int, default=0, metavar="N",
                   help=f"vehicle N of several (0-{MAX_INSTANCE}, default 0): system id 1 + N, "
                        f"SITL port {HIL_PORT} + N, telemetry to the shared {STATION_PORT} and "
                        f"to {SCRIPT_PORT} + N")
    p.add_argument("--sysid", type=int, metavar="ID",
                   help="MAVLink system id, exactly (default 1 + instance)")
    p.add_argument("--gcs-port", type=int, action="append", metavar="PORT",
                   help=f"send telemetry to this ground-station port, exactly (repeatable; "
                        f"default {STATION_PORT} and {SCRIPT_PORT} + instance)")
    p.add_argument("--beta", type=float, default=4.5, metavar="DEG",
                   help="initial pitch reference, deg (4.5)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="control rate, Hz (default 100)")
    p.add_argument("--disarmed", action="store_true", help="start with the brakes disabled")
    p.add_argument("--initial-brakes", metavar="U1,U3",
                   help="steady braking the integrators start from, Nm (default: the trim's, "
                        "which the SITL tells on the HIL link)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="stop after S simulated seconds (default: until SIGINT/SIGTERM)")
    p.add_argument("--idle-exit", type=float, metavar="S",
                   help="stop after S wall seconds without sensors, once they have started")
    p.add_argument("--param-file", metavar="FILE",
                   help="parameters, TOML (NAME = value a line; *.json: JSON): loaded at start "
                        "if it exists (a value out of range stops the start), saved on "
                        "PREFLIGHT_STORAGE")
    p.add_argument("--gcs-timeout", type=float, default=5.0, metavar="S",
                   help="a ground station silent for S wall seconds after its last HEARTBEAT "
                        "is lost: the last reference is held and a STATUSTEXT says so (5)")
    p.add_argument("--signing-key", metavar="FILE",
                   help="sign the ground-station link (MAVLink 2): FILE holds 64 hex digits "
                        "or a passphrase (MAVProxy's `signing setup`); unsigned or wrongly "
                        "signed messages but HEARTBEAT are then refused")
    p.add_argument("--answer-every-sample", action="store_true",
                   help="answer every HIL_SENSOR, as PX4's lockstep does, instead of only the "
                        "control ticks' samples with a HIL_NEXT that names the next one "
                        "(batched lockstep: the same trajectory, fewer datagrams)")
    p.add_argument("--stats", metavar="FILE", help="write loop statistics as JSON on exit")
    return p


def _brakes(text):
    if text is None:
        return None
    try:
        u1, u3 = (float(v) for v in text.split(","))
    except ValueError:
        raise UsageError(f"--initial-brakes {text!r}: expected U1,U3 in Nm") from None
    if not (-1.0 <= u1 <= 0.0 and -1.0 <= u3 <= 0.0):
        raise UsageError("--initial-brakes: each must be in [-1, 0] Nm")
    return (u1, u3)


def _check(args) -> None:
    problems = [instance_error(args.instance),
                sysid_error(instance_system_id(args.instance, args.sysid))]
    if not 1.0 <= args.rate <= 250.0:
        problems.append(f"--rate {args.rate}: must be in [1, 250] Hz")
    if not 0.5 <= args.gcs_timeout <= 3600.0:
        problems.append(f"--gcs-timeout {args.gcs_timeout}: must be in [0.5, 3600] s")
    problems += [f"--gcs-port {port}: must be in [1, 65535]" for port in args.gcs_port or ()
                 if not 1 <= port <= 65535]
    problem = next((p for p in problems if p), None)
    if problem:
        raise UsageError(problem)


def _parameters(path: str | None) -> dict:
    """The parameter file's values (none if it does not exist yet: it is where they are saved)."""
    if path is None:
        return {}
    file = Path(path)
    if not file.exists():
        if not file.parent.is_dir():
            raise UsageError(f"--param-file {path}: its directory does not exist")
        return {}
    try:
        return read_parameter_file(file)
    except ParameterFileError as err:
        raise UsageError(f"--param-file {err}") from None


def _options(args) -> tuple[FcOptions, dict]:
    _check(args)
    key = None
    if args.signing_key:
        try:
            key = signing.load_key(args.signing_key)
        except signing.SigningKeyError as err:
            raise UsageError(f"--signing-key: {err}") from None
    options = FcOptions(sitl_port=instance_port(HIL_PORT, args.instance, args.sitl_port),
                        gcs_ports=tuple(args.gcs_port) if args.gcs_port else
                        station_ports(args.instance),
                        control_rate_hz=args.rate, beta_ref_deg=args.beta,
                        armed=not args.disarmed, initial_brakes_nm=_brakes(args.initial_brakes),
                        duration_s=args.duration, idle_exit_s=args.idle_exit,
                        param_file=args.param_file, gcs_timeout_s=args.gcs_timeout,
                        signing_key=key, batched_lockstep=not args.answer_every_sample,
                        system_id=instance_system_id(args.instance, args.sysid))
    return options, _parameters(args.param_file)


def _start(options: FcOptions, values: dict) -> FlightController:
    fc = FlightController(options)
    try:
        fc.face.params.apply(values, f"--param-file {options.param_file}")
    except ParameterFileError as err:
        fc.close()
        raise UsageError(str(err)) from None
    return fc


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        options, values = _options(args)
        fc = _start(options, values)
    except (UsageError, PortInUseError) as err:
        print(f"autogyro-fc: error: {err}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGINT, fc.stop)
    signal.signal(signal.SIGTERM, fc.stop)
    print(f"autogyro-fc: ready, system {options.system_id}, HIL to {options.host}:"
          f"{options.sitl_port} from port {fc.hil.port}, station socket {fc.face.link.port}, "
          f"stations on {', '.join(str(p) for p in options.gcs_ports)}",
          file=sys.stderr, flush=True)
    try:
        fc.run()
    finally:
        fc.close()
        # The loop is over: a late stop must not kill the exit (CPython restores the default
        # handler while it finalizes; an ignored signal stays ignored). See sitl/process.py.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    periods = fc.control_periods
    stats = {"sim_time_s": fc.sim_time_s, "control_updates": periods.count + 1,
             "euler_deg": np.degrees(fc.ekf.euler).tolist() if fc.ekf.initialised else None,
             "reference_deg": np.degrees(fc.autopilot.reference_rad).tolist(),
             "mode": fc.autopilot.mode.name,
             "altitude_target_m": _number_or_none(fc.autopilot.altitude_target_m),
             "lateral_target_m": _number_or_none(fc.autopilot.lateral_target_m),
             "parameters": {name: fc.face.params.get(name)
                            for name in fc.face.params.own_names},
             "sim_parameters": {name: value if math.isfinite(value) else None
                                for name, value in fc.relay.values.items()},
             "warnings": fc.warnings,
             "control_period_p99_ms": periods.summary_ms()["p99_ms"],
             "control_period_mean_ms": periods.summary_ms()["mean_ms"],
             "control_period_ms": periods.summary_ms(),  # from a fixed-size histogram
             "control_periods_sim_ms": {f"{us / 1e3:g}": n for us, n in
                                        sorted(fc.control_sim_periods.items())},
             "station_bad_frames": fc.face.link.counters.bad_frames,
             "station_signature_refusals": signing.refused(fc.face.link.mav),
             "hil_bad_frames": fc.hil.counters.bad_frames,
             "hil_foreign_frames": fc.foreign_hil_frames,
             "rejected_sensor_frames": fc.rejected_sensor_frames,
             "dropped_statustexts": fc.face.dropped_statustexts,
             "sensor_losses": fc.sensor_losses, "estimator_restarts": fc.estimator_restarts,
             "sensor_faults_detected": fc.health.faults_seen,
             "hil_sensor_frames": fc.clock.steps,
             "us_per_step": fc.clock.us_per_step()}
    if args.stats:  # first: the console may be gone (a killed parent's pipe)
        Path(args.stats).write_text(json.dumps(stats) + "\n")
    try:
        print(f"autogyro-fc: stopped at t = {fc.sim_time_s:.2f} s", file=sys.stderr)
    except BrokenPipeError:
        pass
    return 0


def _number_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


if __name__ == "__main__":
    sys.exit(main())
