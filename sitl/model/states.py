"""Hand-made states for tests, benchmarks and open-loop experiments (not a trim).

`representative_state` puts the vehicle where a flying one would be (downwind on its tether,
pitched nose up, rotors turning their own ways at a typical autorotation speed, blades coned),
without solving for equilibrium: the trim routine does that.
"""

from __future__ import annotations

import math

import numpy as np

from . import layout
from .params import VehicleParams


def representative_state(params: VehicleParams | None = None, *, beta_deg: float = 5.0,
                         rotor_speed_rad_s: float = 13.0, coning_deg: float = 4.0,
                         elevation_deg: float = 25.0, reach: float = 0.97) -> np.ndarray:
    """A 52-state at rest except for the rotors; C at `reach` x tether length, `elevation_deg`."""
    params = params or VehicleParams()
    distance = reach * params.tether.length_m
    x = np.zeros(layout.N_X)
    x[layout.X_C] = distance * math.cos(math.radians(elevation_deg))
    x[layout.Z_C] = distance * math.sin(math.radians(elevation_deg))
    x[layout.BETA] = math.radians(beta_deg)
    x[layout.THETA.ravel()] = math.radians(coning_deg)
    x[layout.PSI_DOT] = layout.SPIN_SIGN * rotor_speed_rad_s
    return x


def random_states(rng: np.random.Generator, n: int, *, angle_rad: float = 0.3,
                  rate_rad_s: float = 0.5, rotor_speed_rad_s: float = 13.0) -> np.ndarray:
    """n random 52-states around a spinning vehicle at 100 m, for property tests."""
    x = np.zeros((n, layout.N_X))
    x[:, : layout.N_Q] = rng.uniform(-angle_rad, angle_rad, (n, layout.N_Q))
    x[:, layout.POSITION] = rng.uniform(-50.0, 50.0, (n, 3)) + np.array([0.0, 0.0, 100.0])
    x[:, layout.PSI] = rng.uniform(-math.pi, math.pi, (n, layout.N_ROTORS))
    x[:, layout.N_Q:] = rng.uniform(-rate_rad_s, rate_rad_s, (n, layout.N_Q))
    x[:, layout.PSI_DOT] = layout.SPIN_SIGN * rotor_speed_rad_s * rng.uniform(
        0.8, 1.2, (n, layout.N_ROTORS))
    return x
