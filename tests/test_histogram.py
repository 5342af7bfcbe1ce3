"""The fixed-memory latency histogram (mavlink_io/histogram.py): its percentiles against
numpy's on the same samples, within one bin; exact mean and maximum; merging."""

import math

import numpy as np
import pytest

from mavlink_io.histogram import BINS_PER_DECADE, LatencyHistogram

ONE_BIN = 10.0 ** (1.0 / BINS_PER_DECADE)


@pytest.mark.parametrize("scale_s", [1e-4, 0.01, 0.5])
def test_percentiles_are_within_one_bin_above_numpys(rng, scale_s):
    samples = rng.lognormal(math.log(scale_s), 0.5, 20_000)
    hist = LatencyHistogram()
    for value in samples:
        hist.add(value)
    for q in (0.5, 0.9, 0.99):
        exact = np.quantile(samples, q)
        assert exact * 0.999 <= hist.quantile(q) <= exact * ONE_BIN * 1.001
    assert hist.mean_s == pytest.approx(samples.mean(), rel=1e-12)
    assert hist.max_s == samples.max() and hist.quantile(1.0) == samples.max()


def test_zeros_outliers_nan_merging_and_an_empty_summary():
    hist = LatencyHistogram()
    assert hist.summary_ms() == {"count": 0, "mean_ms": None, "p50_ms": None, "p99_ms": None,
                                 "max_ms": None}
    for value in (0.0, 0.0, 0.0, 500.0, math.nan):
        hist.add(value)
    assert hist.count == 4 and hist.quantile(0.5) <= 1e-6 and hist.quantile(1.0) == 500.0
    other = LatencyHistogram()
    other.add(0.002)
    hist.merge(other)
    assert hist.count == 5 and hist.summary_ms()["max_ms"] == 500_000.0
    assert hist.counts.nbytes < 4096  # fixed memory, however long the run
