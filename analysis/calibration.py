"""Calibration of blade chord c and collective pitch theta_0 against the paper's tip-speed ratios.

Targets (analysis.paper.MU_TARGETS, at the paper's operating point V_w = 10 m/s, l_t = 1000 m):
mu = 0.23 at beta = 4.5 deg, 0.21 at 5 deg, 0.17 at 7 deg (mu averaged over the four rotors and
over four revolutions). Admissible (analysis.paper.ADMISSIBLE_BETA_RANGE_DEG,
docs/model.md §12): the
vehicle flies at every beta from 4.5 to 9 deg with the tether clear of the ground, i.e. the
equilibrium converges and the lift margin V - w l_t is >= 0. The net lift grows with beta over
that range, so the candidates are screened at its two ends and the chosen one is verified on the
whole range (VERIFY_BETAS).

Search, within docs/model.md §11's bounds (solidity 0.02-0.10, theta_0 0-8 deg):
1. a coarse grid over (c, theta_0): where the vehicle flies at all, and the shape of mu;
2. the trade-off frontier: at each of FRONTIER_CHORDS_M, the theta_0 of least max |residual|
   (scipy secant, see balanced_pitch); smaller chords match the paper's mu slope better but
   lift less (docs/model.md §12);
3. the choice (see choose), rounded to ROUND_CHORD_M and ROUND_PITCH_DEG;
4. verification of the rounded choice over VERIFY_BETAS.
Every point costs one rotor balance per beta (trim.balance_rotors, ~3 s), run on a process pool.
"""

from __future__ import annotations

import math
from concurrent.futures import Executor
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import root_scalar

from sitl.model import layout
from sitl.model.equilibrium import Equilibrium, solve_equilibrium
from sitl.model.params import VehicleParams

from .paper import (
    ADMISSIBLE_BETA_RANGE_DEG,
    MU_GOAL,
    MU_TARGETS,
    REFERENCE_TETHER_M,
    REFERENCE_WIND_M_S,
)

SOLIDITY_BOUNDS = (0.02, 0.10)
PITCH_BOUNDS_DEG = (0.0, 8.0)
_LOW, _HIGH = ADMISSIBLE_BETA_RANGE_DEG
VERIFY_BETAS = tuple(_LOW + 0.5 * k for k in range(round((_HIGH - _LOW) / 0.5) + 1))  # 4.5 .. 9.0
GRID_SOLIDITY = (0.02, 0.035, 0.05, 0.065, 0.08, 0.10)
GRID_PITCH_DEG = (0.0, 2.0, 2.75, 3.5, 4.25, 5.5, 8.0)
FRONTIER_CHORDS_M = (0.11, 0.12, 0.125, 0.13, 0.135, 0.14, 0.15, 0.17)
FRONTIER_GUESS_DEG = (3.0, 3.5)
PITCH_TOLERANCE_DEG = 0.01
ROUND_CHORD_M = 0.001  # the defaults are stated to 1 mm and 0.01 deg
ROUND_PITCH_DEG = 0.01


def chord_bounds_m(params: VehicleParams) -> tuple[float, float]:
    """Chord range from the solidity bounds: sigma = N_b c / (pi R)."""
    r = params.rotor.tip_radius_m
    return tuple(s * math.pi * r / layout.BLADES_PER_ROTOR for s in SOLIDITY_BOUNDS)


def solidity(params: VehicleParams, chord_m: float) -> float:
    return layout.BLADES_PER_ROTOR * chord_m / (math.pi * params.rotor.tip_radius_m)


def candidate_params(base: VehicleParams, chord_m: float, pitch_deg: float) -> VehicleParams:
    return replace(base,
                   rotor=replace(base.rotor, chord_m=float(chord_m),
                                 collective_pitch_deg=float(pitch_deg)),
                   tether=replace(base.tether, length_m=REFERENCE_TETHER_M),
                   environment=replace(base.environment, wind_speed_m_per_s=REFERENCE_WIND_M_S))


@dataclass(frozen=True)
class Candidate:
    """One (c, theta_0) evaluated: mu at the targets, lift margins at the screened betas."""

    chord_m: float
    pitch_deg: float
    mu: tuple  # mean mu at each MU_TARGETS beta (nan where not converged)
    lift_margin_n: tuple  # V - w l_t at each screened beta (nan where not converged)
    betas: tuple  # the screened betas, MU_TARGETS first
    failure: str  # "" when every screened beta converged

    @property
    def residuals(self) -> np.ndarray:
        return np.array(self.mu) - np.array([m for _, m in MU_TARGETS])

    @property
    def max_abs_residual(self) -> float:
        r = np.abs(self.residuals)
        return float(r.max()) if np.all(np.isfinite(r)) else math.inf

    @property
    def min_lift_margin_n(self) -> float:
        m = np.array(self.lift_margin_n)
        return float(m.min()) if np.all(np.isfinite(m)) else -math.inf

    @property
    def admissible(self) -> bool:
        return not self.failure and self.min_lift_margin_n >= 0.0


def _point(args) -> Equilibrium:
    base, chord, pitch, beta = args
    return solve_equilibrium(candidate_params(base, chord, pitch), beta)


def _betas(extra) -> tuple:
    betas = [b for b, _ in MU_TARGETS]
    return tuple(betas + [b for b in extra if b not in betas])


