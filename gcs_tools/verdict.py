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
from .series_digest import Tail
from .window_stats import EDGE_S, Moments, WindowStats

ROTORS = ("A", "B", "D", "E")
WINDOW_S = 200.0  # the paper's "last 200 s before and after the step"
REACH_SLACK_S = 0.1  # a chain run stops within 0.05 s of its duration, between two samples


def _window(series, start: float, end: float) -> np.ndarray:
    t = series["t_s"]
    return (t >= start - EDGE_S) & (t <= end + EDGE_S)


def statistic(values: np.ndarray, stat: str) -> float:
    moments = Moments()
    moments.add(values)
    return moments.value(stat)


def reached(check: Check, series, record_interval_s: float = 0.0) -> bool:
    """Whether the samples cover the check's window to its end (within one record interval)."""
    t = series["t_s"]
    return t.size > 0 and _reaches(check, float(t[-1]), record_interval_s)


def _reaches(check: Check, flown_to_s: float, record_interval_s: float) -> bool:
    return flown_to_s >= check.to_s - record_interval_s - REACH_SLACK_S


def _check_result(check: Check, window: WindowStats, flown_to_s: float | None,
                  record_interval_s: float) -> dict:
    result = {"name": check.name, "signal": check.signal, "stat": check.stat,
              "window_s": [check.from_s, check.to_s], "min": check.min, "max": check.max}
    if flown_to_s is None or not _reaches(check, flown_to_s, record_interval_s):
        return {**result, "value": None, "passed": None, "reached": False,
                "flown_to_s": flown_to_s or 0.0}
    value = window.value(check.signal, check.stat)
    passed = math.isfinite(value) and (check.min is None or value >= check.min) and \
        (check.max is None or value <= check.max)
    return {**result, "value": value, "passed": bool(passed), "reached": True}


def evaluate_check(check: Check, series, record_interval_s: float = 0.0) -> dict:
    window = WindowStats(check.from_s, check.to_s, [check.signal])
    window.add(series)
    t = series["t_s"]
    return _check_result(check, window, float(t[-1]) if t.size else None, record_interval_s)


BEFORE_SIGNALS = ("beta_error_deg", "z_c_m", "x_c_m", "tension_n") + tuple(
    f"omega_{r}_rad_s" for r in ROTORS) + tuple(f"mu_{r}" for r in ROTORS)
AFTER_SIGNALS = BEFORE_SIGNALS + tuple(f"u{i + 1}_nm" for i in range(4))
U_SIGNALS = tuple(f"u{i + 1}_nm" for i in range(4))


