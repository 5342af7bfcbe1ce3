"""Shared fixtures: models are built once per session (the kernels compile once, then cache)."""

import numpy as np
import pytest

from sitl.model.model import Model
from sitl.model.params import VehicleParams


@pytest.fixture(scope="session")
def params():
    return VehicleParams()


@pytest.fixture(scope="session")
def model(params):
    return Model(params)


@pytest.fixture(scope="session")
def free_model(params):
    """Mechanics alone: no aerodynamics, no tether (brakes still act)."""
    return Model(params, aero=False, tether=False)


@pytest.fixture()
def rng():
    return np.random.default_rng(20261214)
