"""The post-run analysis streams: statistics, verdicts, figure series and the .npz built chunk
by chunk agree with the same computed on the whole arrays at once (numpy, in the test), and the
memory a log's analysis takes does not grow with the log."""

import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from gcs_tools.flight_log import FlightLog
from gcs_tools.log_series import (
    ANGLES,
    ESTIMATOR_SETTLE_S,
    digest_log,
    estimator_error,
    stream_series,
)
from gcs_tools.offline import SIGNALS
from gcs_tools.scenario import load_scenario
from gcs_tools.series_digest import ColumnSpool, Envelope, FigureSeries
from gcs_tools.verdict import Verdict, summarize
from gcs_tools.window_stats import STATS, Moments

ROOT = Path(__file__).resolve().parents[1]
NUMPY = {"mean": np.mean, "mean_abs": lambda v: np.mean(np.abs(v)), "max": np.max,
         "min": np.min, "max_abs": lambda v: np.max(np.abs(v)), "final": lambda v: v[-1],
         "std": np.std}


def chunked(series: dict, sizes) -> list[dict]:
    """series cut into consecutive chunks of the given sizes (the rest in the last)."""
    edges = np.cumsum(sizes)
    n = series["t_s"].size
    bounds = [0, *[int(e) for e in edges if e < n], n]
    return [{k: v[a:b] for k, v in series.items()} for a, b in zip(bounds, bounds[1:])]


