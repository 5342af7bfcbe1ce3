"""The ground-station link as a MAVProxy telemetry log (.tlog), beside the run's MCAP.

A .tlog is what MAVProxy, MAVExplorer, QGroundControl's log replay and pymavlink's
`mavlogdump.py` read: each MAVLink frame, as it crossed the link, preceded by its time as an
8-byte big-endian unsigned integer of microseconds since the Unix epoch. The time written here
is the wall-clock time the run started plus the simulated time of the frame, so a tool's time
axis is simulated time (as in the MCAP log) on the run's date. Frames are appended as they
come; the file is flushed every wall second, so a crash leaves every earlier frame readable.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path

FLUSH_WALL_S = 1.0
STAMP = struct.Struct(">Q")


class TelemetryLog:
    def __init__(self, path: str | Path, start_unix_s: float | None = None):
        self.path = Path(path)
        self._file = open(self.path, "wb")
        start = time.time() if start_unix_s is None else start_unix_s
        self._start_us = int(round(start * 1e6))
        self._flushed_wall = time.monotonic()
        self.frames = 0

    def write(self, t_s: float, frame: bytes) -> None:
        """One frame at simulated time t_s (the station's clock, non-decreasing)."""
        if self._file.closed:
            return
        self._file.write(STAMP.pack(self._start_us + int(round(t_s * 1e6))) + frame)
        self.frames += 1
        now = time.monotonic()
        if now - self._flushed_wall >= FLUSH_WALL_S:
            self._file.flush()
            self._flushed_wall = now

    def close(self) -> Path:
        if not self._file.closed:
            self._file.close()
        return self.path
