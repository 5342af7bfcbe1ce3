"""Dryden turbulence: the variance and the correlation the MIL-F-8785C spectra imply, the
filters' exact discretisation (same statistics at any step), determinism, and calm air."""

import math

import numpy as np
import pytest

from sitl.model import turbulence as T

SIGMA, LENGTH, SPEED = 1.5, 20.0, 10.0  # tau = L / V = 2 s: many correlation times, fast
TAU = LENGTH / SPEED


def _gusts(dt, n, seed=3):
    filters = T.dryden(SIGMA, LENGTH, SPEED, dt)
    rng = np.random.default_rng(seed)
    state = T.stationary_state(filters, rng)
    out = np.empty((n, 3))
    for k in range(n):
        state = T.advance(filters, state, rng)
        out[k] = T.gust_along_wind(filters, state)
    return out


def _autocorrelation(x, lag):
    x = x - x.mean()
    return float(np.mean(x[:-lag] * x[lag:]) / np.var(x))


@pytest.mark.slow
@pytest.mark.parametrize("dt", [0.004, 0.05])
def test_variance_and_correlation_at_any_step(dt):
    n = int(4000 * TAU / dt)  # 4000 correlation times
    g = _gusts(dt, n)
    np.testing.assert_allclose(g.std(axis=0), SIGMA, rtol=0.04)
    lag = int(round(TAU / dt))
    # Dryden: R_u(L) = e^-1; R_v(L) = R_w(L) = (1 - 1/2) e^-1
    assert _autocorrelation(g[:, 0], lag) == pytest.approx(math.exp(-1), abs=0.03)
    for i in (1, 2):
        assert _autocorrelation(g[:, i], lag) == pytest.approx(0.5 * math.exp(-1), abs=0.03)
    # R_v crosses zero at 2L: the second-order filter's signature (R_u never does)
    zero = int(round(2 * TAU / dt))
    assert abs(_autocorrelation(g[:, 1], zero)) < 0.04
    assert _autocorrelation(g[:, 0], zero) == pytest.approx(math.exp(-2), abs=0.03)


def test_same_seed_same_gusts_and_calm_wind_draws_nothing():
    np.testing.assert_array_equal(_gusts(0.01, 500, seed=9), _gusts(0.01, 500, seed=9))
    assert not np.array_equal(_gusts(0.01, 500, seed=9), _gusts(0.01, 500, seed=10))
    rng = np.random.default_rng(1)
    field = T.WindField(0.0, 533.0, 0.01, rng)
    before = rng.bit_generator.state
    np.testing.assert_array_equal(field.step(10.0, 30.0),
                                  [10 * math.cos(math.radians(30)),
                                   10 * math.sin(math.radians(30)), 0.0])
    assert rng.bit_generator.state == before


def test_gusts_turn_with_the_wind():
    filters = T.dryden(SIGMA, LENGTH, SPEED, 0.01)
    state = np.array([1.0, 0.0, 0.0, 0.0, 0.0])  # a pure along-wind gust of 1 m/s
    np.testing.assert_allclose(T.gust_vector(filters, state, 90.0), [0.0, 1.0, 0.0], atol=1e-12)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="length"):
        T.dryden(1.0, 0.0, 10.0, 0.01)
