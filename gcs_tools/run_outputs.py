"""What a finished run leaves in its directory, whoever flew it (`autogyro run`, the flight
API, a batch run): the checks judged on its time series, summary.json with the outcome,
timeseries.npz, the figures, and the console report."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .chain import INTERRUPTED, ChainResult
from .flight_log import json_safe
from .log_series import ESTIMATOR_SETTLE_S, LogSeries, digest_log, estimator_error
from .memory_watch import peak_rss_mb
from .plots import attitude_figure, estimator_figure, rotor_figure, winch_figure, winch_moved
from .scenario import Scenario
from .series_digest import ColumnSpool
from .verdict import Verdict


def draw_figures(series: dict, out: Path, title: str, estimate: dict | None = None) -> None:
    attitude_figure(series, out / "attitude_control.png", title)
    rotor_figure(series, out / "rotor_states.png", title)
    if winch_moved(series):
        winch_figure(series, out / "winch.png", title)
    if estimate is not None and estimate["t_s"].size > 1:
        estimator_figure(series, estimate, out / "estimator.png", title,
                         settle_s=ESTIMATOR_SETTLE_S)


def outcome(summary: dict) -> str:
    """controlled (every check holds), degraded (flying, some check fails), crashed (the
    model left its physical range, or a process died, with the reason), or interrupted (Ctrl-C
    before the end: its checks are judged only where their windows were flown)."""
    if summary.get("interrupted"):
        return "interrupted"
    if summary.get("diverged"):
        return f"crashed: {summary['diverged']}"
    if summary.get("failure"):
        return f"crashed: {summary['failure']}"
    return "controlled" if summary.get("passed") else "degraded"


def judged(scenario: Scenario, series: dict, divergence=None) -> dict:
    """The checks and summary of a whole series (the offline runner's)."""
    verdict = Verdict(scenario)
    verdict.add(series)
    return verdict.summary(divergence)


def _analysed(scenario: Scenario, out: Path, result: ChainResult) -> tuple[dict, LogSeries]:
    """(summary, figure series) of a chain run: one streaming pass over its log, in fixed
    memory; writes timeseries.npz (every sample) from the spooled columns."""
    verdict = Verdict(scenario)
    if not all(path.exists() for path in result.logs):  # ended before its log was opened
        empty = {"t_s": np.zeros(0)}
        return verdict.summary(result.sitl_stats.get("diverged")), LogSeries(
            empty, empty, estimator_error(empty, empty), 0)
    with peak_rss_mb() as memory, ColumnSpool(out) as spool:
        series = digest_log(list(result.logs), also=(verdict, spool))
        if series.truth_samples >= 2:
            spool.write_npz(out / "timeseries.npz")
        summary = verdict.summary(result.sitl_stats.get("diverged"))
    summary["analysis_memory_mb"] = memory or None  # the runner's RSS and peak (+ figures')
    return summary, series


def chain_summary(scenario: Scenario, out: Path, result: ChainResult):
    """(summary, figure series or None, estimate figure series, title) of a chain run, from its
    log; writes timeseries.npz."""
    summary, series = _analysed(scenario, out, result)
    flown = series.truth_samples >= 2
    summary["mode"] = "chain"
    summary["seed"] = scenario.seed
    summary["interrupted"] = result.failure == INTERRUPTED
    summary["failure"] = None if summary["interrupted"] else result.failure
    summary["passed"] = bool(summary.get("passed")) and result.failure is None
    summary["station_events"] = result.station_events
    summary["log"] = str(result.log_path)
    summary["log_files"] = [str(path) for path in result.logs]  # its parts, if it rolled over
    summary["tlog"] = str(result.tlog_path) if result.tlog_path else None
    summary["wall_time_s"] = result.wall_time_s
    summary["real_time_factor"] = result.sim_time_s / max(result.wall_time_s, 1e-9)
    summary["chain"] = _chain_figures(result, series, flown)
    title = f"{scenario.name}: full MAVLink chain, controller on the EKF estimate"
    return summary, (series.truth if flown else None), series.estimate, title


def _chain_figures(result: ChainResult, series: LogSeries, flown: bool) -> dict:
    sitl, fc = result.sitl_stats, result.fc_stats
    figures = {"sim_time_s": result.sim_time_s,
               "lockstep_real_time_factor": sitl.get("lockstep_real_time_factor"),
               "lockstep_resends": sitl.get("resends"), "lockstep_losses":
                   sitl.get("lockstep_losses"), "stale_controls": sitl.get("stale_controls"),
               "bad_frames": sitl.get("bad_frames"), "station_resends": result.station_resends,
               "control_period_p99_ms": fc.get("control_period_p99_ms"),
               "statustexts": result.statustexts[-20:],
               "pacing": {"lag_ms": sitl.get("lag_ms"), "overruns": sitl.get("overruns"),
                          "overrun_rate": sitl.get("overrun_rate"),
                          "catch_up": sitl.get("catch_up")},  # real-time runs: how it did
               "winch_energy_j": sitl.get("winch_energy_j"),  # the SITL's, every 4 ms step
               "winch_electrical_energy_j": sitl.get("winch_electrical_energy_j"),
               "injected_failures": sitl.get("injected_failures"),
               "tether_broke_at_s": sitl.get("tether_broke_at_s"),
               "memory": result.memory}
    if flown:
        figures["estimator_error_deg"] = series.estimator_error
    return figures


def write_outputs(summary: dict, out: Path, series: dict | None, title: str,
                  estimate: dict | None = None) -> dict:
    """Sets the outcome, writes summary.json and draws the figures; returns the summary."""
    summary["outcome"] = outcome(summary)
    _write_summary(summary, out)  # first: figures that fail to draw lose nothing
    if series is not None and series["t_s"].size > 1:
        with peak_rss_mb() as drawing:
            draw_figures(series, out, title, estimate)
        if summary.get("analysis_memory_mb") and drawing:
            _add_drawing_peak(summary["analysis_memory_mb"], drawing["peak_mb"])
            _write_summary(summary, out)
    return summary


def _write_summary(summary: dict, out: Path) -> None:
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=2) + "\n")


