"""The calibrated blade (chord, collective pitch) reproduces the paper's tip-speed ratios, and the
calibration's own bookkeeping (bounds, frontier, admissibility) does what docs/calibration.md
says."""

import math
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest

from analysis import calibration as cal
from analysis.paper import MU_GOAL, MU_TARGETS
from sitl.model.params import describe_params

# docs/calibration.md: mu of the default blade at (4.5, 5, 7) deg, V_w = 10 m/s, l_t = 1000 m
DOCUMENTED_MU = (0.2214, 0.2111, 0.1786)


@pytest.fixture(scope="module")
def default_blade(params):
    with ThreadPoolExecutor(1) as pool:
        return cal.evaluate(params, [(params.rotor.chord_m, params.rotor.collective_pitch_deg)],
                            pool, betas_extra=())[0]


@pytest.mark.slow
def test_defaults_hit_the_paper_mu_within_the_goal(default_blade):
    assert not default_blade.failure
    assert np.all(np.abs(default_blade.residuals) <= MU_GOAL), default_blade.residuals


def test_defaults_are_the_documented_calibration(default_blade):
    np.testing.assert_allclose(default_blade.mu, DOCUMENTED_MU, atol=1e-3)


def test_defaults_say_where_they_come_from():
    rows = {r["name"]: r for r in describe_params() if r["section"] == "rotor"}
    for name in ("chord_m", "collective_pitch_deg"):
        assert rows[name]["source"] == "calibrated"
        assert "autogyro calibrate" in rows[name]["doc"] and "2026-12-14" in rows[name]["doc"]


def test_chord_bounds_follow_from_solidity(params):
    low, high = cal.chord_bounds_m(params)
    assert cal.solidity(params, low) == pytest.approx(0.02)
    assert cal.solidity(params, high) == pytest.approx(0.10)
    assert 0.02 <= cal.solidity(params, params.rotor.chord_m) <= 0.10
    assert 0.0 <= params.rotor.collective_pitch_deg <= 8.0


def _candidate(chord, pitch, mu, margin=100.0, failure=""):
    return cal.Candidate(chord, pitch, tuple(mu), (margin,) * 4, (4.5, 5.0, 7.0, 9.0), failure)


def test_balanced_pitch_equalises_the_end_residuals(monkeypatch):
    """With mu falling linearly in theta_0 (slope 0.012/deg) and a flatter beta slope than the
    paper's, the secant lands where the 4.5- and 7-deg residuals are equal and opposite."""
    def fake_point(args):
        _, _, pitch, beta = args
        mu = 0.25 - 0.012 * (pitch - 3.0) - 0.017 * (beta - 4.5)
        return SimpleNamespace(converged=True, reason="",
                               steady=SimpleNamespace(mu=np.full(4, mu)))
    monkeypatch.setattr(cal, "_point", fake_point)
    with ThreadPoolExecutor(1) as pool:
        pitch = cal.balanced_pitch(None, 0.13, pool)
    low = 0.25 - 0.012 * (pitch - 3.0) - 0.23
    high = 0.25 - 0.012 * (pitch - 3.0) - 0.017 * 2.5 - 0.17
    assert low == pytest.approx(-high, abs=1e-4)


def test_choice_balances_goal_and_lift_headroom_else_takes_the_best_fit():
    targets = np.array([m for _, m in MU_TARGETS])
    assert _candidate(0.1, 3.0, targets).admissible
    assert not _candidate(0.1, 3.0, targets, margin=-1.0).admissible
    failed = _candidate(0.1, 3.0, [math.nan] * 3, failure="beta 9: infeasible")
    assert not failed.admissible and failed.max_abs_residual == math.inf
    weight = 700.0
    frontier = [_candidate(0.11, 3.0, targets + 0.002, margin=-5.0),  # inadmissible
                _candidate(0.12, 3.0, targets + 0.007, margin=20.0),  # headrooms 0.3, 0.03
                _candidate(0.13, 3.0, targets + 0.0085, margin=160.0),  # 0.15, 0.23
                _candidate(0.14, 3.0, targets + 0.0099, margin=330.0),  # 0.01, 0.47
                _candidate(0.15, 3.0, targets + 0.012, margin=550.0)]  # misses the goal
    assert cal.choose(frontier, weight).chord_m == 0.13
    outside = [_candidate(0.14, 3.0, targets + 0.011, margin=180.0),
               _candidate(0.15, 3.0, targets + 0.012, margin=400.0)]
    assert cal.choose(outside, weight).chord_m == 0.14
    assert cal.choose([failed], weight) is None


def test_the_frontier_chords_are_an_option_within_the_solidity_bounds(capsys):
    from gcs_tools.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["calibrate"]).chords == cal.FRONTIER_CHORDS_M
    assert parser.parse_args(["calibrate", "--chords", "0.14,0.13"]).chords == (0.13, 0.14)
    assert parser.parse_args(["calibrate", "--chords", "0.12:0.13:0.005"]).chords == \
        (0.12, 0.125, 0.13)
    with pytest.raises(SystemExit) as refused:
        parser.parse_args(["calibrate", "--chords", "0.3"])  # solidity 0.125 > 0.10
    assert refused.value.code == 2
    assert "--chords '0.3'" in capsys.readouterr().err
