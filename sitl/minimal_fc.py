"""A minimal flight controller for the HIL link: answers every HIL_SENSOR, nothing else.

For benchmarks and link tests (the real one is `autogyro-fc`). Its torques are a fixed pattern
plus a small, deterministic term in the measured pitch rate, so the trajectory depends on the
sensor stream and a run is reproducible only if the stream is. Duplicated HIL_SENSORs (resends)
get the same answer again. `--drop P` discards a fraction P of the sensor packets it receives
and of the answers it sends (seeded), to exercise the SITL's resend path.

    python -m sitl.minimal_fc --sitl-port 4560 [--drop 0.1] [--seed 1]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from mavlink_io.endpoint import MavlinkEndpoint, mavlink
from mavlink_io.hil import encode_controls
from mavlink_io.identity import FC_COMPONENT_ID, LOOPBACK, SPIN_S, SYSTEM_ID

BASE_BRAKES_NM = np.array([-0.41, 0.0, -0.21, -0.21])  # near the trim's steady braking
PITCH_RATE_GAIN = 2.0  # Nm per rad/s of pitch rate on rotor A


def brakes_for(sensor) -> np.ndarray:
    u = BASE_BRAKES_NM.copy()
    u[0] += PITCH_RATE_GAIN * sensor.ygyro
    return np.clip(u, -1.0, 0.0)


def serve(sitl_port: int, drop: float, seed: int, idle_exit_s: float, host: str = LOOPBACK) -> int:
    link = MavlinkEndpoint(remote=(host, sitl_port), system_id=SYSTEM_ID,
                           component_id=FC_COMPONENT_ID)
    rng = np.random.default_rng(seed)
    heartbeat = link.mav.heartbeat_encode(mavlink.MAV_TYPE_GENERIC, mavlink.MAV_AUTOPILOT_GENERIC,
                                          0, 0, mavlink.MAV_STATE_ACTIVE)
    answered: dict[int, object] = {}
    last_heard = time.monotonic()
    next_beat = 0.0
    replies = 0
    while True:
        now = time.monotonic()
        if now >= next_beat:
            link.send(heartbeat)
            next_beat = now + 1.0
        if replies and now - last_heard > idle_exit_s:
            break
        for msg, _, _ in link.receive(0.2, spin_s=SPIN_S):
            if msg.get_type() != "HIL_SENSOR":
                continue
            last_heard = time.monotonic()
            if drop and rng.random() < drop:
                continue
            t = msg.time_usec
            if t not in answered:
                answered = {t: encode_controls(link.mav, t, brakes_for(msg))}
            if drop and rng.random() < drop:
                continue
            link.send(answered[t])
            replies += 1
    link.close()
    return replies


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m sitl.minimal_fc", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sitl-port", type=int, default=4560)
    p.add_argument("--drop", type=float, default=0.0, help="fraction of packets lost, each way")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--idle-exit", type=float, default=3.0,
                   help="exit after this many seconds without sensors (once started)")
    args = p.parse_args(argv)
    if not 0.0 <= args.drop < 1.0:
        raise SystemExit("--drop must be in [0, 1)")
    replies = serve(args.sitl_port, args.drop, args.seed, args.idle_exit)
    print(f"minimal_fc: answered {replies} HIL_SENSOR messages", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
