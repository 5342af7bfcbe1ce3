"""Time series from a run's log, streamed in chunks so that no step holds the whole run: the
/truth records as the offline runner's SIGNALS, and the estimator's error against the truth
(the truth interpolated onto the estimate's own times).

beta_ref_deg (and so beta_error_deg) is the reference the flight controller reported as
active (/controller, from its ATTITUDE_TARGET, by its own time stamps), held from one report to
the next: what the vehicle was told, whoever told it. Before the first report, the first; a
log without reports keeps the /truth records' own values.

A chunk of /truth is handed on only once the next one is complete (or the log ends), so the
reports and estimates logged a little after the truth they belong to have arrived.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from .flight_log import iter_records
from .offline import SIGNALS
from .series_digest import MAX_POINTS, FigureSeries
from .window_stats import Moments

ANGLES = ("xi_deg", "beta_deg", "chi_deg")
ESTIMATE_COLUMNS = ("t_s", *ANGLES)
CHUNK_RECORDS = 2048  # /truth records per chunk (205 s at the usual 0.1 s)
ESTIMATOR_SETTLE_S = 10.0  # the estimator's error counts from here on


def _column(records: list[dict], key: str) -> np.ndarray:
    return np.array([math.nan if r.get(key) is None else float(r[key]) for r in records])


def truth_series(records: list[dict]) -> dict[str, np.ndarray]:
    """SIGNALS-keyed arrays (NaN where a record lacks a value)."""
    return {name: _column(records, name) for name in SIGNALS}


def estimate_series(records: list[dict]) -> dict[str, np.ndarray]:
    return {name: _column(records, name) for name in ESTIMATE_COLUMNS}


class EstimatorError:
    """RMS and max |estimate - truth| per angle (deg) over estimate samples after after_s, fed
    estimate chunks that carry their errors (NAME_error columns)."""

    def __init__(self, after_s: float = 0.0):
        self.after_s = after_s
        self.of = {name: Moments() for name in ANGLES}
        self.samples = 0

    def add(self, estimate: dict[str, np.ndarray]) -> None:
        keep = estimate["t_s"] >= self.after_s
        self.samples += int(keep.sum())
        for name, moments in self.of.items():
            moments.add(estimate[f"{name}_error"][keep])

    def result(self) -> dict:
        return {"samples": self.samples, **{
            name: {"rms": m.rms(), "max_abs": m.value("max_abs")} for name, m in self.of.items()}}


def with_errors(estimate: dict, truth_t: np.ndarray, truth: dict) -> dict:
    """estimate with NAME_error columns: estimate - truth interpolated at its times."""
    out = dict(estimate)
    for name in ANGLES:
        out[f"{name}_error"] = estimate[name] - np.interp(estimate["t_s"], truth_t, truth[name])
    return out


def estimator_error(truth: dict, estimate: dict, after_s: float = 0.0) -> dict:
    """RMS and max |estimate - truth| per angle (deg) over estimate samples after after_s."""
    tally = EstimatorError(after_s)
    tally.add(with_errors(estimate, truth["t_s"], truth))
    return tally.result()


class ActiveReference:
    """The flight controller's reported references, as changes only, oldest dropped once no
    chunk still to come can need them."""

    def __init__(self):
        self._reports: list[tuple[float, float]] = []

    def add(self, record: dict) -> None:
        t, beta_ref = record.get("t_s"), record.get("beta_ref_deg")
        if t is None or beta_ref is None:
            return
        if not self._reports or self._reports[-1][1] != beta_ref or t < self._reports[-1][0]:
            self._reports.append((float(t), float(beta_ref)))

    def apply(self, chunk: dict) -> dict:
        """chunk with beta_ref_deg and beta_error_deg from the reference active at each t."""
        if not self._reports or chunk["t_s"].size == 0:
            return chunk
        self._reports.sort(key=lambda report: report[0])
        t_ref, beta_ref = (np.array(v, dtype=float) for v in zip(*self._reports))
        held = np.clip(np.searchsorted(t_ref, chunk["t_s"] + 1e-9, side="right") - 1, 0, None)
        out = dict(chunk)
        out["beta_ref_deg"] = beta_ref[held]
        out["beta_error_deg"] = chunk["beta_deg"] - out["beta_ref_deg"]
        self._reports = self._reports[held[-1]:]  # what the last sample held, and later ones
        return out


@dataclass
class _Stream:
    """The chunking state of one pass over a log."""

    reference: ActiveReference = field(default_factory=ActiveReference)
    truth_rows: list = field(default_factory=list)
    held: dict | None = None  # a complete /truth chunk waiting for its successor
    estimates: list = field(default_factory=list)  # estimate chunks not yet paired with truth
    estimate_rows: list = field(default_factory=list)
    bracket: tuple | None = None  # (t, values) of the last truth sample handed on

    def flush_estimate_rows(self) -> None:
        if self.estimate_rows:
            self.estimates.append(estimate_series(self.estimate_rows))
            self.estimate_rows = []

    def hand_on(self, chunk: dict, last: bool) -> Iterator[tuple[str, dict]]:
        chunk = self.reference.apply(chunk)
        yield "truth", chunk
        t, angles = chunk["t_s"], {name: chunk[name] for name in ANGLES}
        if self.bracket is not None:
            t = np.concatenate([[self.bracket[0]], t])
            angles = {k: np.concatenate([[self.bracket[1][k]], v]) for k, v in angles.items()}
        self.bracket = (float(t[-1]), {k: float(v[-1]) for k, v in angles.items()})
        self.flush_estimate_rows()
        pending, self.estimates = self.estimates, []
        for estimate in pending:
            due = np.ones(estimate["t_s"].size, bool) if last else estimate["t_s"] <= t[-1]
            if due.any():
                yield "estimate", with_errors({k: v[due] for k, v in estimate.items()}, t, angles)
            if not due.all():
                self.estimates.append({k: v[~due] for k, v in estimate.items()})


def stream_series(where, chunk_records: int = CHUNK_RECORDS) -> Iterator[tuple[str, dict]]:
    """("truth", SIGNALS chunk) and ("estimate", chunk with NAME_error columns) in time order,
    from a log, a split log's parts or a run folder (flight_log.log_files)."""
    state = _Stream()
    for topic, record in iter_records(where, ("/truth", "/estimate", "/controller")):
        if topic == "/controller":
            state.reference.add(record)
        elif topic == "/estimate":
            state.estimate_rows.append(record)
            if len(state.estimate_rows) >= 8 * chunk_records:
                state.flush_estimate_rows()
        else:
            state.truth_rows.append(record)
            if len(state.truth_rows) >= chunk_records:
                chunk, state.truth_rows = truth_series(state.truth_rows), []
                if state.held is not None:
                    yield from state.hand_on(state.held, last=False)
                state.held = chunk
    rest = truth_series(state.truth_rows) if state.truth_rows else None
    if state.held is not None:
        yield from state.hand_on(state.held, last=rest is None)
    if rest is not None:
        yield from state.hand_on(rest, last=True)


