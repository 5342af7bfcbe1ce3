"""A run's time series kept in fixed memory while it streams past, for the figures, and spooled
to disk at full resolution for timeseries.npz.

FigureSeries keeps at most about MAX_POINTS points per signal, however long the run: up to
that many samples, every sample; beyond, the min and the max of each bucket of consecutive
samples (in the order they came, so a line through them shows every peak, as plot tools that
decimate do), and the last TAIL_S s at full resolution, where the figures' zooms look.
ColumnSpool appends each signal's samples to a file of its own and writes the .npz from those
files, a block at a time.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import zipfile
from collections import deque
from pathlib import Path

import numpy as np

MAX_POINTS = 20_000  # per signal in a figure (a 2000-px plot draws < 4000): reached after
# 2000 s at 10 Hz, so the figures of an hour and of a day cost the same; beyond, an envelope
TAIL_S = 250.0  # kept at full resolution: the figures' zooms show the last 200 s at most
SPOOL_BLOCK_BYTES = 1 << 22


class Envelope:
    """A series in at most max_points points, however many samples come: every sample until
    there are more than max_points, then per bucket of consecutive samples its first and last
    time and each signal's min and max in the order they occurred. When the buckets fill
    max_points, neighbours merge in pairs (the min and max of two buckets are among their
    four), so the bucket doubles and the points halve; no sample count is needed ahead."""

    def __init__(self, max_points: int = MAX_POINTS):
        self.max_points = max(4, max_points)
        self.bucket = 1  # samples per bucket of the data still to come
        self._pending: dict[str, np.ndarray] | None = None  # less than a bucket, raw
        self._blocks: list[dict[str, np.ndarray]] = []  # bucket tables, see _table
        self._buckets = 0

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        if self._pending is not None:
            chunk = {k: np.concatenate([self._pending[k], v]) for k, v in chunk.items()}
        whole = chunk["t_s"].size // self.bucket * self.bucket
        self._pending = {k: v[whole:] for k, v in chunk.items()}
        if whole:
            block = _table({k: v[:whole] for k, v in chunk.items()}, self.bucket)
            self._blocks.append(block)
            self._buckets += block["t_first"].size
        while self._points() > self.max_points:
            self._coarsen()

    def _points(self) -> int:
        return self._buckets if self.bucket == 1 else 2 * self._buckets

    def _coarsen(self) -> None:
        table = _joined(self._blocks)
        self._blocks = [_merged_pairs(table)]
        self._buckets = self._blocks[0]["t_first"].size
        self.bucket *= 2

    def series(self) -> dict[str, np.ndarray]:
        """t_s and each signal: the samples, or two points per bucket (its min and max in the
        order they came, at its first and last time), then the last, partial bucket raw."""
        parts = []
        if self._blocks:
            table = _joined(self._blocks)
            parts.append(_points(table, both=self.bucket > 1))
        if self._pending is not None and self._pending["t_s"].size:
            parts.append({k: v.copy() for k, v in self._pending.items()})
        if not parts:
            return {}
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[-1]}


def _table(chunk: dict[str, np.ndarray], bucket: int) -> dict[str, np.ndarray]:
    """Buckets of `bucket` samples: t_first, t_last, and per signal NAME (first, second) of
    its min and max in occurrence order, as an (n, 2) array."""
    t = chunk["t_s"].reshape(-1, bucket)
    table = {"t_first": t[:, 0].copy(), "t_last": t[:, -1].copy()}
    for name, values in chunk.items():
        if name != "t_s":
            table[name] = _min_max_in_order(values.reshape(-1, bucket))
    return table


def _joined(blocks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return blocks[0] if len(blocks) == 1 else \
        {k: np.concatenate([b[k] for b in blocks]) for k in blocks[0]}


def _merged_pairs(table: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Neighbouring buckets merged in pairs (an odd last one kept as it is)."""
    even = table["t_first"].size // 2 * 2
    out = {"t_first": np.concatenate([table["t_first"][:even:2], table["t_first"][even:]]),
           "t_last": np.concatenate([table["t_last"][1:even:2], table["t_last"][even:]])}
    for name, pairs in table.items():
        if name not in ("t_first", "t_last"):
            merged = _min_max_in_order(pairs[:even].reshape(-1, 4))
            out[name] = np.concatenate([merged, pairs[even:]])
    return out


