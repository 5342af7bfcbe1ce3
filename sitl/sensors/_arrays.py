"""Read-only float vectors, so frozen readings and states cannot be changed through an array,
and the contiguous float64 arrays the compiled sensor kernels take."""

from __future__ import annotations

import numpy as np


def frozen_vector(v) -> np.ndarray:
    """`v` as a float64 array with writes disabled: a copy, unless `v` is already one that
    nothing can write (read-only, and so is the array that owns its memory). The sensor kernels
    freeze their one output array and hand out views of it, so a sample copies nothing."""
    if isinstance(v, np.ndarray) and v.dtype == np.float64 and not v.flags.writeable and (
            v.base is None or not getattr(v.base, "flags", v.flags).writeable):
        return v
    out = np.array(v, dtype=float)
    out.flags.writeable = False
    return out


def frozen(out: np.ndarray) -> np.ndarray:
    """A kernel's fresh output array, made read-only in place (its views then need no copy)."""
    out.flags.writeable = False
    return out


def f64(a) -> np.ndarray:
    """`a` as a contiguous float64 array (no copy when it already is one): a kernel's input."""
    return np.ascontiguousarray(a, dtype=np.float64)
