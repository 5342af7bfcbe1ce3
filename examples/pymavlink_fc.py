"""A flight controller of your own for autogyro-sitl, in plain pymavlink (none of our code).

    autogyro run tests/scenarios/own_fc.toml --fc-command "python examples/pymavlink_fc.py"

The whole contract of the SITL's HIL link (PX4's simulator API, in lockstep):
  1. send something (a HEARTBEAT) to the SITL's HIL port, so it knows where to answer;
  2. answer every HIL_SENSOR with one HIL_ACTUATOR_CONTROLS carrying the same time_usec:
     controls[0..3] = the braking torques u_1..u_4 of rotors A, B, D, E in Nm (1 Nm full
     scale), each in [-1, 0]; mode with MAV_MODE_FLAG_SAFETY_ARMED; flags = 1 (lockstep).
     The SITL's clock waits for the answer, so the controller may take its time.
The ground station (`autogyro run`) listens on its own port: send it HEARTBEATs so it knows
you; it sends SET_ATTITUDE_TARGET with the pitch reference (resent until echoed in
ATTITUDE_TARGET, which this example does not do).

The law is deliberately crude: pitch from a complementary filter of the gyro and the
accelerometer, a PD on it to the upwind rotor A's brake (braking A pitches down) or, past
zero, the downwind rotor B's (pitches up), around the trim's braking; the lateral rotors hold
the trim's. Ports come from the environment autogyro sets (AUTOGYRO_HIL_PORT,
AUTOGYRO_GCS_PORT, AUTOGYRO_SITL_HOST, AUTOGYRO_TRIM_FILE) or from options.
"""

import argparse
import json
import math
import os
import signal
import sys
import time

os.environ.setdefault("MAVLINK20", "1")  # the SITL speaks MAVLink 2
from pymavlink import mavutil  # noqa: E402

KP_NM_PER_RAD = 20.0
KD_NM_PER_RAD_S = 8.0
ACCEL_WEIGHT = 0.004  # per 4-ms sample: the accelerometer corrects the gyro over ~1 s
TRIM_BRAKES_NM = (-0.39, 0.0, -0.22, -0.22)  # if no trim file is given


def options() -> argparse.Namespace:
    env = os.environ.get
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--host", default=env("AUTOGYRO_SITL_HOST", "127.0.0.1"))
    p.add_argument("--hil-port", type=int, default=int(env("AUTOGYRO_HIL_PORT", "4560")))
    p.add_argument("--gcs-port", type=int, default=int(env("AUTOGYRO_GCS_PORT", "14540")))
    p.add_argument("--trim-file", default=env("AUTOGYRO_TRIM_FILE"))
    return p.parse_args()


def trim(path):
    """(beta_deg, brakes_nm) the SITL trimmed at: the steady point to control around."""
    if not path:
        return 4.5, list(TRIM_BRAKES_NM)
    with open(path) as f:
        data = json.load(f)
    return data["beta_deg"], data["brakes_nm"]


class PitchLaw:
    def __init__(self, beta_deg, brakes_nm):
        self.pitch = self.reference = math.radians(beta_deg)
        self.brakes = list(brakes_nm)
        self.last_usec = None

    def controls(self, s):
        """Braking torques for one HIL_SENSOR (FRD body axes: ygyro is the pitch rate)."""
        dt = 0.0 if self.last_usec is None else (s.time_usec - self.last_usec) * 1e-6
        self.last_usec = s.time_usec
        measured = math.atan2(s.xacc, math.hypot(s.yacc, s.zacc))  # gravity's direction
        self.pitch += s.ygyro * dt
        self.pitch += ACCEL_WEIGHT * (measured - self.pitch)
        push = KP_NM_PER_RAD * (self.reference - self.pitch) - KD_NM_PER_RAD_S * s.ygyro
        front = self.brakes[0] + push  # < 0: brake A (pitch down); > 0: brake B instead
        u = [min(0.0, front), min(0.0, -front), self.brakes[2], self.brakes[3]]
        return [max(-1.0, value) for value in u] + [0.0] * 12


def pitch_reference(msg):
    """The pitch of a SET_ATTITUDE_TARGET quaternion (w, x, y, z), rad."""
    w, x, y, z = msg.q
    return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))


def main():
    args = options()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    hil = mavutil.mavlink_connection(f"udpout:{args.host}:{args.hil_port}",
                                     source_system=1, source_component=1)
    gcs = mavutil.mavlink_connection(f"udpout:{args.host}:{args.gcs_port}",
                                     source_system=1, source_component=1)
    law = PitchLaw(*trim(args.trim_file))
    armed = mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    next_heartbeat = 0.0
    while True:
        if time.monotonic() >= next_heartbeat:
            next_heartbeat = time.monotonic() + 1.0
            for link in (hil, gcs):
                link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_KITE,
                                        mavutil.mavlink.MAV_AUTOPILOT_GENERIC, armed, 0,
                                        mavutil.mavlink.MAV_STATE_ACTIVE)
        station = gcs.recv_match(type="SET_ATTITUDE_TARGET", blocking=False)
        if station is not None:
            law.reference = pitch_reference(station)
        sensor = hil.recv_match(type="HIL_SENSOR", blocking=True, timeout=0.1)
        if sensor is not None:
            hil.mav.hil_actuator_controls_send(sensor.time_usec, law.controls(sensor),
                                               armed, 1)


if __name__ == "__main__":
    main()
