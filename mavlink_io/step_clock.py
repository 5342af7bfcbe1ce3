"""Where a process's loop spends its time, stage by stage: the per-step breakdown that
`autogyro bench --chain` prints.

A loop calls `lap("stage")` after each stage; the time since the previous lap (or `start()`)
is added to that stage. Two `perf_counter` reads per stage cost well under a microsecond, so
the clock is always on and every run's stats carry the breakdown (`us_per_step`).
"""

from __future__ import annotations

import time


class StepClock:
    def __init__(self):
        self.seconds: dict[str, float] = {}
        self.steps = 0
        self._last = time.perf_counter()

    def start(self) -> None:
        """Forget the time since the last lap (it belongs to no stage)."""
        self._last = time.perf_counter()

    def lap(self, stage: str) -> None:
        now = time.perf_counter()
        self.seconds[stage] = self.seconds.get(stage, 0.0) + (now - self._last)
        self._last = now

    def step(self) -> None:
        """One step of the loop is done (the divisor of the per-step figures)."""
        self.steps += 1

    def us_per_step(self, steps: int | None = None) -> dict[str, float]:
        """Mean microseconds per step, by stage, in the order the stages first ran; per
        `steps` steps if given (another loop's count), else per this clock's own."""
        n = max(self.steps if steps is None else steps, 1)
        return {stage: round(s / n * 1e6, 2) for stage, s in self.seconds.items()}