def _points(table: dict[str, np.ndarray], both: bool) -> dict[str, np.ndarray]:
    if not both:  # buckets of one sample: the samples themselves
        return {"t_s": table["t_first"],
                **{k: v[:, 0] for k, v in table.items() if k not in ("t_first", "t_last")}}
    out = {"t_s": np.column_stack([table["t_first"], table["t_last"]]).ravel()}
    for name, pairs in table.items():
        if name not in ("t_first", "t_last"):
            out[name] = pairs.ravel()
    return out


def _min_max_in_order(rows: np.ndarray) -> np.ndarray:
    """(n, 2) array: each row's min and max, whichever came first first (NaN where a row has
    no finite value)."""
    finite = np.isfinite(rows)
    low = np.where(finite, rows, np.inf)
    high = np.where(finite, rows, -np.inf)
    i_min, i_max = low.argmin(axis=1), high.argmax(axis=1)
    r = np.arange(rows.shape[0])
    lo, hi = rows[r, i_min], rows[r, i_max]
    none = ~finite.any(axis=1)
    lo[none] = hi[none] = math.nan
    first = np.where(i_min <= i_max, lo, hi)
    second = np.where(i_min <= i_max, hi, lo)
    return np.column_stack([first, second])


class Tail:
    """The samples of the last `seconds` of a series, at full resolution."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self._chunks: deque[dict[str, np.ndarray]] = deque()

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        if chunk["t_s"].size == 0:
            return
        self._chunks.append({k: v.copy() for k, v in chunk.items()})
        start = chunk["t_s"][-1] - self.seconds
        while len(self._chunks) > 1 and self._chunks[1]["t_s"][0] <= start:
            self._chunks.popleft()  # the next chunk alone still covers the window

    def series(self) -> dict[str, np.ndarray]:
        if not self._chunks:
            return {}
        whole = {k: np.concatenate([c[k] for c in self._chunks]) for k in self._chunks[0]}
        keep = whole["t_s"] >= whole["t_s"][-1] - self.seconds
        return {k: v[keep] for k, v in whole.items()}


class FigureSeries:
    """What the figures draw: the envelope of the whole run with its last TAIL_S s at full
    resolution (just every sample, for a run of up to MAX_POINTS samples)."""

    def __init__(self, max_points: int = MAX_POINTS, tail_s: float = TAIL_S):
        self.envelope = Envelope(max_points)
        self.tail = Tail(tail_s)

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        self.envelope.add(chunk)
        self.tail.add(chunk)

    def series(self) -> dict[str, np.ndarray]:
        whole = self.envelope.series()
        if self.envelope.bucket == 1 or not whole:
            return whole
        tail = self.tail.series()
        keep = whole["t_s"] < tail["t_s"][0]
        return {k: np.concatenate([whole[k][keep], tail[k]]) for k in whole}


class ColumnSpool:
    """Every sample of every signal, appended to one raw float64 file per signal in a scratch
    folder (removed by close()); write_npz() makes the .npz np.savez_compressed would."""

    def __init__(self, scratch_parent: Path | None = None):
        self.folder = Path(tempfile.mkdtemp(prefix="series-", dir=scratch_parent))
        self._files: dict[str, object] = {}
        self.samples = 0

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        for name, values in chunk.items():
            if name not in self._files:
                self._files[name] = open(self.folder / f"{len(self._files)}.f8", "wb")  # noqa: SIM115
            self._files[name].write(np.ascontiguousarray(values, dtype=np.float64).tobytes())
        self.samples += chunk["t_s"].size if "t_s" in chunk else 0

    def write_npz(self, path: Path) -> Path:
        for f in self._files.values():
            f.flush()
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for name, f in self._files.items():
                raw = Path(f.name)
                count = raw.stat().st_size // 8
                with archive.open(f"{name}.npy", "w", force_zip64=True) as entry, \
                        open(raw, "rb") as source:
                    np.lib.format.write_array_header_1_0(entry, {
                        "descr": "<f8", "fortran_order": False, "shape": (count,)})
                    shutil.copyfileobj(source, entry, SPOOL_BLOCK_BYTES)
        return path

    def close(self) -> None:
        for f in self._files.values():
            f.close()
        shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
