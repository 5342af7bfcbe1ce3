"""`autogyro-fc` (also `python -m flight_controller`): the flight controller's command line."""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path

import numpy as np

from mavlink_io import signing
from mavlink_io.endpoint import PortInUseError
from mavlink_io.identity import GCS_PORTS, HIL_PORT, instance_port

from .process import FcOptions, FlightController


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="autogyro-fc",
        description="The flight controller: a navigation EKF on the SITL's HIL sensors, the "
                    "paper's PI braking loops on the estimate, braking torques back in "
                    "HIL_ACTUATOR_CONTROLS, and a MAVLink face for ground stations on UDP "
                    "14550 and 14540 (SET_ATTITUDE_TARGET sets the pitch reference).")
    p.add_argument("--sitl-port", type=int,
                   help=f"the SITL's HIL port, exactly (default {HIL_PORT} + 10 x instance)")
    p.add_argument("--instance", type=int, default=0,
                   help="adds 10*N to every default port (HIL 4560, stations 14550 and 14540)")
    p.add_argument("--gcs-port", type=int, action="append", metavar="PORT",
                   help="send telemetry to this ground-station port, exactly (repeatable; "
                        "default 14550 and 14540 + 10 x instance)")
    p.add_argument("--beta", type=float, default=4.5, help="initial pitch reference, deg (4.5)")
    p.add_argument("--rate", type=float, default=100.0, help="control rate, Hz (default 100)")
    p.add_argument("--disarmed", action="store_true", help="start with the brakes disabled")
    p.add_argument("--initial-brakes", metavar="U1,U3",
                   help="steady braking the integrators start from, Nm (e.g. the trim's)")
    p.add_argument("--duration", type=float, metavar="S",
                   help="stop after S simulated seconds (default: until SIGINT/SIGTERM)")
    p.add_argument("--idle-exit", type=float, metavar="S",
                   help="stop after S wall seconds without sensors, once they have started")
    p.add_argument("--param-file", metavar="FILE",
                   help="parameters: loaded at start if it exists, saved on PREFLIGHT_STORAGE")
    p.add_argument("--gcs-timeout", type=float, default=5.0, metavar="S",
                   help="a ground station silent for S wall seconds after its last HEARTBEAT "
                        "is lost: the last reference is held and a STATUSTEXT says so (5)")
    p.add_argument("--signing-key", metavar="FILE",
                   help="sign the ground-station link (MAVLink 2): FILE holds 64 hex digits "
                        "or a passphrase (MAVProxy's `signing setup`); unsigned or wrongly "
                        "signed messages but HEARTBEAT are then refused")
    p.add_argument("--stats", metavar="FILE", help="write loop statistics as JSON on exit")
    return p


def _brakes(text):
    if text is None:
        return None
    try:
        u1, u3 = (float(v) for v in text.split(","))
    except ValueError:
        raise SystemExit(f"autogyro-fc: error: --initial-brakes {text!r}: expected U1,U3 in Nm")
    if not (-1.0 <= u1 <= 0.0 and -1.0 <= u3 <= 0.0):
        raise SystemExit("autogyro-fc: error: --initial-brakes: each must be in [-1, 0] Nm")
    return (u1, u3)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if not 1.0 <= args.rate <= 250.0:
        raise SystemExit(f"autogyro-fc: error: --rate {args.rate}: must be in [1, 250] Hz")
    if not 0 <= args.instance <= 100:
        raise SystemExit(f"autogyro-fc: error: --instance {args.instance}: must be in [0, 100]")
    if not 0.5 <= args.gcs_timeout <= 3600.0:
        raise SystemExit(f"autogyro-fc: error: --gcs-timeout {args.gcs_timeout}: must be in "
                         f"[0.5, 3600] s")
    for port in args.gcs_port or ():
        if not 1 <= port <= 65535:
            raise SystemExit(f"autogyro-fc: error: --gcs-port {port}: must be in [1, 65535]")
    key = None
    if args.signing_key:
        try:
            key = signing.load_key(args.signing_key)
        except signing.SigningKeyError as err:
            raise SystemExit(f"autogyro-fc: error: --signing-key: {err}")
    options = FcOptions(sitl_port=instance_port(HIL_PORT, args.instance, args.sitl_port),
                        gcs_ports=tuple(args.gcs_port) if args.gcs_port else
                        tuple(instance_port(p, args.instance) for p in GCS_PORTS),
                        control_rate_hz=args.rate, beta_ref_deg=args.beta,
                        armed=not args.disarmed, initial_brakes_nm=_brakes(args.initial_brakes),
                        duration_s=args.duration, idle_exit_s=args.idle_exit,
                        param_file=args.param_file, gcs_timeout_s=args.gcs_timeout,
                        signing_key=key)
    try:
        fc = FlightController(options)
    except PortInUseError as err:
        print(f"autogyro-fc: error: {err}", file=sys.stderr)
        return 2
    if args.param_file and Path(args.param_file).exists():
        refused = fc.face.params.load(args.param_file)
        if refused:
            print(f"autogyro-fc: {args.param_file}: refused {', '.join(refused)}",
                  file=sys.stderr)
    signal.signal(signal.SIGINT, fc.stop)
    signal.signal(signal.SIGTERM, fc.stop)
    print(f"autogyro-fc: ready, HIL to {options.host}:{options.sitl_port} from port "
          f"{fc.hil.port}, station socket {fc.face.link.port}, stations on "
          f"{', '.join(str(p) for p in options.gcs_ports)}",
          file=sys.stderr, flush=True)
    try:
        fc.run()
    finally:
        fc.close()
    periods = np.array(fc.control_periods)
    stats = {"sim_time_s": fc.sim_time_s, "control_updates": len(periods) + 1,
             "euler_deg": np.degrees(fc.ekf.euler).tolist() if fc.ekf.initialised else None,
             "reference_deg": np.degrees(fc.autopilot.reference_rad).tolist(),
             "parameters": {name: fc.face.params.get(name) for name in fc.face.params.names},
             "control_period_p99_ms": float(np.percentile(periods, 99) * 1e3)
             if periods.size else None,
             "control_period_mean_ms": float(periods.mean() * 1e3) if periods.size else None,
             "control_periods_sim_ms": {f"{us / 1e3:g}": n for us, n in
                                        sorted(fc.control_sim_periods.items())},
             "station_bad_frames": fc.face.link.counters.bad_frames,
             "station_signature_refusals": signing.refused(fc.face.link.mav),
             "hil_bad_frames": fc.hil.counters.bad_frames,
             "hil_foreign_frames": fc.foreign_hil_frames,
             "rejected_sensor_frames": fc.rejected_sensor_frames,
             "dropped_statustexts": fc.face.dropped_statustexts,
             "sensor_losses": fc.sensor_losses, "estimator_restarts": fc.estimator_restarts,
             "sensor_faults_detected": fc.health.faults_seen}
    if args.stats:  # first: the console may be gone (a killed parent's pipe)
        Path(args.stats).write_text(json.dumps(stats) + "\n")
    try:
        print(f"autogyro-fc: stopped at t = {fc.sim_time_s:.2f} s", file=sys.stderr)
    except BrokenPipeError:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
