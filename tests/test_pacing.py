"""Real-time pacing without drift (sitl/pacing.py), on a clock of the test's own: every sleep
overshoots and every step costs work, as on a real machine, and the schedule still holds,
because each step is due at an absolute time. (tests/test_sitl_process.py paces a real run.)"""

from __future__ import annotations

import pytest

from sitl.pacing import Pacer

STEP_S = 0.004
WORK_S = 0.0003  # the step's own computation
OVERSHOOT_S = 0.0002  # what each sleep() oversleeps
READ_S = 1e-6  # what a read of the clock costs


class MachineClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        self.now += READ_S
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds + OVERSHOOT_S


def fly(pacer: Pacer, clock: MachineClock, steps: int, stall_at: int | None = None,
        stall_s: float = 0.0) -> list[float]:
    """The gap |simulated - wall x speed| after each step, s."""
    gaps = []
    for k in range(steps):
        pacer.wait_until(k * STEP_S, STEP_S)
        gaps.append(abs(k * STEP_S - (clock.now - 100.0) * pacer.speed))
        clock.now += WORK_S + (stall_s if k == stall_at else 0.0)
    return gaps


@pytest.mark.parametrize("speed", [1.0, 4.0])
def test_oversleeping_does_not_accumulate(speed):
    clock = MachineClock()
    pacer = Pacer(speed, clock=clock, sleep=clock.sleep)
    gaps = fly(pacer, clock, 2000)
    # relative sleeps would lag 2000 x (0.3 + 0.2) ms = 1 s by the end
    assert max(gaps) < 0.001 * speed and gaps[-1] < 0.001 * speed
    assert pacer.overruns == 0


def test_a_stall_is_caught_up_and_counted():
    clock = MachineClock()
    pacer = Pacer(1.0, clock=clock, sleep=clock.sleep)
    gaps = fly(pacer, clock, 1000, stall_at=100, stall_s=0.1)
    assert pacer.max_gap_s == pytest.approx(0.1 - STEP_S, abs=0.001)  # the next step was due
    assert 0 < pacer.overruns < 40  # the late steps while catching up at 0.3 ms each
    assert max(gaps[200:]) < 0.001  # on schedule again


def test_as_fast_as_possible_never_waits():
    clock = MachineClock()
    pacer = Pacer(None, clock=clock, sleep=clock.sleep)
    for k in range(100):
        assert pacer.wait_until(k * STEP_S, STEP_S) == 0.0
    assert clock.now == 100.0  # not even a look at the clock
