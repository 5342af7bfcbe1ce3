"""Dryden turbulence (MIL-F-8785C), seeded: gusts added to the uniform mean wind.

Taylor's frozen-turbulence hypothesis with the mean wind speed V as the speed at which the
(almost stationary) tethered vehicle sweeps the turbulence field. Per axis, unit white noise
is shaped by
    longitudinal u:        H_u(s) = sigma sqrt(2 L / (pi V)) / (1 + (L/V) s)
    lateral v, vertical w: H(s)   = sigma sqrt(L / (pi V)) (1 + sqrt(3) (L/V) s) / (1 + (L/V) s)^2
so each component has variance sigma^2 (isotropic, one intensity and one scale length for the
three axes [assumed]; at the operating height of about 900 m MIL-F-8785C's "high altitude"
model uses L = 533 m). u is along the mean wind, v horizontal to its left, w up.

Discretisation: u is an exact first-order Gauss-Markov step, x+ = a x + sigma sqrt(1 - a^2) n
with a = exp(-V dt / L). v and w are the second-order filter in controllable form, advanced by
its exact matrix exponential with the noise covariance integrated exactly, so the variance is
sigma^2 at any step. The state is a plain array; the caller owns the numpy Generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .packing import wind_vector


@dataclass(frozen=True)
class DrydenDiscrete:
    """The discrete filters for one (sigma, L, V, dt)."""

    a_u: float
    b_u: float
    phi: np.ndarray  # (2, 2) lateral/vertical state transition
    noise_chol: np.ndarray  # (2, 2) Cholesky factor of the per-step state noise covariance
    out: np.ndarray  # (2,) output row: gust = out @ state
    sigma_u: float
    stationary_chol: np.ndarray  # (2, 2) Cholesky factor of the stationary state covariance


def dryden(sigma_m_s: float, length_m: float, speed_m_s: float, dt_s: float) -> DrydenDiscrete:
    if sigma_m_s < 0 or length_m <= 0 or dt_s <= 0:
        raise ValueError(f"turbulence: sigma {sigma_m_s} m/s must be >= 0, length {length_m} m "
                         f"and dt {dt_s} s > 0")
    speed = max(speed_m_s, 0.1)  # calm air: a very slow field, not a division by zero
    tau = length_m / speed
    a_u = math.exp(-dt_s / tau)
    b_u = sigma_m_s * math.sqrt(1.0 - a_u * a_u)
    # x' = A x + B n (n unit white), y = C x, with H(s) = k (1 + sqrt3 tau s) / (1 + tau s)^2.
    # The stationary covariance solves A P + P A^T + B B^T = 0: P = diag(tau^3, tau) / 4. The
    # gain k is then set so that C P C^T = sigma^2 (the standards differ by a factor pi in how
    # they scale the white noise; the variance is what they agree on).
    a_c = np.array([[0.0, 1.0], [-1.0 / tau**2, -2.0 / tau]])
    b_c = np.array([0.0, 1.0])
    p_stationary = np.diag([tau**3 / 4.0, tau / 4.0])
    shape = np.array([1.0 / tau**2, math.sqrt(3.0) / tau])
    c = shape * sigma_m_s / math.sqrt(shape @ p_stationary @ shape)
    # Van Loan: the exact discrete transition and noise covariance of (A, B B^T) over dt
    block = np.zeros((4, 4))
    block[:2, :2] = -a_c
    block[:2, 2:] = np.outer(b_c, b_c)
    block[2:, 2:] = a_c.T
    e = expm(block * dt_s)
    phi = e[2:, 2:].T
    q = phi @ e[:2, 2:]
    q = 0.5 * (q + q.T) + 1e-30 * np.eye(2)
    return DrydenDiscrete(a_u, b_u, phi, np.linalg.cholesky(q), c, sigma_m_s,
                          np.sqrt(p_stationary))


def stationary_state(filters: DrydenDiscrete, rng: np.random.Generator) -> np.ndarray:
    """A draw from the filters' stationary distribution (no start-up transient)."""
    state = np.empty(5)
    state[0] = filters.sigma_u * rng.standard_normal()
    state[1:3] = filters.stationary_chol @ rng.standard_normal(2)
    state[3:5] = filters.stationary_chol @ rng.standard_normal(2)
    return state


def advance(filters: DrydenDiscrete, state: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One step of the three filters; returns the new state (the old one is not changed)."""
    noise = rng.standard_normal(5)
    new = np.empty(5)
    new[0] = filters.a_u * state[0] + filters.b_u * noise[0]
    new[1:3] = filters.phi @ state[1:3] + filters.noise_chol @ noise[1:3]
    new[3:5] = filters.phi @ state[3:5] + filters.noise_chol @ noise[3:5]
    return new


def gust_along_wind(filters: DrydenDiscrete, state: np.ndarray) -> np.ndarray:
    """(u, v, w): along the mean wind, horizontal to its left, up (m/s)."""
    return np.array([state[0], filters.out @ state[1:3], filters.out @ state[3:5]])


def gust_vector(filters: DrydenDiscrete, state: np.ndarray,
                wind_direction_deg: float) -> np.ndarray:
    """The gust in the model's inertial frame (X, Y horizontal, Z up)."""
    u, v, w = gust_along_wind(filters, state)
    heading = math.radians(wind_direction_deg)
    c, s = math.cos(heading), math.sin(heading)
    return np.array([u * c - v * s, u * s + v * c, w])


class WindField:
    """The wind a run sees: the (changeable) mean wind plus Dryden gusts, one step at a time.

    With sigma = 0 it is the mean wind and draws nothing from the generator. With split_gust
    (for a wind profile, which scales the mean but not the gust) a step with gusts returns
    (mean, gust) as a (6,) vector, the form the model takes (aerodynamics.py)."""

    def __init__(self, sigma_m_s: float, length_m: float, dt_s: float,
                 rng: np.random.Generator, *, split_gust: bool = False):
        self.sigma, self.length, self.dt, self.rng = sigma_m_s, length_m, dt_s, rng
        self.split_gust = split_gust
        self._filters: DrydenDiscrete | None = None
        self._speed = math.nan
        self.state: np.ndarray | None = None
        self.gust = np.zeros(3)

    def step(self, speed_m_s: float, direction_deg: float) -> np.ndarray:
        """The wind for the next step (model frame, m/s): (3,), or (6,) with split_gust."""
        mean = wind_vector(speed_m_s, direction_deg)
        if self.sigma <= 0.0:
            return mean
        if speed_m_s != self._speed:  # the filters' time scale is L / V
            self._speed = speed_m_s
            self._filters = dryden(self.sigma, self.length, speed_m_s, self.dt)
            if self.state is None:
                self.state = stationary_state(self._filters, self.rng)
        self.state = advance(self._filters, self.state, self.rng)
        self.gust = gust_vector(self._filters, self.state, direction_deg)
        if self.split_gust:
            return np.concatenate([mean, self.gust])
        return mean + self.gust
