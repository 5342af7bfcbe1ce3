"""3-vector algebra on tuples for the compiled kernels.

Tuples live in registers; small NumPy arrays would be allocated on the heap at every call, which
costs more than the arithmetic itself in the model's hot path.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True)
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True)
def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@njit(cache=True)
def axpy(a, s, b):
    """a + s * b."""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


@njit(cache=True)
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def rows_times(m, v):
    """M v for M given as a tuple of three rows."""
    return (dot(m[0], v), dot(m[1], v), dot(m[2], v))


@njit(cache=True)
def rows_transpose_times(m, v):
    """M^T v for M given as a tuple of three rows."""
    return (m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2])


@njit(cache=True)
def sym_times(s, v):
    """S v for a symmetric matrix stored as (xx, yy, zz, xy, xz, yz)."""
    return (s[0] * v[0] + s[3] * v[1] + s[4] * v[2],
            s[3] * v[0] + s[1] * v[1] + s[5] * v[2],
            s[4] * v[0] + s[5] * v[1] + s[2] * v[2])
