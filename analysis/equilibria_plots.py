"""The paper's equilibrium figures: tether profiles at several beta (Fig. eqbvis) and the two
4-panel maps over beta, for varying V_w and for varying l_t (Figs. beta_muTxz_vwvary/ltvary).

Fig. eqbvis in the paper overlays the authors' earlier 2D hybrid model; that model is not
available here, so the profile figure shows this model only (docs/equilibria.md)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sitl.model.equilibrium import Equilibrium

from .agg_pyplot import pyplot

PANELS = (("z_ce_m", "z_ce [m]", "(a) altitude"),
          ("x_ce_m", "x_ce [m]", "(b) horizontal drift"),
          ("tension_n", "T_t [N]", "(c) tether tension"),
          ("mu_mean", "mu [-]", "(d) tip-speed ratio"))
FRAME_SCALE = 8.0  # the frame is drawn this many times its size, as in the paper's figure


def _curve(rows: list[dict], key: str, where: dict):
    pts = sorted((r["beta_deg"], r[key]) for r in rows
                 if all(r[k] == v for k, v in where.items()) and r[key] is not None)
    return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])


def map_figure(rows: list[dict], vary: str, values, fixed: dict, path: Path, title: str) -> Path:
    """2 x 2 panels over beta, one line per value of `vary` ("wind_m_s" or "tether_m")."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5), sharex=True)
    unit = "m/s" if vary == "wind_m_s" else "m"
    label = "V_w" if vary == "wind_m_s" else "l_t"
    for ax, (key, ylabel, panel) in zip(axes.ravel(), PANELS):
        for value in values:
            beta, y = _curve(rows, key, {vary: value, **fixed})
            if beta.size:
                line, = ax.plot(beta, y, marker=".", label=f"{label} = {value:g} {unit}")
                down, y_down = _curve(rows, key, {vary: value, **fixed,
                                                  "tether_regime": "touchdown"})
                ax.plot(down, y_down, ls="none", marker="o", mfc="white",
                        color=line.get_color())
        ax.set_ylabel(ylabel)
        ax.set_title(panel, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("beta [deg]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title + " (open markers: tether partly on the ground)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def profile_figure(points: list[Equilibrium], betas, params, path: Path, title: str) -> Path:
    """Tether profiles (anchor to C) at the given betas, the frame drawn pitched at beta."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    half = FRAME_SCALE * params.airframe.hub_spacing_m / 2.0
    chosen = [e for e in points if e.converged and any(abs(e.beta_deg - b) < 1e-9 for b in betas)]
    for e in sorted(chosen, key=lambda e: e.beta_deg):
        s = e.steady
        line, = ax.plot(s.profile_horizontal_m, s.profile_z_m,
                        label=f"beta = {e.beta_deg:g} deg (mu {s.mu.mean():.3f})")
        b = math.radians(e.beta_deg)
        # frame axis x2 in the X-Z plane: nose (-x2) up for beta > 0
        dx, dz = half * math.cos(b), -half * math.sin(b)
        ax.plot([s.x_ce_m - dx, s.x_ce_m + dx], [s.z_ce_m - dz, s.z_ce_m + dz],
                color=line.get_color(), lw=3)
    ax.set_xlabel("X (downwind) [m]")
    ax.set_ylabel("Z [m]")
    ax.set_aspect("equal")
    ax.set_xlim(left=0.0)
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title + f"\n(this model only; frame drawn x{FRAME_SCALE:g})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
