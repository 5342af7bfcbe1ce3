"""Timing assertions that hold on a loaded 2-core machine.

What a control loop must keep is its rate and its grid, not a lucky tail: the flight
controller runs its 100 Hz loop on the 250 Hz sensor grid, so in simulated time every period is
8 or 12 ms unless a sensor frame was lost. In wall time the mean is the rate (the SITL paces
real time), and the tail only shows that nothing stalled: the scheduler of a busy 2-core
machine delays a process by tens of milliseconds now and then, so that bound has margin.
"""

from __future__ import annotations

CONTROL_PERIOD_MS = 10.0
GRID_PERIODS_MS = {"8", "12"}  # 100 Hz on the 250 Hz sensor grid
ON_GRID_FRACTION = 0.99  # the rest: sensor frames a flooded socket dropped
MEAN_TOLERANCE_MS = 1.0  # the SITL paces real time, but a busy machine slows it a little
STALL_P99_MS = 50.0


def assert_control_rate_holds(fc_stats: dict) -> None:
    """fc_stats: the flight controller's --stats JSON."""
    periods = fc_stats["control_periods_sim_ms"]
    total = sum(periods.values())
    on_grid = sum(n for period, n in periods.items() if period in GRID_PERIODS_MS)
    assert total > 100, periods
    assert on_grid >= ON_GRID_FRACTION * total, periods
    assert abs(fc_stats["control_period_mean_ms"] - CONTROL_PERIOD_MS) < MEAN_TOLERANCE_MS
    assert fc_stats["control_period_p99_ms"] < STALL_P99_MS
