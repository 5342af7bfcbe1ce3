"""Hostile MAVLink: a seeded, bounded stream of malformed and abusive datagrams.

Kinds (each a function of the generator, returning one datagram):
    noise        random bytes, 1-280 long
    truncated    a valid frame cut anywhere
    bad_crc      a valid frame with one payload or CRC byte flipped
    unknown_id   a well-formed MAVLink 2 header for a message id no dialect has
    non_finite   valid frames whose float fields are NaN, +-Inf or 1e38 (attitude target,
                 parameter set, actuator controls, sensors, commands)
    wrong_target valid commands, parameter sets and references addressed to system 42
    replay       earlier valid frames sent again, in a shuffled order
The "valid" frames are well-formed but must change nothing: parameter sets out of range,
unassigned command ids, attitude targets outside the reference limits, list requests,
actuator controls for times that never were, heartbeats. (An in-range PARAM_SET from an
unauthenticated station is a legitimate command: turn signing on to refuse those.)
"""

from __future__ import annotations

import math

import numpy as np

from mavlink_io.endpoint import mavlink

KINDS = ("noise", "truncated", "bad_crc", "unknown_id", "non_finite", "wrong_target", "replay")
BAD_FLOATS = (math.nan, math.inf, -math.inf, 1e38, -1e38)


class HostileStream:
    def __init__(self, rng: np.random.Generator, sender_system: int = 200):
        self.rng = rng
        self.mav = mavlink.MAVLink(None, srcSystem=sender_system, srcComponent=1)
        self.history: list[bytes] = []
        self.counts = {kind: 0 for kind in KINDS}

    def next(self) -> bytes:
        kind = KINDS[int(self.rng.integers(len(KINDS)))]
        self.counts[kind] += 1
        return getattr(self, f"_{kind}")()

    def _valid(self, target: int = 1) -> bytes:
        rng, mav = self.rng, self.mav
        choice = int(rng.integers(6))
        if choice == 0:
            value = float(rng.uniform(1e7, 1e9)) * (1 if rng.random() < 0.5 else -1)
            msg = mav.param_set_encode(target, 1, b"KP_BETA", value, 9)
        elif choice == 1:
            msg = mav.command_long_encode(target, 1, int(rng.integers(45000, 50000)), 0,
                                          *rng.uniform(-10, 10, 7))
        elif choice == 2:  # pitch 40-80 deg: outside any reference limit
            pitch = math.radians(float(rng.uniform(40, 80)))
            q = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
            msg = mav.set_attitude_target_encode(0, target, 1, 0, q, 0, 0, 0, 0)
        elif choice == 3:
            msg = mav.param_request_list_encode(target, 1)
        elif choice == 4:
            msg = mav.hil_actuator_controls_encode(int(rng.integers(0, 2**40)),
                                                   list(rng.uniform(-2, 1, 16)), 128, 1)
        else:
            msg = mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                         mavlink.MAV_STATE_ACTIVE)
        frame = msg.pack(mav)
        self.history.append(frame)
        del self.history[:-64]
        return frame

    def _noise(self) -> bytes:
        return self.rng.bytes(int(self.rng.integers(1, 281)))

    def _truncated(self) -> bytes:
        frame = self._valid()
        return frame[: int(self.rng.integers(1, len(frame)))]

    def _bad_crc(self) -> bytes:
        frame = bytearray(self._valid())
        i = int(self.rng.integers(10, len(frame)))
        frame[i] ^= int(self.rng.integers(1, 256))
        return bytes(frame)

    def _unknown_id(self) -> bytes:
        length = int(self.rng.integers(0, 40))
        msg_id = int(self.rng.integers(50000, 2**24))
        header = bytes([0xFD, length, 0, 0, int(self.rng.integers(256)), 200, 1,
                        msg_id & 0xFF, (msg_id >> 8) & 0xFF, msg_id >> 16])
        return header + self.rng.bytes(length + 2)

    def _bad(self) -> float:
        return BAD_FLOATS[int(self.rng.integers(len(BAD_FLOATS)))]

    def _non_finite(self) -> bytes:
        mav, bad = self.mav, self._bad
        choice = int(self.rng.integers(5))
        if choice == 0:
            msg = mav.set_attitude_target_encode(0, 1, 1, 0, [bad(), bad(), bad(), bad()],
                                                 bad(), bad(), bad(), bad())
        elif choice == 1:
            msg = mav.param_set_encode(1, 1, b"KP_BETA", bad(), 9)
        elif choice == 2:
            msg = mav.hil_actuator_controls_encode(0, [bad() for _ in range(16)], 128, 1)
        elif choice == 3:
            msg = mav.hil_sensor_encode(1, *[bad() for _ in range(13)], 0x1FFF, 0)
        else:
            msg = mav.command_long_encode(1, 1, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          30, bad(), bad(), bad(), bad(), bad(), bad())
        return msg.pack(mav)

    def _wrong_target(self) -> bytes:
        return self._valid(target=42)

    def _replay(self) -> bytes:
        if not self.history:
            return self._valid()
        return self.history[int(self.rng.integers(len(self.history)))]