def candidate_from(chord: float, pitch: float, eqs: list[Equilibrium]) -> Candidate:
    """A candidate from its equilibria at _betas(...) order: MU_TARGETS first."""
    failure = "; ".join(f"beta {e.beta_deg:g}: {e.status}: {e.reason}"
                        for e in eqs if not e.converged)
    mu = tuple(float(e.steady.mu.mean()) if e.converged else math.nan
               for e in eqs[:len(MU_TARGETS)])
    margin = tuple(e.steady.lift_margin_n if e.converged else math.nan for e in eqs)
    return Candidate(float(chord), float(pitch), mu, margin,
                     tuple(e.beta_deg for e in eqs), failure)


def evaluate(base: VehicleParams, points, executor: Executor,
             betas_extra=ADMISSIBLE_BETA_RANGE_DEG) -> list[Candidate]:
    """Candidates for (chord, pitch) pairs; every (pair, beta) balance is one pool task."""
    betas = _betas(betas_extra)
    tasks = [(base, c, p, b) for c, p in points for b in betas]
    results = list(executor.map(_point, tasks))
    return [candidate_from(c, p, results[k * len(betas):(k + 1) * len(betas)])
            for k, (c, p) in enumerate(points)]


def grid_points(base: VehicleParams) -> list[tuple[float, float]]:
    r = base.rotor.tip_radius_m
    chords = [s * math.pi * r / layout.BLADES_PER_ROTOR for s in GRID_SOLIDITY]
    return [(c, p) for c in chords for p in GRID_PITCH_DEG]


def _end_balance(base: VehicleParams, chord: float, executor: Executor):
    """g(theta_0) = mu(4.5) + mu(7) - (0.23 + 0.17): zero where the residuals at the two ends of
    the fitted range are equal and opposite, which is where max |residual| is smallest (mu
    falls with theta_0 at every beta, at nearly the same rate, and the 5-deg residual sits
    between the two)."""
    (b_low, m_low), (b_high, m_high) = MU_TARGETS[0], MU_TARGETS[-1]

    def g(pitch: float) -> float:
        pitch = min(max(float(pitch), PITCH_BOUNDS_DEG[0]), PITCH_BOUNDS_DEG[1])
        low, high = executor.map(_point, [(base, chord, pitch, b_low),
                                          (base, chord, pitch, b_high)])
        if not (low.converged and high.converged):
            raise CalibrationError(f"chord {chord:.4f} m, theta_0 {pitch:.3f} deg: "
                                   f"{low.reason or high.reason}")
        return float(low.steady.mu.mean() + high.steady.mu.mean() - m_low - m_high)
    return g


class CalibrationError(RuntimeError):
    """A frontier search left the region where the vehicle flies."""


def balanced_pitch(base: VehicleParams, chord: float, executor: Executor,
                   guesses=FRONTIER_GUESS_DEG) -> float:
    """The theta_0 of least max |residual| at this chord (scipy secant on _end_balance)."""
    sol = root_scalar(_end_balance(base, chord, executor), x0=guesses[0], x1=guesses[1],
                      method="secant", xtol=PITCH_TOLERANCE_DEG, maxiter=6)
    return min(max(float(sol.root), PITCH_BOUNDS_DEG[0]), PITCH_BOUNDS_DEG[1])


def frontier(base: VehicleParams, executor: Executor, chords=FRONTIER_CHORDS_M,
             log=lambda text: None) -> list[Candidate]:
    """The trade-off frontier: per chord, the best-matching theta_0, fully evaluated."""
    points = []
    for chord in chords:
        try:
            pitch = balanced_pitch(base, chord, executor)
        except CalibrationError as err:
            log(f"  frontier: {err}")
            continue
        log(f"  frontier: chord {chord:.4f} m -> theta_0 {pitch:.3f} deg")
        points.append((chord, round(pitch, 3)))
    return evaluate(base, points, executor)


def choose(candidates: list[Candidate], weight_n: float) -> Candidate | None:
    """The balanced choice: among admissible candidates within the goal (max |residual| <=
    MU_GOAL), the one whose smaller headroom is largest, headrooms being the goal's
    (MU_GOAL - max |residual|) / MU_GOAL and the lift's (min lift margin) / weight. Along the
    frontier one grows as the other shrinks, so this lands between "fits best but barely keeps
    the tether off the ground" and "lifts most but sits on the goal's edge". If no candidate
    meets the goal, the admissible one with the smallest max |residual|."""
    admissible = [c for c in candidates if c.admissible]
    within = [c for c in admissible if c.max_abs_residual <= MU_GOAL]
    if within:
        return max(within, key=lambda c: min((MU_GOAL - c.max_abs_residual) / MU_GOAL,
                                             c.min_lift_margin_n / weight_n))
    return min(admissible, key=lambda c: c.max_abs_residual) if admissible else None


def headrooms(c: Candidate, weight_n: float) -> tuple[float, float]:
    return (MU_GOAL - c.max_abs_residual) / MU_GOAL, c.min_lift_margin_n / weight_n


def verify(base: VehicleParams, chord: float, pitch: float,
           executor: Executor) -> tuple[Candidate, list[Equilibrium]]:
    """The blade at the MU_TARGETS and every VERIFY_BETAS beta (V_w = 10 m/s, l_t = 1000 m)."""
    betas = _betas(VERIFY_BETAS)
    eqs = list(executor.map(_point, [(base, chord, pitch, b) for b in betas]))
    return candidate_from(chord, pitch, eqs), sorted(eqs, key=lambda e: e.beta_deg)
