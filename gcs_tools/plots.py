"""The paper's figures from a run's time series: attitude control (6 panels), rotor states (4);
the winch's (4) when it moved or the tether broke."""

from __future__ import annotations

from pathlib import Path

import numpy as np

ROTORS = ("A", "B", "D", "E")
COLORS = {"A": "tab:blue", "B": "tab:orange", "D": "tab:green", "E": "tab:red"}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


INSET_LEFT, INSET_WIDTH, INSET_HEIGHT = 0.55, 0.42, 0.34  # axes fractions, lower or upper right
INSET_MARGIN = 0.1  # room for the inset's title and a gap to the curves


def _save(plt, fig, path: Path, title: str) -> Path:
    """Every figure's ending: the title, a tight layout, the PNG (110 dpi), the figure freed."""
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _inset_bounds(ax, t, curves) -> list[float]:
    """Where the zoom goes, in axes fractions: the lower or the upper right, whichever band no
    curve crosses over the inset's width; if both are taken, the y-axis is widened so the curves
    sit above the inset."""
    x0, x1 = ax.get_xlim()
    right = t >= x0 + INSET_LEFT * (x1 - x0)
    y0, y1 = ax.get_ylim()
    shown = np.concatenate([v[right] for v, _ in curves]) if right.any() else np.array([y0])
    low, high = (float(np.nanmin(shown)) - y0) / (y1 - y0), (float(np.nanmax(shown)) - y0) / (
        y1 - y0)
    band = INSET_HEIGHT + INSET_MARGIN
    lower = [INSET_LEFT, 0.04, INSET_WIDTH, INSET_HEIGHT]
    if low >= band:
        return lower
    if high <= 1.0 - band:
        return [INSET_LEFT, 1.0 - band, INSET_WIDTH, INSET_HEIGHT]
    every = np.concatenate([v for v, _ in curves])
    lo, hi = float(np.nanmin(every)), float(np.nanmax(every))
    span = max(hi - lo, 1e-9) / (1.0 - band - 0.05)
    ax.set_ylim(hi + 0.05 * span - span, hi + 0.05 * span)
    return lower


def _zoom(ax, t, curves, window):
    """An inset showing the last `window` of the curves, where small differences show, placed
    where it hides none of them."""
    mask = t >= t[-1] - window
    if mask.sum() < 2:
        return
    inset = ax.inset_axes(_inset_bounds(ax, t, curves))
    lo, hi = np.inf, -np.inf
    for values, kwargs in curves:
        inset.plot(t[mask], values[mask], **kwargs)
        lo, hi = min(lo, values[mask].min()), max(hi, values[mask].max())
    pad = 0.1 * (hi - lo) + 1e-6
    inset.set_ylim(lo - pad, hi + pad)
    inset.tick_params(labelsize=7)
    inset.ticklabel_format(axis="y", useOffset=False)
    inset.set_title(f"last {window:g} s", fontsize=7)


