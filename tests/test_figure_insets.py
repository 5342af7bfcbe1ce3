"""The figures' "last N s" zooms hide no curve: an inset goes to the lower or the upper right,
whichever band no curve crosses there, or the y-axis is widened to make room below them."""

from __future__ import annotations

import numpy as np
import pytest

from gcs_tools.plots import _inset_bounds, _pyplot


def _covered(ax, t, values, bounds) -> bool:
    """Whether any point of the curve falls inside the inset (axes fractions)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    fx, fy = (t - x0) / (x1 - x0), (values - y0) / (y1 - y0)
    left, bottom, width, height = bounds
    return bool(np.any((fx >= left) & (fx <= left + width) & (fy >= bottom)
                       & (fy <= bottom + height)))


@pytest.mark.parametrize("shape", ["low", "high", "everywhere", "fixed_limits"])
def test_the_inset_covers_no_curve(shape):
    plt = _pyplot()
    t = np.linspace(0.0, 120.0, 1201)
    curves = {"low": [-0.9 + 0.05 * np.sin(t)], "high": [0.9 + 0.05 * np.sin(t)],
              "everywhere": [np.sin(t / 5.0), np.cos(t / 7.0)],
              "fixed_limits": [-0.4 + 0.25 * np.sin(t / 9.0), -0.2 + 0.0 * t]}[shape]
    fig, ax = plt.subplots()
    for values in curves:
        ax.plot(t, values)
    if shape == "fixed_limits":
        ax.set_ylim(-1.05, 0.05)  # as the braking-torque panel
    elif shape in ("low", "high"):
        ax.set_ylim(-1.0, 1.0)
    bounds = _inset_bounds(ax, t, [(v, {}) for v in curves])
    assert not any(_covered(ax, t, v, bounds) for v in curves)
    assert bounds[1] > 0.5 if shape == "low" else bounds[1] < 0.1
    plt.close(fig)