@dataclass
class LogSeries:
    """What a log's series leave after one streaming pass: the figures' series (truth and
    estimate), the estimator's error, and whatever else was fed (`also`)."""

    truth: dict
    estimate: dict
    estimator_error: dict
    truth_samples: int


def digest_log(where, also=(), chunk_records: int = CHUNK_RECORDS,
               max_points: int = MAX_POINTS) -> LogSeries:
    """One pass over a log; every truth chunk also goes to each of `also` (objects with an
    add(chunk) method: a Verdict, a ColumnSpool). The figures' series keep about max_points
    points per signal (series_digest.FigureSeries)."""
    truth_fig, estimate_fig = FigureSeries(max_points), FigureSeries(max_points)
    error = EstimatorError(after_s=ESTIMATOR_SETTLE_S)
    samples = 0
    for kind, chunk in stream_series(where, chunk_records):
        if kind == "truth":
            samples += chunk["t_s"].size
            truth_fig.add(chunk)
            for consumer in also:
                consumer.add(chunk)
        else:
            estimate_fig.add(chunk)
            error.add(chunk)
    empty = {"t_s": np.zeros(0)}
    return LogSeries(truth_fig.series() or empty, estimate_fig.series() or empty,
                     error.result(), samples)


def series_from_log(where) -> tuple[dict, dict]:
    """(truth series, estimate series) of a finished log, whole: for short logs and tests (the
    post-run analysis streams, digest_log)."""
    truth, estimates = [], []
    for kind, chunk in stream_series(where):
        (truth if kind == "truth" else estimates).append(chunk)
    joined = [{k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]} if chunks else
              {"t_s": np.zeros(0)} for chunks in (truth, estimates)]
    return joined[0], joined[1]
