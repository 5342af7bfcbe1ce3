"""The progress display off a terminal: a line every tenth of the run, and at least one a
minute of wall time, so a long run in CI is never silent for long."""

import pytest

from gcs_tools import progress as progress_module
from gcs_tools.progress import LINE_EVERY_WALL_S, Progress


class FakeClock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch):
    fake = FakeClock()
    monkeypatch.setattr(progress_module.time, "perf_counter", fake)
    return fake


def lines(capsys) -> list[str]:
    return capsys.readouterr().err.splitlines()


def test_a_line_every_tenth_of_a_quick_run(clock, capsys):
    bar = Progress(100.0, enabled=True)
    for t in range(101):
        clock.now += 0.01  # a quick run: the wall-time minimum never comes into it
        bar(float(t), 4.5)
    shown = [int(line.split("/")[0]) for line in lines(capsys)]
    assert shown == list(range(0, 101, 10))


def test_a_slow_run_still_prints_a_line_a_minute(clock, capsys):
    bar = Progress(86400.0, enabled=True)
    bar(0.0, 4.5)
    for t in range(1, 601):  # 600 simulated s at 1 s per wall s: far from the first tenth
        clock.now += 1.0
        bar(float(t), 4.5)
    shown = [int(line.split("/")[0]) for line in lines(capsys)]
    assert shown == [0] + list(range(int(LINE_EVERY_WALL_S), 601, int(LINE_EVERY_WALL_S)))


def test_the_minute_lines_do_not_shift_the_tenths(clock, capsys):
    bar = Progress(1000.0, enabled=True)
    for t in range(0, 1001, 5):
        clock.now += 10.0  # 2 s of wall per simulated second: minute lines between tenths
        bar(float(t), 4.5)
    shown = [int(line.split("/")[0]) for line in lines(capsys)]
    assert set(range(0, 1001, 100)) <= set(shown)
    assert len(shown) > 11


def test_disabled_prints_nothing(clock, capsys):
    bar = Progress(100.0, enabled=False)
    for t in range(101):
        clock.now += 100.0
        bar(float(t), 4.5)
    assert lines(capsys) == []
