"""What a run shows: the scenario's checks and the summary figures compared with the paper.

Both read only the time series (signal name -> array), so the offline runner and the logs of
the full MAVLink chain are judged by the same code.

A check whose window the run did not fly to its end (an interrupted or crashed run, or one
whose samples stop short of the window's end by more than REACH_SLACK_S beyond one record
interval) is `not reached`: passed is None, neither a pass nor a failure, and no value is
computed from the part that was flown.
"""

from __future__ import annotations

import math

import numpy as np

from .scenario import Check, Scenario

ROTORS = ("A", "B", "D", "E")
WINDOW_S = 200.0  # the paper's "last 200 s before and after the step"
REACH_SLACK_S = 0.1  # a chain run stops within 0.05 s of its duration, between two samples


def _window(series, start: float, end: float) -> np.ndarray:
    t = series["t_s"]
    return (t >= start - 1e-9) & (t <= end + 1e-9)


def statistic(values: np.ndarray, stat: str) -> float:
    if values.size == 0:
        return math.nan
    return {"mean": np.mean, "mean_abs": lambda v: np.mean(np.abs(v)), "max": np.max,
            "min": np.min, "max_abs": lambda v: np.max(np.abs(v)), "final": lambda v: v[-1],
            "std": np.std}[stat](values).item()


def reached(check: Check, series, record_interval_s: float = 0.0) -> bool:
    """Whether the samples cover the check's window to its end (within one record interval)."""
    t = series["t_s"]
    return t.size > 0 and float(t[-1]) >= check.to_s - record_interval_s - REACH_SLACK_S


def evaluate_check(check: Check, series, record_interval_s: float = 0.0) -> dict:
    result = {"name": check.name, "signal": check.signal, "stat": check.stat,
              "window_s": [check.from_s, check.to_s], "min": check.min, "max": check.max}
    if not reached(check, series, record_interval_s):
        t = series["t_s"]
        return {**result, "value": None, "passed": None, "reached": False,
                "flown_to_s": float(t[-1]) if t.size else 0.0}
    value = statistic(series[check.signal][_window(series, check.from_s, check.to_s)], check.stat)
    passed = math.isfinite(value) and (check.min is None or value >= check.min) and \
        (check.max is None or value <= check.max)
    return {**result, "value": value, "passed": bool(passed), "reached": True}


def _windows(scenario: Scenario, series) -> tuple[tuple[float, float], tuple[float, float]]:
    """(before, after): the last WINDOW_S s before the first pitch step, and of the run."""
    end = float(series["t_s"][-1])
    step = scenario.first_action_time("beta_ref_deg")
    if step is None:
        step = end
    return (max(0.0, step - WINDOW_S), step), (max(0.0, end - WINDOW_S), end)


def _mean(series, name, window) -> float:
    return statistic(series[name][_window(series, *window)], "mean")


def summarize(scenario: Scenario, series, checks: list[dict], *, divergence=None) -> dict:
    """The summary.json figures (keys as in the issue), checks and the run's status."""
    before, after = _windows(scenario, series)
    step = scenario.first_action_time("beta_ref_deg")
    transition = (step, float(series["t_s"][-1])) if step is not None else \
        (0.1 * scenario.duration_s, float(series["t_s"][-1]))
    mask = _window(series, *transition)
    u_all = np.concatenate([series[f"u{i + 1}_nm"] for i in range(4)])
    summary = {
        "scenario": scenario.name,
        "duration_s": float(series["t_s"][-1]),
        "windows_s": {"before": list(before), "after": list(after), "transition": list(transition)},
        "beta_error_deg": {
            "before": statistic(series["beta_error_deg"][_window(series, *before)], "mean_abs"),
            "after": statistic(series["beta_error_deg"][_window(series, *after)], "mean_abs")},
        "chi_peak_deg": statistic(series["chi_deg"][mask], "max_abs"),
        "xi_peak_deg": statistic(series["xi_deg"][mask], "max_abs"),
        "u_min_nm": float(u_all.min()),
        "u_max_nm": float(u_all.max()),
        "omega_before_rad_s": {r: _mean(series, f"omega_{r}_rad_s", before) for r in ROTORS},
        "omega_after_rad_s": {r: _mean(series, f"omega_{r}_rad_s", after) for r in ROTORS},
        "y_c_final_m": float(series["y_c_m"][-1]),
        "z_c_before_m": _mean(series, "z_c_m", before),
        "z_c_after_m": _mean(series, "z_c_m", after),
        "x_c_before_m": _mean(series, "x_c_m", before),
        "x_c_after_m": _mean(series, "x_c_m", after),
        "tension_before_n": _mean(series, "tension_n", before),
        "tension_after_n": _mean(series, "tension_n", after),
        "mu_before": {r: _mean(series, f"mu_{r}", before) for r in ROTORS},
        "mu_after": {r: _mean(series, f"mu_{r}", after) for r in ROTORS},
        "u_mean_after_nm": [_mean(series, f"u{i + 1}_nm", after) for i in range(4)],
        "winch": winch_summary(series),
        "checks": checks,
        "diverged": None if divergence is None else str(divergence),
    }
    summary["passed"] = divergence is None and all(c["passed"] is True for c in checks)
    return summary


def winch_summary(series) -> dict | None:
    """What the winch did: the line's range, the energy it made (its own integral, and the
    recorded tension times speed integrated again, a check of the first), the tether's fate."""
    if "winch_length_m" not in series or not np.any(np.isfinite(series["winch_length_m"])):
        return None
    t, length = series["t_s"], series["winch_length_m"]
    power = np.nan_to_num(series["winch_tension_n"] * series["winch_speed_m_s"])
    attached = series["tether_attached"]
    broke = np.flatnonzero(attached < 0.5)
    return {"length_initial_m": float(length[0]), "length_final_m": float(length[-1]),
            "paid_out_m": float(length[-1] - length[0]),
            "energy_j": float(series["winch_energy_j"][-1]),
            "energy_from_series_j": float(np.trapezoid(power, t)),
            "peak_tension_n": float(np.nanmax(series["winch_tension_n"])),
            "peak_power_w": float(np.nanmax(np.abs(power))),
            "tether_broke_at_s": float(t[broke[0]]) if broke.size else None}


def step_metrics(series, t_step_s: float, signal: str, before: float, after: float,
                 settle_band: float = 0.5) -> dict:
    """A step of `signal` from `before` to `after` at t_step_s: the 10-90 % rise time (s), the
    overshoot beyond `after` (same units, and % of the step), and the settling time: the last
    time after the step the signal was outside after +- settle_band (s after the step; NaN if
    it never left it)."""
    t, y = series["t_s"], series[signal]
    after_step = t >= t_step_s - 1e-9
    t, y = t[after_step], y[after_step]
    step = after - before
    progress = (y - before) / step
    t10 = t[np.argmax(progress >= 0.1)] if np.any(progress >= 0.1) else math.nan
    t90 = t[np.argmax(progress >= 0.9)] if np.any(progress >= 0.9) else math.nan
    overshoot = float(np.max((y - after) * math.copysign(1.0, step)))
    outside = np.nonzero(np.abs(y - after) > settle_band)[0]
    settled = t[outside[-1]] - t_step_s if outside.size else math.nan
    return {"rise_time_s": float(t90 - t10), "overshoot": max(overshoot, 0.0),
            "overshoot_percent": 100.0 * max(overshoot, 0.0) / abs(step),
            "settling_time_s": float(settled)}
