"""The resident memory of a run's processes: sampled once per simulated minute while the
chain flies, with each process's growth per simulated hour (a least-squares slope over the
samples after a warm-up, when imports, compiled kernels and the first buffers have settled),
and the peak of a piece of work in this process (the post-run analysis).

Linux only (/proc); elsewhere the watch records nothing and the summary says so (None).
"""

from __future__ import annotations

import csv
import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np

PROC = Path("/proc")
SAMPLE_S = 60.0  # simulated seconds between samples
WARM_UP_S = 600.0  # growth counts from here (from a quarter of the run, if that is shorter)


def _status_mb(pid: int | str, field: str) -> float | None:
    """A `VmRSS`/`VmHWM`-style line of /proc/PID/status, in MB (None if unreadable)."""
    try:
        for line in (PROC / str(pid) / "status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        return None
    return None


def rss_mb(pid: int | str) -> float | None:
    return _status_mb(pid, "VmRSS")


class MemoryWatch:
    """RSS samples of named processes at simulated times, one per interval_s, each also
    appended to csv_path as it is taken (so a run that dies leaves what it measured)."""

    def __init__(self, pids: dict[str, int], interval_s: float = SAMPLE_S,
                 csv_path: Path | None = None):
        self.pids = dict(pids)
        self.csv_path = csv_path
        self.interval_s = interval_s
        self.times_s: list[float] = []
        self.rss: dict[str, list[float]] = {name: [] for name in pids}
        self._next_s = 0.0
        self.available = (PROC / "self" / "status").exists()

    def sample(self, t_s: float, force: bool = False) -> None:
        """A sample if t_s has reached the next interval (or force; not twice at one t_s)."""
        if not self.available or (t_s < self._next_s and not force) or \
                (self.times_s and t_s <= self.times_s[-1]):
            return
        self._next_s = (t_s // self.interval_s + 1.0) * self.interval_s
        self.times_s.append(float(t_s))
        for name, pid in self.pids.items():
            value = rss_mb(pid)
            self.rss[name].append(np.nan if value is None else value)
        if self.csv_path is not None:
            self._append_row(len(self.times_s) == 1)

    def growth_mb_per_h(self, name: str, warm_up_s: float) -> float | None:
        t, rss = np.array(self.times_s), np.array(self.rss[name])
        keep = (t >= warm_up_s) & np.isfinite(rss)
        if keep.sum() < 3:
            return None
        return float(np.polyfit(t[keep] / 3600.0, rss[keep], 1)[0])

    def summary(self) -> dict | None:
        """Per process: first, last and largest RSS (MB) and the growth per simulated hour
        after the warm-up."""
        if not self.times_s:
            return None
        warm_up = min(WARM_UP_S, 0.25 * self.times_s[-1])
        out = {"interval_s": self.interval_s, "samples": len(self.times_s),
               "warm_up_s": warm_up, "processes": {}}
        for name, values in self.rss.items():
            finite = [v for v in values if np.isfinite(v)]
            out["processes"][name] = {
                "rss_first_mb": finite[0] if finite else None,
                "rss_last_mb": finite[-1] if finite else None,
                "rss_max_mb": max(finite) if finite else None,
                "growth_mb_per_h": self.growth_mb_per_h(name, warm_up)}
        return out

    def _append_row(self, first: bool) -> None:
        with open(self.csv_path, "w" if first else "a", newline="") as f:
            writer = csv.writer(f)
            if first:
                writer.writerow(["t_s", *(f"{name}_rss_mb" for name in self.rss)])
            writer.writerow([f"{self.times_s[-1]:.1f}",
                             *(f"{values[-1]:.2f}" for values in self.rss.values())])


@contextmanager
def peak_rss_mb():
    """Yields a dict that, once the block ends, holds this process's RSS before the block and
    its peak during it (MB; Linux resets the peak by /proc/self/clear_refs). Empty where that
    cannot be done."""
    figures: dict[str, float] = {}
    try:
        (PROC / "self" / "clear_refs").write_text("5")
        before = rss_mb(os.getpid())
    except OSError:
        before = None
    try:
        yield figures
    finally:
        peak = _status_mb(os.getpid(), "VmHWM") if before is not None else None
        if before is not None and peak is not None:
            figures.update(rss_before_mb=before, peak_mb=peak, peak_above_before_mb=peak - before)
