"""matplotlib's pyplot on the non-interactive Agg backend, imported on first use (matplotlib is
not a dependency of the model)."""

from __future__ import annotations


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
