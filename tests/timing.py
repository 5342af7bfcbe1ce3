"""Timing assertions that hold on a loaded 2-core machine.

What a control loop must keep is its rate and its grid, not a lucky tail: the flight
controller runs its 100 Hz loop on the 250 Hz sensor grid, so in simulated time every period is
8 or 12 ms unless a sensor frame was lost (asserted for 99 % of them). In wall time the chain
(SITL, flight controller, station) keeps real time only as far as the machine lets it: three
busy processes on a loaded 2-core machine were measured at mean periods of 10.5-13.1 ms (the
whole chain running slower than real time, in lockstep), so the wall-time bounds only show
that nothing stalled: a mean under twice the period, a p99 under five periods.
"""

from __future__ import annotations

CONTROL_PERIOD_MS = 10.0
GRID_PERIODS_MS = {"8", "12"}  # 100 Hz on the 250 Hz sensor grid
ON_GRID_FRACTION = 0.99  # the rest: sensor frames a flooded socket dropped
MEAN_LIMIT_MS = 2 * CONTROL_PERIOD_MS
STALL_P99_MS = 50.0


def assert_control_rate_holds(fc_stats: dict) -> None:
    """fc_stats: the flight controller's --stats JSON."""
    periods = fc_stats["control_periods_sim_ms"]
    total = sum(periods.values())
    on_grid = sum(n for period, n in periods.items() if period in GRID_PERIODS_MS)
    assert total > 100, periods
    assert on_grid >= ON_GRID_FRACTION * total, periods
    assert CONTROL_PERIOD_MS * 0.95 < fc_stats["control_period_mean_ms"] < MEAN_LIMIT_MS
    assert fc_stats["control_period_p99_ms"] < STALL_P99_MS