def random_sizes(rng, n: int) -> list[int]:
    return list(rng.integers(1, max(2, n // 3), size=n))


@pytest.mark.parametrize("seed", range(6))
def test_moments_in_chunks_equal_numpy_on_the_whole(seed):
    rng = np.random.default_rng(seed)
    values = rng.normal(3.0, 2.0, size=int(rng.integers(1, 500))) * 10.0 ** rng.integers(-3, 4)
    moments = Moments()
    for chunk in np.split(values, np.sort(rng.integers(0, values.size, size=5))):
        moments.add(chunk)
    for stat in STATS:
        assert moments.value(stat) == pytest.approx(NUMPY[stat](values), rel=1e-9, abs=1e-12)
    assert moments.rms() == pytest.approx(math.sqrt(np.mean(values ** 2)), rel=1e-9)


def test_moments_propagate_nan_as_numpy_does_and_are_nan_when_empty():
    moments = Moments()
    moments.add(np.array([1.0, 2.0]))
    moments.add(np.array([math.nan, 4.0]))
    for stat in ("mean", "mean_abs", "max", "min", "max_abs", "std"):
        assert math.isnan(moments.value(stat)), stat
    assert moments.value("final") == 4.0
    assert all(math.isnan(Moments().value(stat)) for stat in STATS)
    with pytest.raises(ValueError, match="unknown statistic 'median'"):
        moments.value("median")


def synthetic_run(duration_s: float = 4000.0, dt_s: float = 0.1, seed: int = 0) -> dict:
    """A SIGNALS series shaped like a pitch-step flight: noise, a step at 2000 s, a winch."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(0.0, duration_s + dt_s / 2, dt_s), 9)
    n = t.size
    series = {name: rng.normal(0.0, 1.0, n) for name in SIGNALS}
    series["t_s"] = t
    series["beta_ref_deg"] = np.where(t < 2000.0, 4.5, 5.0)
    series["beta_deg"] = series["beta_ref_deg"] + 0.03 * rng.normal(size=n)
    series["beta_error_deg"] = series["beta_deg"] - series["beta_ref_deg"]
    series["winch_length_m"] = 1000.0 + 0.01 * t
    series["winch_speed_m_s"] = np.full(n, 0.01)
    series["winch_tension_n"] = 800.0 + 50.0 * np.sin(t / 30.0)
    series["winch_energy_j"] = np.cumsum(np.full(n, 0.8))
    series["tether_attached"] = (t < 3900.0).astype(float)
    return series


def scenario():
    return load_scenario(ROOT / "scenarios/paper_pitch_step.toml", SIGNALS)


def window(series, a, b):
    t = series["t_s"]
    return (t >= a - 1e-9) & (t <= b + 1e-9)


def test_verdict_fed_in_chunks_equals_the_whole_series_and_numpy():
    series = synthetic_run()
    whole = summarize(scenario(), series)
    verdict = Verdict(scenario())
    for chunk in chunked(series, random_sizes(np.random.default_rng(1), series["t_s"].size)):
        verdict.add(chunk)
    streamed = verdict.summary()
    assert streamed.keys() == whole.keys()
    for key in ("beta_error_deg", "chi_peak_deg", "u_min_nm", "omega_after_rad_s", "mu_before",
                "tension_after_n", "y_c_final_m", "u_mean_after_nm", "winch"):
        assert streamed[key] == pytest.approx(whole[key], rel=1e-9, abs=1e-12), key
    assert streamed["windows_s"] == whole["windows_s"] == {
        "before": [1800.0, 2000.0], "after": [3800.0, 4000.0], "transition": [2000.0, 4000.0]}
    assert [c["value"] for c in streamed["checks"]] == pytest.approx(
        [c["value"] for c in whole["checks"]], rel=1e-9)

    # and what numpy says on the whole arrays, computed here
    error = series["beta_error_deg"]
    assert whole["beta_error_deg"]["before"] == pytest.approx(
        np.mean(np.abs(error[window(series, 1800, 2000)])), rel=1e-12)
    assert whole["beta_error_deg"]["after"] == pytest.approx(
        np.mean(np.abs(error[window(series, 3800, 4000)])), rel=1e-12)
    assert whole["chi_peak_deg"] == np.max(np.abs(series["chi_deg"][window(series, 2000, 4000)]))
    assert whole["u_min_nm"] == min(series[f"u{i}_nm"].min() for i in range(1, 5))
    assert whole["tension_after_n"] == pytest.approx(
        np.mean(series["tension_n"][window(series, 3800, 4000)]), rel=1e-12)
    winch = streamed["winch"]
    power = series["winch_tension_n"] * series["winch_speed_m_s"]
    assert winch["energy_from_series_j"] == pytest.approx(np.trapezoid(power, series["t_s"]),
                                                          rel=1e-9)
    assert winch["peak_tension_n"] == series["winch_tension_n"].max()
    assert winch["tether_broke_at_s"] == pytest.approx(3900.0)
    assert winch["paid_out_m"] == pytest.approx(40.0)


def test_verdict_of_a_run_cut_short_marks_the_late_checks_unreached():
    series = {k: v[:25_000] for k, v in synthetic_run().items()}  # to 2499.9 s
    verdict = Verdict(scenario())
    for chunk in chunked(series, [4096] * 10):
        verdict.add(chunk)
    checks = {c["name"]: c for c in verdict.summary()["checks"]}
    assert checks["beta holds 4.5 deg before the step"]["reached"] is True
    late = checks["beta holds 5 deg after the step"]
    assert late["reached"] is False and late["passed"] is None
    assert late["flown_to_s"] == pytest.approx(2499.9)


def test_envelope_keeps_every_buckets_extremes_in_the_order_they_came():
    rng = np.random.default_rng(3)
    t = np.arange(1024) * 0.1
    values = rng.normal(size=1024)
    values[[16, 17]] = [9.0, -9.0]  # a spike: both ends must survive
    values[600:700] = math.nan  # buckets with nothing finite
    envelope = Envelope(max_points=200)
    for chunk in chunked({"t_s": t, "v": values}, [7, 33, 250, 1]):
        envelope.add(chunk)
    out = envelope.series()
    assert 100 <= out["t_s"].size <= 200 and envelope.bucket > 1
    pending = out["t_s"].size % 2  # a last, partial bucket comes raw
    pairs_t, pairs_v = (out[k][:out[k].size - pending].reshape(-1, 2) for k in ("t_s", "v"))
    covered = 0
    for (t_first, t_last), pair in zip(pairs_t, pairs_v):
        inside = values[(t >= t_first - 1e-9) & (t <= t_last + 1e-9)]
        covered += inside.size
        if np.isnan(inside).all():
            assert np.isnan(pair).all()
            continue
        assert sorted(pair) == [np.nanmin(inside), np.nanmax(inside)]
        assert pair[0] == inside[min(np.nanargmin(inside), np.nanargmax(inside))]
    assert covered + pending == 1024  # the buckets tile the series
    assert 9.0 in out["v"] and -9.0 in out["v"]
    assert np.isnan(out["v"]).any()


def test_envelope_of_any_length_stays_within_its_points_and_keeps_the_extremes():
    rng = np.random.default_rng(5)
    for n in (1, 999, 1000, 1001, 4097, 123_457):
        values = rng.normal(size=n)
        envelope = Envelope(max_points=1000)
        for chunk in chunked({"t_s": np.arange(n) * 0.1, "v": values},
                             list(rng.integers(1, 5000, size=200))):
            envelope.add(chunk)
        out = envelope.series()
        assert out["t_s"].size <= 1000 + envelope.bucket, n
        assert out["v"].max() == values.max() and out["v"].min() == values.min()
        assert np.all(np.diff(out["t_s"]) >= 0)
        assert out["t_s"][0] == 0.0 and out["t_s"][-1] == pytest.approx((n - 1) * 0.1)


def test_a_short_series_passes_through_the_figure_series_unchanged():
    series = {"t_s": np.arange(3000) * 0.1, "v": np.random.default_rng(4).normal(size=3000)}
    figure = FigureSeries(max_points=3000)
    for chunk in chunked(series, [1000, 999, 1]):
        figure.add(chunk)
    out = figure.series()
    assert all(np.array_equal(out[k], series[k]) for k in series)


def test_a_long_series_is_bounded_with_its_tail_at_full_resolution():
    n = 1_000_000  # 27.8 h at 0.1 s
    t = np.arange(n) * 0.1
    series = {"t_s": t, "v": np.sin(t / 100.0)}
    figure = FigureSeries(max_points=20_000, tail_s=250.0)
    for chunk in chunked(series, [65_536] * 16):
        figure.add(chunk)
    out = figure.series()
    assert out["t_s"].size <= 20_000 + figure.envelope.bucket + 2501
    tail = out["t_s"] >= t[-1] - 250.0
    assert np.array_equal(out["t_s"][tail], t[-2501:])
    assert np.all(np.diff(out["t_s"]) >= 0)
    assert out["v"].max() == pytest.approx(1.0, abs=1e-9) and out["v"].min() == pytest.approx(
        -1.0, abs=1e-9)


def test_the_spooled_npz_holds_every_sample_as_savez_would(tmp_path):
    series = synthetic_run(duration_s=300.0)
    series["beta_deg"][5] = math.nan
    with ColumnSpool(tmp_path) as spool:
        for chunk in chunked(series, [100, 1, 2000]):
            spool.add(chunk)
        spool.write_npz(tmp_path / "timeseries.npz")
        scratch = spool.folder
    assert not scratch.exists()
    with np.load(tmp_path / "timeseries.npz") as loaded:
        assert sorted(loaded.files) == sorted(series)
        for name, values in series.items():
            assert loaded[name].dtype == np.float64
            np.testing.assert_array_equal(loaded[name], values)


def write_synthetic_log(path: Path, duration_s: float, seed: int = 0,
                        estimate_dt_s: float = 0.02) -> dict:
    """A log as the ground station writes it: /truth at 10 Hz (flat SIGNALS records), the
    flight controller's /estimate (50 Hz) and its reference reports on /controller (2 Hz, the
    reference stepping at 100 s). Returns what was written, as arrays."""
    rng = np.random.default_rng(seed)
    t_truth = np.round(np.arange(0.0, duration_s, 0.1), 9)
    truth = {name: rng.normal(size=t_truth.size) for name in SIGNALS}
    truth["t_s"] = t_truth
    truth["beta_deg"] = 4.5 + np.sin(t_truth / 7.0)
    t_est = np.round(np.arange(0.0, duration_s, estimate_dt_s), 9)
    estimate = {"t_s": t_est, **{name: rng.normal(size=t_est.size) for name in ANGLES}}
    t_ref = np.round(np.arange(0.25, duration_s, 0.5), 9)
    reference = np.where(t_ref < 100.0, 4.5, 5.0)
    log = FlightLog(path, {"run": {"seed": str(seed)}})
    events = sorted([(t, 0, k) for k, t in enumerate(t_truth)] +
                    [(t + 0.005, 1, k) for k, t in enumerate(t_est)] +  # logged a little late
                    [(t + 0.005, 2, k) for k, t in enumerate(t_ref)])
    for t, kind, k in events:
        if kind == 0:
            log.record("/truth", int(t * 1e9), {name: float(v[k]) for name, v in truth.items()})
        elif kind == 1:
            log.record("/estimate", int(t * 1e9),
                       {name: float(v[k]) for name, v in estimate.items()})
        else:
            log.record("/controller", int(t * 1e9), {"t_s": float(t_ref[k]),
                                                      "beta_ref_deg": float(reference[k])})
    log.close()
    return {"truth": truth, "estimate": estimate, "t_ref": t_ref, "reference": reference}


@pytest.mark.parametrize("chunk_records", [7, 64, 100_000])
def test_streamed_log_series_equal_the_batch_computation(tmp_path, chunk_records):
    written = write_synthetic_log(tmp_path / "run.mcap", duration_s=150.0)
    truth, estimate = written["truth"], written["estimate"]
    parts = {"truth": [], "estimate": []}
    for kind, chunk in stream_series(tmp_path / "run.mcap", chunk_records):
        parts[kind].append(chunk)
    got = {kind: {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}
           for kind, chunks in parts.items()}

    # the reference held from each report (by the FC's own times), the first before any
    held = np.clip(np.searchsorted(written["t_ref"], truth["t_s"] + 1e-9, "right") - 1, 0, None)
    beta_ref = written["reference"][held]
    np.testing.assert_array_equal(got["truth"]["t_s"], truth["t_s"])
    np.testing.assert_allclose(got["truth"]["beta_ref_deg"], beta_ref)
    np.testing.assert_allclose(got["truth"]["beta_error_deg"], truth["beta_deg"] - beta_ref)
    np.testing.assert_array_equal(got["truth"]["chi_deg"], truth["chi_deg"])
    np.testing.assert_array_equal(got["estimate"]["t_s"], estimate["t_s"])
    for name in ANGLES:
        expected = estimate[name] - np.interp(estimate["t_s"], truth["t_s"], truth[name])
        np.testing.assert_allclose(got["estimate"][f"{name}_error"], expected, atol=1e-12)

    digest = digest_log(tmp_path / "run.mcap", chunk_records=chunk_records)
    batch = estimator_error(truth, estimate, after_s=ESTIMATOR_SETTLE_S)
    assert digest.truth_samples == truth["t_s"].size
    for name in ANGLES:
        assert digest.estimator_error[name]["rms"] == pytest.approx(batch[name]["rms"], rel=1e-9)
        assert digest.estimator_error[name]["max_abs"] == pytest.approx(batch[name]["max_abs"])


def peak_analysis_bytes(path: Path) -> int:
    verdict = Verdict(scenario())
    tracemalloc.start()
    try:
        digest_log(path, also=[verdict], chunk_records=512, max_points=4000)
        verdict.summary()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_the_analysis_of_a_log_four_times_longer_takes_no_more_memory(tmp_path):
    """With figure series capped at 4000 points, a 2000 s log and an 8000 s one are both past
    the cap: the longer must not need more than the shorter plus a margin (the whole-array
    analysis needed four times as much)."""
    short, long = tmp_path / "short.mcap", tmp_path / "long.mcap"
    write_synthetic_log(short, duration_s=2000.0, estimate_dt_s=0.1)
    write_synthetic_log(long, duration_s=8000.0, estimate_dt_s=0.1)
    small, large = peak_analysis_bytes(short), peak_analysis_bytes(long)
    assert large < 1.2 * small, (small, large)
