"""Time series from a run's log: the /truth records as the offline runner's SIGNALS, and the
estimator's error against the truth (the estimate interpolated onto nothing: the truth is
interpolated onto the estimate's own times).

beta_ref_deg (and so beta_error_deg) is the reference the flight controller reported as
active (/controller, from its ATTITUDE_TARGET, by its own time stamps), held from one report to
the next: what the vehicle was told, whoever told it. Before the first report, the first; a
log without reports keeps the /truth records' own values."""

from __future__ import annotations

import math

import numpy as np

from .flight_log import read_records
from .offline import SIGNALS

ANGLES = ("xi_deg", "beta_deg", "chi_deg")


def _column(records: list[dict], key: str) -> np.ndarray:
    return np.array([math.nan if r.get(key) is None else float(r[key]) for r in records])


def truth_series(records: list[dict]) -> dict[str, np.ndarray]:
    """SIGNALS-keyed arrays (NaN where a record lacks a value)."""
    return {name: _column(records, name) for name in SIGNALS}


def estimate_series(records: list[dict]) -> dict[str, np.ndarray]:
    return {name: _column(records, name) for name in ("t_s", *ANGLES)}


def estimator_error(truth: dict, estimate: dict, after_s: float = 0.0) -> dict:
    """RMS and max |estimate - truth| per angle (deg) over estimate samples after after_s."""
    keep = estimate["t_s"] >= after_s
    t = estimate["t_s"][keep]
    out = {"samples": int(t.size)}
    for name in ANGLES:
        if t.size == 0:
            out[name] = {"rms": math.nan, "max_abs": math.nan}
            continue
        error = estimate[name][keep] - np.interp(t, truth["t_s"], truth[name])
        out[name] = {"rms": float(np.sqrt(np.mean(error ** 2))),
                     "max_abs": float(np.max(np.abs(error)))}
    return out


def with_active_reference(series: dict, controller: list[dict]) -> dict:
    """series with beta_ref_deg and beta_error_deg from the reported active reference."""
    reports = sorted(((r["t_s"], r["beta_ref_deg"]) for r in controller
                      if r.get("beta_ref_deg") is not None and r.get("t_s") is not None),
                     key=lambda report: report[0])
    if not reports or series["t_s"].size == 0:
        return series
    t_ref, beta_ref = (np.array(v, dtype=float) for v in zip(*reports))
    held = np.clip(np.searchsorted(t_ref, series["t_s"] + 1e-9, side="right") - 1, 0, None)
    out = dict(series)
    out["beta_ref_deg"] = beta_ref[held]
    out["beta_error_deg"] = series["beta_deg"] - out["beta_ref_deg"]
    return out


def series_from_log(where) -> tuple[dict, dict]:
    """(truth series, estimate series) of a finished log: a file, a split log's parts, or a run
    folder (flight_log.log_files)."""
    records = read_records(where, {"/truth", "/estimate", "/controller"})
    series = with_active_reference(truth_series(records["/truth"]), records["/controller"])
    return series, estimate_series(records["/estimate"])
