"""Open-loop runs of the model: the compiled RK4 path and an independent solve_ivp reference.

Both integrate the same pure f(t, x, u, wind); agreement between them is a test of the
compiled integrator, and the reference at tight tolerances is what the step-size study uses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .model import Model


@dataclass(frozen=True)
class Trajectory:
    """Sampled run: times (n,), states (n, 52), outputs (n, N_OUT) named by Model.output_names."""

    t: np.ndarray
    x: np.ndarray
    outputs: np.ndarray


def simulate(model: Model, x0, t_end: float, dt: float, u=None, wind=None,
             sample_every: int = 1) -> Trajectory:
    """Compiled RK4 from t = 0 to t_end with constant brake torques u (Nm) and wind (m/s).

    Samples every `sample_every` steps (the initial state included); raises DivergenceError.
    """
    u = np.zeros(len(model.packed.hub_pos)) if u is None else np.asarray(u, dtype=float)
    wind = model.default_wind if wind is None else np.asarray(wind, dtype=float)
    n_steps = int(round(t_end / dt))
    if n_steps < 1 or abs(n_steps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ValueError(f"t_end = {t_end} s must be a positive multiple of dt = {dt} s")
    x = np.asarray(x0, dtype=float)
    times, states, outs = [0.0], [x], [model.evaluate(x, u, wind)[1]]
    t = 0.0
    while len(times) - 1 < n_steps // sample_every:
        step = model.advance(x, t, dt, sample_every, u, wind)
        x, t = step.x, step.t
        times.append(t)
        states.append(x)
        outs.append(step.outputs)
    return Trajectory(np.array(times), np.array(states), np.array(outs))


def reference_solution(model: Model, x0, t_end: float, u=None, wind=None, *,
                       t_eval=None, rtol: float = 1e-10, atol: float = 1e-10,
                       method: str = "DOP853") -> Trajectory:
    """The same f under scipy's adaptive solve_ivp, as an independent reference."""
    u = np.zeros(len(model.packed.hub_pos)) if u is None else np.asarray(u, dtype=float)
    wind = model.default_wind if wind is None else np.asarray(wind, dtype=float)
    sol = solve_ivp(model.derivative, (0.0, t_end), np.asarray(x0, dtype=float), method=method,
                    args=(u, wind), t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    states = sol.y.T
    outs = np.array([model.evaluate(x, u, wind)[1] for x in states])
    return Trajectory(sol.t, states, outs)