class Verdict:
    """The checks and the summary figures of a run whose time series comes in chunks (in time
    order), in fixed memory: each window's statistics accumulate as its samples pass, and the
    last WINDOW_S s (the `after` window, known only at the end) are kept whole."""

    def __init__(self, scenario: Scenario, record_interval_s: float | None = None):
        self.scenario = scenario
        self.record_interval_s = scenario.record_interval_s if record_interval_s is None \
            else record_interval_s
        self.check_windows = [WindowStats(c.from_s, c.to_s, [c.signal]) for c in scenario.checks]
        self.step_s = scenario.first_action_time("beta_ref_deg")
        self.before = None if self.step_s is None else \
            WindowStats(max(0.0, self.step_s - WINDOW_S), self.step_s, BEFORE_SIGNALS)
        start = self.step_s if self.step_s is not None else 0.1 * scenario.duration_s
        self.transition = WindowStats(start, math.inf, ("chi_deg", "xi_deg"))
        self.u_all = Moments()
        self.tail = Tail(WINDOW_S + 1.0)
        self.winch = WinchTally()
        self.first_t_s: float | None = None
        self.last_t_s: float | None = None
        self.samples = 0

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        if chunk["t_s"].size == 0:
            return
        for window in self.check_windows + [self.transition] + (
                [self.before] if self.before else []):
            window.add(chunk)
        for name in U_SIGNALS:
            self.u_all.add(chunk[name])
        self.tail.add({k: chunk[k] for k in ("t_s", *AFTER_SIGNALS, "y_c_m")})
        self.winch.add(chunk)
        if self.first_t_s is None:
            self.first_t_s = float(chunk["t_s"][0])
        self.last_t_s = float(chunk["t_s"][-1])
        self.samples += chunk["t_s"].size

    def checks(self) -> list[dict]:
        flown_to = self.last_t_s if self.samples else None
        return [_check_result(c, w, flown_to, self.record_interval_s)
                for c, w in zip(self.scenario.checks, self.check_windows)]

    def windows(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(before, after): the last WINDOW_S s before the first pitch step, and of the run."""
        end = self.last_t_s
        step = end if self.step_s is None else self.step_s
        return (max(0.0, step - WINDOW_S), step), (max(0.0, end - WINDOW_S), end)

    def summary(self, divergence=None) -> dict:
        """The summary.json figures (keys as in the issue), checks and the run's status."""
        checks = self.checks()
        if self.samples < 2:  # nothing flown to summarise
            return {"scenario": self.scenario.name, "duration_s": 0.0, "checks": checks,
                    "diverged": None if divergence is None else str(divergence),
                    "passed": False}
        before, after = self.windows()
        tail = self.tail.series()
        after_stats = WindowStats(*after, AFTER_SIGNALS)
        after_stats.add(tail)
        if self.before is None:  # no step: "before" is the run's last WINDOW_S s as well
            before_stats = after_stats
        else:
            before_stats = self.before
        summary = {
            "scenario": self.scenario.name,
            "duration_s": self.last_t_s,
            "windows_s": {"before": list(before), "after": list(after),
                          "transition": [self.transition.from_s, self.last_t_s]},
            "beta_error_deg": {"before": before_stats.value("beta_error_deg", "mean_abs"),
                               "after": after_stats.value("beta_error_deg", "mean_abs")},
            "chi_peak_deg": self.transition.value("chi_deg", "max_abs"),
            "xi_peak_deg": self.transition.value("xi_deg", "max_abs"),
            "u_min_nm": self.u_all.value("min"),
            "u_max_nm": self.u_all.value("max"),
            "omega_before_rad_s": {r: before_stats.value(f"omega_{r}_rad_s", "mean")
                                   for r in ROTORS},
            "omega_after_rad_s": {r: after_stats.value(f"omega_{r}_rad_s", "mean")
                                  for r in ROTORS},
            "y_c_final_m": float(tail["y_c_m"][-1]),
            "z_c_before_m": before_stats.value("z_c_m", "mean"),
            "z_c_after_m": after_stats.value("z_c_m", "mean"),
            "x_c_before_m": before_stats.value("x_c_m", "mean"),
            "x_c_after_m": after_stats.value("x_c_m", "mean"),
            "tension_before_n": before_stats.value("tension_n", "mean"),
            "tension_after_n": after_stats.value("tension_n", "mean"),
            "mu_before": {r: before_stats.value(f"mu_{r}", "mean") for r in ROTORS},
            "mu_after": {r: after_stats.value(f"mu_{r}", "mean") for r in ROTORS},
            "u_mean_after_nm": [after_stats.value(name, "mean") for name in U_SIGNALS],
            "winch": self.winch.summary(),
            "checks": checks,
            "diverged": None if divergence is None else str(divergence),
        }
        summary["passed"] = divergence is None and all(c["passed"] is True for c in checks)
        return summary


def summarize(scenario: Scenario, series, checks: list[dict] | None = None, *,
              divergence=None) -> dict:
    """The summary of a whole series at once (the offline runner's): Verdict on one chunk.
    `checks`, if given, replace the ones judged here."""
    verdict = Verdict(scenario)
    verdict.add(series)
    summary = verdict.summary(divergence)
    if checks is not None:
        summary["checks"] = checks
        summary["passed"] = divergence is None and all(c["passed"] is True for c in checks)
    return summary


class WinchTally:
    """What the winch did: the line's range, the energy it made (its own integral, and the
    recorded tension times speed integrated again, a check of the first), the tether's fate."""

    def __init__(self):
        self.moved = False
        self.length_initial_m = self.length_final_m = self.energy_j = math.nan
        self.energy_from_series_j = 0.0
        self.peak_tension_n = self.peak_power_w = math.nan
        self.tether_broke_at_s: float | None = None
        self._last: tuple[float, float] | None = None  # (t, power) of the previous chunk's end
        self._started = False

    def add(self, chunk: dict[str, np.ndarray]) -> None:
        if "winch_length_m" not in chunk or chunk["t_s"].size == 0:
            return
        t, length = chunk["t_s"], chunk["winch_length_m"]
        power = np.nan_to_num(chunk["winch_tension_n"] * chunk["winch_speed_m_s"])
        if not self._started:
            self.length_initial_m, self._started = float(length[0]), True
        self.moved = self.moved or bool(np.any(np.isfinite(length)))
        self.length_final_m = float(length[-1])
        self.energy_j = float(chunk["winch_energy_j"][-1])
        if self._last is not None:  # the segment between two chunks
            t = np.concatenate([[self._last[0]], t])
            power = np.concatenate([[self._last[1]], power])
        self.energy_from_series_j += float(np.trapezoid(power, t))
        self._last = (float(t[-1]), float(power[-1]))
        self.peak_tension_n = float(np.fmax(self.peak_tension_n,
                                            np.fmax.reduce(chunk["winch_tension_n"])))
        self.peak_power_w = float(np.fmax(self.peak_power_w, np.max(np.abs(power))))
        broke = np.flatnonzero(chunk["tether_attached"] < 0.5)
        if self.tether_broke_at_s is None and broke.size:
            self.tether_broke_at_s = float(chunk["t_s"][broke[0]])

    def summary(self) -> dict | None:
        if not self.moved:
            return None
        return {"length_initial_m": self.length_initial_m,
                "length_final_m": self.length_final_m,
                "paid_out_m": self.length_final_m - self.length_initial_m,
                "energy_j": self.energy_j, "energy_from_series_j": self.energy_from_series_j,
                "peak_tension_n": self.peak_tension_n, "peak_power_w": self.peak_power_w,
                "tether_broke_at_s": self.tether_broke_at_s}


def winch_summary(series) -> dict | None:
    tally = WinchTally()
    tally.add(series)
    return tally.summary()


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