def attitude_figure(series, path: Path, title: str = "") -> Path:
    """Paper Fig. RS1: beta with beta_r; xi and chi; u_1..u_4 with a zoom; z_c; y_c; x_c."""
    plt = _pyplot()
    t = series["t_s"]
    fig, axes = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    (a, b), (c, d), (e, f) = axes
    a.plot(t, series["beta_deg"], label=r"$\beta$")
    a.plot(t, series["beta_ref_deg"], "k--", lw=1, label=r"$\beta_r$")
    a.set_ylabel("pitch (deg)")
    a.set_title(r"(a) reference and actual pitch angle")
    a.legend(loc="lower right")
    b.plot(t, series["xi_deg"], label=r"roll $\xi$")
    b.plot(t, series["chi_deg"], label=r"yaw $\chi$")
    b.set_ylabel("angle (deg)")
    b.set_title(r"(b) roll and yaw angles")
    b.legend(loc="upper right")
    curves = [(series[f"u{i + 1}_nm"], {"color": COLORS[r], "label": f"$u_{i + 1}$ ({r})",
                                         "lw": 1}) for i, r in enumerate(ROTORS)]
    for values, kwargs in curves:
        c.plot(t, values, **kwargs)
    c.set_ylim(-1.05, 0.05)
    c.set_ylabel("braking torque (Nm)")
    c.set_title("(c) braking torques (control inputs)")
    c.legend(loc="lower left", ncol=2, fontsize=8)
    _zoom(c, t, [(v, {**k, "label": None}) for v, k in curves], min(20.0, t[-1] / 4))
    d.plot(t, series["z_c_m"])
    d.set_ylabel("$z_c$ (m)")
    d.set_title("(d) altitude")
    e.plot(t, series["y_c_m"])
    e.set_ylabel("$y_c$ (m)")
    e.set_title("(e) lateral position")
    f.plot(t, series["x_c_m"])
    f.set_ylabel("$x_c$ (m)")
    f.set_title("(f) longitudinal position")
    for ax in (e, f):
        ax.set_xlabel("time (s)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    return _save(plt, fig, path, title or "Controller performance")


def rotor_figure(series, path: Path, title: str = "") -> Path:
    """Paper Fig. Rs2: Omega_A, Omega_B; Omega_D, Omega_E; tension and thrusts; mu per rotor."""
    plt = _pyplot()
    t = series["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    (a, b), (c, d) = axes
    for ax, pair, name in ((a, "AB", "longitudinal"), (b, "DE", "lateral")):
        curves = [(series[f"omega_{r}_rad_s"], {"color": COLORS[r], "label": fr"$\Omega_{r}$"})
                  for r in pair]
        for values, kwargs in curves:
            ax.plot(t, values, **kwargs)
        ax.set_ylabel("rotor speed (rad/s)")
        ax.set_title(f"({'a' if pair == 'AB' else 'b'}) {name} rotor speeds")
        ax.legend(loc="upper left")
        _zoom(ax, t, [(v, {**k, "label": None}) for v, k in curves], min(200.0, t[-1] / 4))
    c.plot(t, series["tension_n"], "k", label="tether tension $T_t$")
    for r in ROTORS:
        c.plot(t, series[f"thrust_{r}_n"], color=COLORS[r], lw=1, label=f"thrust {r}")
    c.set_ylabel("force (N)")
    c.set_title("(c) tether tension and rotor thrusts")
    c.legend(loc="center right", fontsize=8)
    for r in ROTORS:
        d.plot(t, series[f"mu_{r}"], color=COLORS[r], lw=1, label=fr"$\mu_{r}$")
    d.set_ylabel(r"tip-speed ratio $\mu$")
    d.set_title("(d) tip-speed ratios")
    d.legend(loc="upper right", fontsize=8)
    for ax in (c, d):
        ax.set_xlabel("time (s)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    return _save(plt, fig, path, title or "Rotor states")


def estimator_figure(truth, estimate, path: Path, title: str = "",
                     settle_s: float = 10.0) -> Path:
    """The flight controller's EKF against the truth: each angle, and the error (deg). The
    error is the estimate's NAME_error column where it has one (the post-run analysis
    interpolates the full-resolution truth), else the estimate minus the truth interpolated
    here."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
    t_e = estimate["t_s"]
    for row, (name, label) in enumerate((("xi_deg", "roll xi"), ("beta_deg", "pitch beta"),
                                         ("chi_deg", "yaw chi"))):
        error = estimate.get(f"{name}_error")
        if error is None:
            error = estimate[name] - np.interp(t_e, truth["t_s"], truth[name])
        ax = axes[row, 0]
        ax.plot(truth["t_s"], truth[name], color="black", lw=1.0, label="truth")
        ax.plot(t_e, estimate[name], color="tab:blue", lw=0.7, alpha=0.8, label="EKF estimate")
        ax.set_ylabel(f"{label} (deg)")
        ax = axes[row, 1]
        ax.plot(t_e, error, color="tab:red", lw=0.6)
        ax.axhline(0.0, color="grey", lw=0.5)
        ax.set_ylabel("estimate - truth (deg)")
        ax.set_title(f"{label}: largest |error| {_largest(error[t_e >= settle_s]):.4f} deg "
                     f"after {settle_s:g} s", fontsize=9)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    return _save(plt, fig, path, title or "estimator vs truth")


def _largest(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if values.size else float("nan")


def winch_moved(series) -> bool:
    """Whether the run used the winch (the line moved) or lost its tether: a figure's worth."""
    length = series.get("winch_length_m")
    if length is None or not np.any(np.isfinite(length)):
        return False
    return bool(np.nanmax(length) - np.nanmin(length) > 1e-6
                or np.any(series["tether_attached"] < 0.5))


def winch_figure(series, path: Path, title: str = "") -> Path:
    """The winch: line length and altitude; line speed; tension at the drum and at the vehicle;
    power made and the energy it adds up to."""
    plt = _pyplot()
    t = series["t_s"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 7), sharex=True)
    (a, b), (c, d) = axes
    a.plot(t, series["winch_length_m"], "k", label=r"line length $l_t$")
    a.plot(t, series["z_c_m"], color="tab:blue", label=r"altitude $z_c$")
    a.set_ylabel("m")
    a.set_title("(a) line length and altitude")
    a.legend(loc="best")
    b.plot(t, series["winch_speed_m_s"], "k")
    b.set_ylabel("line speed (m/s, + paying out)")
    b.set_title("(b) line speed")
    c.plot(t, series["winch_tension_n"], "k", label="at the drum")
    c.plot(t, series["tension_n"], color="tab:red", lw=1, label="at the vehicle")
    c.set_ylabel("tension (N)")
    c.set_title("(c) tether tension")
    c.legend(loc="best")
    d.plot(t, series["winch_power_w"], "k", label="power made (W)")
    d.set_ylabel("power (W)")
    d.set_title("(d) power made (+) and energy")
    energy = d.twinx()
    energy.plot(t, series["winch_energy_j"] / 1e3, color="tab:green", label="energy (kJ)")
    energy.set_ylabel("energy made (kJ)", color="tab:green")
    broke = np.flatnonzero(series["tether_attached"] < 0.5)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        if broke.size:
            ax.axvline(t[broke[0]], color="tab:red", ls="--", lw=1)
    for ax in (c, d):
        ax.set_xlabel("time (s)")
    return _save(plt, fig, path, title or "Winch")
