"""Real-time pacing without drift: simulated time t is due at wall time start + t / speed.

Targets are absolute, so a late step is followed by early ones until the schedule is met again
(no accumulated drift); lateness beyond one step counts as an overrun, and the worst lag is
kept, with every lag in a fixed-size histogram (percentiles for a day-long run without keeping
each value). The wait is slept to the end: sleep() overshoots by some tens of microseconds,
which the next target absorbs, and spinning the last part away (as an earlier version did)
cost an eighth of a core at --speed 1. speed = None means "as fast as possible" (no waiting at all).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from mavlink_io.histogram import LatencyHistogram


@dataclass
class Pacer:
    speed: float | None
    clock: Callable[[], float] = time.monotonic
    sleep: Callable[[float], None] = time.sleep
    overruns: int = 0
    max_gap_s: float = 0.0  # largest |simulated - wall x speed| seen at a step, s of sim time
    lags: LatencyHistogram = field(default_factory=LatencyHistogram)  # every wait's lag, s
    _wall0: float | None = field(default=None, repr=False)
    _sim0: float = 0.0

    @property
    def max_lag_s(self) -> float:
        return self.lags.max_s

    @property
    def started(self) -> bool:
        return self._wall0 is not None

    def restart(self, sim_t: float) -> None:
        """Anchors the schedule: sim_t is due now."""
        self._wall0 = self.clock()
        self._sim0 = sim_t

    def wait_until(self, sim_t: float, step_s: float) -> float:
        """Waits until sim_t is due; returns how late it is (s of wall time, >= 0)."""
        if self.speed is None:
            return 0.0
        if self._wall0 is None:
            self.restart(sim_t)
        target = self._wall0 + (sim_t - self._sim0) / self.speed
        while True:  # sleep, never spin: real time is for a person whose laptop needs the core
            remaining = target - self.clock()
            if remaining <= 0.0:
                break
            self.sleep(remaining)
        now = self.clock()
        lag = max(0.0, now - target)
        if lag > step_s / self.speed:
            self.overruns += 1
        self.lags.add(lag)
        gap = abs((sim_t - self._sim0) - (now - self._wall0) * self.speed)
        self.max_gap_s = max(self.max_gap_s, gap)
        return lag
