"""The memory watch the chain runs (gcs_tools/memory_watch.py): on this process, whose memory
the test grows by a known amount per simulated minute, it must measure that growth, write
each sample to memory.csv as it is taken, and keep to its interval."""

from __future__ import annotations

import csv
import mmap
import os
import sys

import numpy as np
import pytest

from gcs_tools.memory_watch import MemoryWatch, peak_rss_mb

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
MB = 1 << 20


def resident_block(size_b: int) -> mmap.mmap:
    """size_b bytes of fresh anonymous memory, every page written, so resident. Not from
    malloc: in a long test session its heap holds freed pages that are already resident, and
    a numpy array there would not grow the RSS at all."""
    block = mmap.mmap(-1, size_b)
    for offset in range(0, len(block), mmap.PAGESIZE):
        block[offset] = 1
    return block


def grown_watch(tmp_path, mb_per_sample: float, samples: int = 11):
    """A watch on this process sampled once a simulated minute while the test holds
    mb_per_sample more memory at each sample."""
    watch = MemoryWatch({"me": os.getpid()}, interval_s=60.0, csv_path=tmp_path / "memory.csv")
    held = []
    for minute in range(samples):
        if mb_per_sample > 0:
            held.append(resident_block(int(mb_per_sample * MB)))
        watch.sample(60.0 * minute)
    return watch, held


def test_growth_per_hour_is_what_was_allocated(tmp_path):
    watch, held = grown_watch(tmp_path, mb_per_sample=2.0)
    growth = watch.summary()["processes"]["me"]["growth_mb_per_h"]
    assert growth == pytest.approx(120.0, rel=0.15)  # 2 MB a minute
    assert len(held) == 11


def test_flat_memory_has_no_growth(tmp_path):
    watch, _ = grown_watch(tmp_path, mb_per_sample=0.0)
    summary = watch.summary()["processes"]["me"]
    assert abs(summary["growth_mb_per_h"]) < 6.0  # < 0.1 MB over the ten minutes
    assert summary["rss_first_mb"] > 10.0 and summary["rss_max_mb"] >= summary["rss_last_mb"]


def test_each_sample_is_in_the_csv_as_it_is_taken(tmp_path):
    watch = MemoryWatch({"me": os.getpid()}, interval_s=60.0, csv_path=tmp_path / "memory.csv")
    for t_s in (0.0, 1.0, 59.9, 60.0, 61.0, 150.0):
        watch.sample(t_s)
        rows = list(csv.reader((tmp_path / "memory.csv").open()))
        assert rows[0] == ["t_s", "me_rss_mb"] and len(rows) == 1 + len(watch.times_s)
    assert watch.times_s == [0.0, 60.0, 150.0]  # one per interval, not one per step
    assert float(rows[-1][1]) == pytest.approx(watch.rss["me"][-1], abs=0.01)


def test_a_forced_sample_is_taken_once(tmp_path):
    watch = MemoryWatch({"me": os.getpid()}, csv_path=tmp_path / "memory.csv")
    watch.sample(0.0)
    watch.sample(30.0, force=True)
    watch.sample(30.0, force=True)
    assert watch.times_s == [0.0, 30.0]


def test_a_process_that_is_gone_reads_as_nan():
    gone = MemoryWatch({"gone": 2**22 + 12345})  # above Linux's default pid_max
    gone.sample(0.0)
    assert np.isnan(gone.rss["gone"][0])
    assert gone.summary()["processes"]["gone"]["rss_first_mb"] is None


def test_growth_needs_three_samples_after_the_warm_up(tmp_path):
    watch, _ = grown_watch(tmp_path, mb_per_sample=0.0, samples=2)
    assert watch.summary()["processes"]["me"]["growth_mb_per_h"] is None


def test_peak_rss_sees_a_short_lived_allocation():
    with peak_rss_mb() as figures:
        resident_block(64 * MB).close()
    assert figures["peak_above_before_mb"] == pytest.approx(64.0, rel=0.25)
