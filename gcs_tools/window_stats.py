"""Statistics of a signal over a time window, fed in chunks: what a check or the summary needs
(mean, mean of |v|, min, max, max |v|, final value, standard deviation) in fixed memory, however
long the run.

A single chunk gives exactly what numpy gives on the whole array (np.mean, np.std, ...); more
chunks merge by Chan's pairwise update, equal to it within rounding. NaN propagates as in numpy:
one NaN sample makes the mean, min, max and std NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STATS = ("mean", "mean_abs", "max", "min", "max_abs", "final", "std")
EDGE_S = 1e-9  # window edges are inclusive, within this


@dataclass
class Moments:
    """Running statistics of one signal."""

    n: int = 0
    mean: float = 0.0
    m2: float = 0.0  # sum of squared deviations from the mean
    sum_abs: float = 0.0
    lo: float = math.inf
    hi: float = -math.inf
    last: float = math.nan

    def add(self, values: np.ndarray) -> None:
        if values.size == 0:
            return
        n_b = values.size
        mean_b = float(values.mean())
        m2_b = float(((values - mean_b) ** 2).sum())
        n = self.n + n_b
        delta = mean_b - self.mean
        self.mean += delta * n_b / n
        self.m2 += m2_b + delta * delta * self.n * n_b / n
        self.n = n
        self.sum_abs += float(np.abs(values).sum())
        self.lo = float(np.minimum(self.lo, values.min()))  # NaN-propagating, as np.min
        self.hi = float(np.maximum(self.hi, values.max()))
        self.last = float(values[-1])

    def value(self, stat: str) -> float:
        if self.n == 0:
            return math.nan
        if stat == "mean":
            return self.mean
        if stat == "mean_abs":
            return self.sum_abs / self.n
        if stat == "max":
            return self.hi
        if stat == "min":
            return self.lo
        if stat == "max_abs":
            return float(np.maximum(abs(self.lo), abs(self.hi)))
        if stat == "final":
            return self.last
        if stat == "std":
            return math.sqrt(self.m2 / self.n) if math.isfinite(self.m2) else math.nan
        raise ValueError(f"unknown statistic {stat!r} (one of {', '.join(STATS)})")

    def rms(self) -> float:
        """sqrt(mean(v**2))."""
        return math.sqrt(self.m2 / self.n + self.mean ** 2) if self.n else math.nan


class WindowStats:
    """Moments of some signals over the samples with from_s <= t <= to_s (edges within
    EDGE_S)."""

    def __init__(self, from_s: float, to_s: float, signals):
        self.from_s, self.to_s = from_s, to_s
        self.of = {name: Moments() for name in signals}

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        t = chunk["t_s"]
        if t.size == 0 or t[-1] < self.from_s - EDGE_S or t[0] > self.to_s + EDGE_S:
            return
        inside = (t >= self.from_s - EDGE_S) & (t <= self.to_s + EDGE_S)
        for name, moments in self.of.items():
            moments.add(chunk[name][inside])

    def value(self, name: str, stat: str) -> float:
        return self.of[name].value(stat)
