"""Read-only float vectors, so frozen readings and states cannot be changed through an array."""

from __future__ import annotations

import numpy as np


def frozen_vector(v) -> np.ndarray:
    """A float64 copy of `v` with writes disabled."""
    out = np.array(v, dtype=float)
    out.flags.writeable = False
    return out
