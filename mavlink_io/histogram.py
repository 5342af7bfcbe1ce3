"""A latency histogram in fixed memory: counts in logarithmic bins, so a process can run for a
day and still report the mean, percentiles and the maximum of a time it measures at every step
(the flight controller's control period, the SITL's pacing lag) without keeping every value.

Bins: BINS_PER_DECADE per factor of ten from LOWEST_S to HIGHEST_S (a quantile's error is at
most one bin, 10^(1/50) - 1 = 4.7 % of its value), one bin below for zeros and tiny values, one
above for anything longer. The mean and the maximum are exact.
"""

from __future__ import annotations

import math

import numpy as np

LOWEST_S, HIGHEST_S = 1e-6, 100.0
BINS_PER_DECADE = 50
N_BINS = round(math.log10(HIGHEST_S / LOWEST_S) * BINS_PER_DECADE)


class LatencyHistogram:
    def __init__(self):
        self.counts = np.zeros(N_BINS + 2, dtype=np.int64)  # [below, ..., above]
        self.count = 0
        self.total_s = 0.0
        self.max_s = 0.0

    def add(self, value_s: float) -> None:
        if not value_s == value_s:  # NaN: not a time
            return
        if value_s < LOWEST_S:
            index = 0
        elif value_s >= HIGHEST_S:
            index = N_BINS + 1
        else:
            index = 1 + int(math.log10(value_s / LOWEST_S) * BINS_PER_DECADE)
        self.counts[index] += 1
        self.count += 1
        self.total_s += value_s
        self.max_s = max(self.max_s, value_s)

    def merge(self, other: LatencyHistogram) -> None:
        """Adds another histogram's counts to this one."""
        self.counts += other.counts
        self.count += other.count
        self.total_s += other.total_s
        self.max_s = max(self.max_s, other.max_s)

    @property
    def mean_s(self) -> float:
        return self.total_s / self.count if self.count else math.nan

    def quantile(self, q: float) -> float:
        """The q-quantile (0..1): the upper edge of the bin it falls in (never below the truth),
        at most the maximum seen; NaN when empty."""
        if not self.count:
            return math.nan
        rank = q * self.count
        index = int(np.searchsorted(np.cumsum(self.counts), rank, side="left"))
        if index == 0:
            return min(LOWEST_S, self.max_s)
        if index > N_BINS:
            return self.max_s
        upper = LOWEST_S * 10.0 ** (index / BINS_PER_DECADE)
        return min(upper, self.max_s)

    def summary_ms(self) -> dict:
        """{count, mean, p50, p99, max} in milliseconds (None where nothing was measured)."""
        def ms(value: float):
            return None if math.isnan(value) else value * 1e3
        return {"count": self.count, "mean_ms": ms(self.mean_s), "p50_ms": ms(self.quantile(0.5)),
                "p99_ms": ms(self.quantile(0.99)), "max_ms": ms(self.max_s if self.count
                                                                else math.nan)}