def _add_drawing_peak(memory: dict, drawing_peak_mb: float) -> None:
    """The analysis' peak (MB) becomes that of the log's pass and the figures together."""
    memory["log_pass_peak_mb"] = memory["peak_mb"]
    memory["figures_peak_mb"] = drawing_peak_mb
    memory["peak_mb"] = max(memory["peak_mb"], drawing_peak_mb)
    memory["peak_above_before_mb"] = memory["peak_mb"] - memory["rss_before_mb"]


def _report_check(check: dict) -> None:
    window = (f"{check['name']}: {check['stat']} of {check['signal']} over "
              f"{check['window_s'][0]:g}-{check['window_s'][1]:g} s")
    if check["passed"] is None:
        print(f"NOT REACHED  {window} (flown to {check['flown_to_s']:.1f} s)")
    else:
        print(f"{'PASS' if check['passed'] else 'FAIL'}  {window} = {check['value']:.4g}")


def _report_memory(memory: dict | None) -> None:
    """Each process's growth per simulated hour, once the run was long enough to fit one."""
    processes = (memory or {}).get("processes", {})
    if not processes or any(p["growth_mb_per_h"] is None for p in processes.values()):
        return
    figures = ", ".join(f"{name} {p['growth_mb_per_h']:+.2f} (max {p['rss_max_mb']:.0f})"
                        for name, p in processes.items())
    print(f"memory growth per simulated hour after {memory['warm_up_s']:.0f} s, MB: {figures}")


def report(summary: dict, out: Path) -> None:
    """The run's result on stdout: station events, every check, the failure, the outcome, the
    speed."""
    for event in summary.get("station_events") or ():
        print(f"station  t = {event['t_s']:.1f} s: {event['what']}")
    for check in summary["checks"]:
        _report_check(check)
    if summary.get("diverged"):
        print(f"FAIL  run diverged: {summary['diverged']}")
    if summary.get("failure"):
        print(f"FAIL  {summary['failure']}")
    print(f"outcome: {summary['outcome']}")
    chain = summary.get("chain")
    if chain and chain.get("estimator_error_deg", {}).get("samples"):
        e = chain["estimator_error_deg"]
        print(f"estimator RMS error: xi {e['xi_deg']['rms']:.4f}, beta {e['beta_deg']['rms']:.4f},"
              f" chi {e['chi_deg']['rms']:.4f} deg over {e['samples']} samples")
    _report_memory((chain or {}).get("memory"))
    print(f"{summary.get('duration_s', 0.0):.0f} s simulated in {summary['wall_time_s']:.1f} s "
          f"({summary.get('real_time_factor', 0.0):.1f}x real time); results in {out}/")
