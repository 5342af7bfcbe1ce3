"""Figures of the model: the vehicle and its tether, and the integrator's step-size study.

    python -m analysis.model_figures docs/figures     # writes vehicle.png and step_size.png

matplotlib is not a dependency of the model; it is imported inside the functions, with the
non-interactive Agg backend (analysis.agg_pyplot).
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

from sitl.model import layout
from sitl.model.kinematics import frame_rotation
from sitl.model.model import Model
from sitl.model.packing import hub_positions
from sitl.model.params import VehicleParams
from sitl.model.states import representative_state
from sitl.model.tether import catenary_profile

from .agg_pyplot import pyplot
from .bench import DEFAULT_DT_S, step_study_rows

FIGSIZE_IN = (12.0, 5.0)
DPI = 120
DEFAULT_STEP_MS = DEFAULT_DT_S * 1000.0

_ROTOR_COLORS = {"A": "tab:blue", "B": "tab:orange", "D": "tab:green", "E": "tab:purple"}
_ERROR_SERIES = (("position_m", "position (m)", "o"),
                 ("attitude_deg", "attitude (deg)", "s"),
                 ("flap_deg", "flap (deg)", "^"),
                 ("rotor_speed_rad_s", "rotor speed (rad/s)", "D"))


# --- geometry -------------------------------------------------------------------------------
def _vehicle_geometry(params: VehicleParams, x: np.ndarray) -> dict:
    """Inertial positions of C, the hubs, the blades (hub to tip) and the frame axes."""
    model = Model(params)
    q = x[:layout.N_Q]
    c = q[:3].copy()
    axes = np.array(frame_rotation(q[layout.XI], q[layout.BETA], q[layout.CHI]))  # rows x2 y2 z2
    a = params.airframe
    hubs_frame = hub_positions(a.hub_spacing_m, a.hub_height_m)
    hubs = c + hubs_frame @ axes
    elements = model.element_positions(q)  # (rotors, blades, elements, 3)
    tip_radius, hinge_radius = params.rotor.tip_radius_m, a.hub_radius_m
    blades = np.empty(elements.shape[:2] + (2, 3))  # hub centre and tip of each blade
    elem_s = model.packed.elem_s
    for i in range(elements.shape[0]):
        for n in range(elements.shape[1]):
            first, last = elements[i, n, 0], elements[i, n, -1]
            span = (last - first) / np.linalg.norm(last - first)
            hinge = first - elem_s[0] * span
            blades[i, n, 0] = hubs[i]
            blades[i, n, 1] = hinge + (tip_radius - hinge_radius) * span
    return {"c": c, "axes": axes, "hubs": hubs, "blades": blades, "elements": elements}


def _arc_arrow(ax, centre, radius, start_deg, sweep_deg, color, lw=1.8):
    """A circular arc about `centre`, an arrow head at its end (sweep > 0: counter-clockwise)."""
    from matplotlib.patches import FancyArrowPatch
    angles = np.radians(np.linspace(start_deg, start_deg + sweep_deg, 40))
    xs = centre[0] + radius * np.cos(angles)
    ys = centre[1] + radius * np.sin(angles)
    ax.plot(xs[:-3], ys[:-3], color=color, lw=lw, solid_capstyle="round", zorder=6)
    ax.add_patch(FancyArrowPatch((xs[-4], ys[-4]), (xs[-1], ys[-1]), arrowstyle="-|>",
                                 mutation_scale=16, color=color, lw=lw, zorder=6))


# --- figure 1: the vehicle ------------------------------------------------------------------
def _top_view(ax, params: VehicleParams, x: np.ndarray, geo: dict) -> None:
    from matplotlib.patches import Circle
    c, axes, hubs, blades = geo["c"], geo["axes"], geo["hubs"], geo["blades"]
    radius = params.rotor.tip_radius_m
    half = params.airframe.hub_spacing_m / 2.0
    rel = lambda p: (p - c)[..., :2]  # noqa: E731  (top view, relative to C)

    for i, name in enumerate(layout.ROTOR_NAMES):
        color = _ROTOR_COLORS[name]
        hub = rel(hubs[i])
        ax.add_patch(Circle(hub, radius, facecolor=color, alpha=0.10, edgecolor=color, lw=1.5,
                            zorder=1))
        # frame arm C -> hub
        ax.plot([0.0, hub[0]], [0.0, hub[1]], color="0.25", lw=3.0, solid_capstyle="round",
                zorder=3)
        # blades, hub centre to tip, and the element mid-points
        for n in range(blades.shape[1]):
            seg = rel(blades[i, n])
            ax.plot(seg[:, 0], seg[:, 1], color=color, lw=2.2, zorder=4)
        el = rel(geo["elements"][i]).reshape(-1, 2)
        ax.plot(el[:, 0], el[:, 1], ".", color=color, ms=2.5, zorder=5)
        ax.plot(*hub, "o", color="k", ms=4, zorder=6)
        # spin direction (sigma = +1: counter-clockwise seen from above) and the rotor's name,
        # in the two quadrants of the disc on its outer side (between the blades at this state)
        ccw = layout.SPIN_SIGN[i] > 0
        outward = math.degrees(math.atan2(hub[1], hub[0]))
        if ccw:
            _arc_arrow(ax, hub, 0.62 * radius, outward - 80.0, 65.0, "crimson")
        else:
            _arc_arrow(ax, hub, 0.62 * radius, outward - 15.0, -65.0, "crimson")
        label_dir = math.radians(outward + 45.0)
        label_at = hub + 0.6 * radius * np.array([math.cos(label_dir), math.sin(label_dir)])
        ax.text(*label_at, name, ha="center", va="bottom", fontsize=14, fontweight="bold",
                color=color, zorder=7)
        ax.text(*label_at, "CCW" if ccw else "CW", ha="center", va="top", fontsize=9,
                color="crimson", zorder=7)

    # body axes x2, y2 at C
    arrow_len = 2.2
    for k, label in ((0, "$x_2$"), (1, "$y_2$")):
        d = axes[k, :2] * arrow_len
        ax.annotate("", xy=d, xytext=(0.0, 0.0),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.6, mutation_scale=14),
                    zorder=8)
        off = axes[k, :2] * 0.25 + axes[1 - k, :2] * 0.6  # beside the arm, not on it
        ax.text(d[0] + off[0], d[1] + off[1], label, fontsize=12, ha="center", va="center",
                zorder=8)
    ax.plot(0.0, 0.0, "o", color="k", ms=6, zorder=9)
    ax.text(-0.35, -0.35, "C", fontsize=12, fontweight="bold", ha="right", va="top", zorder=9)

    lim = half + radius + 1.0
    # wind arrow, top-left corner (between discs A and D)
    wind = params.environment.wind_speed_m_per_s
    wx0, wy = -lim + 0.8, lim - 1.6
    ax.annotate("", xy=(wx0 + 4.2, wy), xytext=(wx0, wy),
                arrowprops=dict(arrowstyle="-|>", color="tab:cyan", lw=2.5, mutation_scale=20))
    ax.text(wx0 + 2.1, wy + 0.45, f"wind $V_w$ = {wind:g} m/s", ha="center", va="bottom",
            fontsize=10, color="teal")
    ax.text(-lim + 0.5, -lim + 0.5, "nose ($-x_2$) upwind", ha="left", va="bottom", fontsize=10,
            style="italic")
    ax.text(lim - 0.4, -lim + 0.4, "red arcs: spin\nseen from above", ha="right", va="bottom",
            fontsize=8.5, color="crimson")

    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m, downwind) relative to C")
    ax.set_ylabel("Y (m) relative to C")
    ax.set_title(f"(a) Top view: four rotors, R = {radius:g} m, "
                 f"l = {params.airframe.hub_spacing_m:g} m")
    ax.grid(True, lw=0.4, alpha=0.5)


def _side_view(ax, params: VehicleParams, x: np.ndarray, geo: dict, box_ratio: float) -> None:
    from matplotlib.patches import ConnectionPatch
    t, env = params.tether, params.environment
    x_c, y_c, z_c = x[layout.X_C], x[layout.Y_C], x[layout.Z_C]
    l_p = math.hypot(x_c, y_c)
    s, z = catenary_profile(l_p, z_c, t.length_m, t.linear_density_kg_per_m * env.gravity_m_per_s2,
                            t.axial_stiffness_n, 200)
    xs = s * (x_c / l_p)  # the plane of the tether is the vertical plane through O and C
    ax.plot(xs, z, color="saddlebrown", lw=2.0, zorder=3)
    ax.plot([0.0, x_c], [0.0, z_c], ":", color="0.45", lw=1.0, zorder=2)

    span = 1.12 * max(x_c, t.length_m)
    x_lo, x_hi = -0.05 * span, 0.95 * span
    z_lo = -0.05 * span
    z_hi = z_lo + box_ratio * (x_hi - x_lo)  # fills the axes box at equal aspect
    ax.axhline(0.0, color="k", lw=1.2, zorder=2)
    ax.fill_between([x_lo, x_hi], z_lo, 0.0, color="0.88", hatch="//", edgecolor="0.65",
                    lw=0.0, zorder=1)
    ax.plot(0.0, 0.0, "^", color="k", ms=9, zorder=5, clip_on=False)
    ax.text(0.015 * span, -0.008 * span, "O (anchor)", ha="left", va="top", fontsize=11,
            fontweight="bold", bbox=dict(facecolor="0.88", edgecolor="none", pad=0.5))
    ax.text(0.5 * (x_lo + x_hi), 0.5 * z_lo, "ground", ha="center", va="center", fontsize=9,
            color="0.3", bbox=dict(facecolor="0.88", edgecolor="none", pad=1.0))
    ax.plot(x_c, z_c, "o", color="crimson", ms=7, zorder=5)
    ax.text(x_c + 0.015 * span, z_c - 0.01 * span, "C", ha="left", va="top", fontsize=12,
            fontweight="bold", color="crimson")
    mid = int(0.6 * len(s))
    ax.text(xs[mid] + 0.02 * span, z[mid] - 0.02 * span,
            f"tether (elastic catenary)\n$l_t$ = {t.length_m:g} m unstretched", ha="left",
            va="top", fontsize=10, color="saddlebrown")
    chord = math.hypot(l_p, z_c)
    ax.text(0.32 * x_c, 0.32 * z_c + 0.012 * span, f"chord O–C = {chord:.0f} m", fontsize=9,
            color="0.35", ha="center", va="bottom", rotation=math.degrees(math.atan2(z_c, x_c)),
            rotation_mode="anchor", transform_rotates_text=True)

    wind = env.wind_speed_m_per_s
    wz = z_hi - 0.09 * span
    ax.annotate("", xy=(x_hi - 0.04 * span, wz), xytext=(x_hi - 0.28 * span, wz),
                arrowprops=dict(arrowstyle="-|>", color="tab:cyan", lw=2.5, mutation_scale=20))
    ax.text(x_hi - 0.16 * span, wz + 0.012 * span, f"wind $V_w$ = {wind:g} m/s", ha="center",
            va="bottom", fontsize=10, color="teal")

    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(z_lo, z_hi)
    ax.set_aspect("equal")
    ax.set_xlabel("X (m, downwind)")
    ax.set_ylabel("Z (m, up)")
    ax.set_title(f"(b) Side view (X–Z): tether and vehicle, C at ({x_c:.0f}, {z_c:.0f}) m")
    ax.grid(True, lw=0.4, alpha=0.5)

    # zoom on the vehicle at C, in the empty sky above the tether
    inset = ax.inset_axes([0.06, 0.44, 0.56, 0.50])
    _side_inset(inset, params, x, geo, s, z, x_c / l_p)
    ax.plot(x_c, z_c, "o", ms=16, mfc="none", mec="0.4", lw=0.8, zorder=5)
    link = ConnectionPatch(xyA=(1.0, 0.8), coordsA=inset.transAxes,
                           xyB=(x_c, z_c), coordsB=ax.transData, arrowstyle="-|>",
                           color="0.4", lw=0.9, ls="--", mutation_scale=10, zorder=4)
    ax.add_artist(link)


def _side_inset(ax, params, x, geo, s, z, cos_heading) -> None:
    c, axes, hubs = geo["c"], geo["axes"], geo["hubs"]
    radius = params.rotor.tip_radius_m
    half = params.airframe.hub_spacing_m / 2.0
    x2 = axes[0][[0, 2]]
    z2 = axes[2][[0, 2]]
    rel = lambda p: (p - c)[..., [0, 2]]  # noqa: E731  (X-Z, relative to C)
    for i in range(len(hubs)):
        hub = rel(hubs[i])
        ax.plot([0.0, hub[0]], [0.0, hub[1]], color="0.25", lw=2.5, zorder=3)
    for i, name in enumerate(layout.ROTOR_NAMES):
        hub = rel(hubs[i])
        disc = np.array([hub - radius * x2, hub + radius * x2])
        lw, alpha = (4.5, 0.85) if name in "AB" else (8.0, 0.35)
        ax.plot(disc[:, 0], disc[:, 1], color=_ROTOR_COLORS[name], lw=lw, alpha=alpha,
                solid_capstyle="butt", zorder=4 if name in "AB" else 2)
        ax.plot(*hub, "o", color="k", ms=3, zorder=5)
    for i, name in ((0, "A (upwind)"), (1, "B")):
        hub = rel(hubs[i])
        ax.text(hub[0], hub[1] + 0.7, name, ha="center", va="bottom", fontsize=10,
                fontweight="bold", color=_ROTOR_COLORS[name[0]])
    d_hub = rel(hubs[2])
    ax.text(d_hub[0] - 1.6, d_hub[1] + 0.7, "D, E", ha="center", va="bottom", fontsize=10,
            fontweight="bold", color=_ROTOR_COLORS["D"])

    # tether arriving at C: the catenary's last points
    tx = (s - s[-1]) * cos_heading
    tz = z - z[-1]
    keep = np.hypot(tx, tz) < 15.0
    ax.plot(tx[keep], tz[keep], color="saddlebrown", lw=2.0, zorder=3)
    k = np.argmin(np.abs(tz + 3.0))
    ax.text(tx[k] - 0.9, tz[k], "tether\nto O", fontsize=8.5, color="saddlebrown", ha="right",
            va="center")

    # body axes; beta between the horizontal and x2 (nose -x2 up by beta)
    for vec, label, off in ((x2, "$x_2$", (0.15, 0.7)), (z2, "$z_2$", (0.6, 0.0))):
        ax.annotate("", xy=2.2 * vec, xytext=(0.0, 0.0),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1.3, mutation_scale=12),
                    zorder=6)
        ax.text(2.2 * vec[0] + off[0], 2.2 * vec[1] + off[1], label, fontsize=10, ha="center",
                va="center", zorder=6,
                bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=0.5))
    ax.plot(0.0, 0.0, "o", color="crimson", ms=5, zorder=7)
    ax.text(0.35, -0.45, "C", color="crimson", fontsize=10, fontweight="bold", ha="left",
            va="top")
    beta = x[layout.BETA]
    r_ref = half + radius + 2.6
    ax.plot([0.0, r_ref], [0.0, 0.0], "--", color="0.4", lw=0.9, zorder=2)
    ax.plot([0.0, r_ref * x2[0]], [0.0, r_ref * x2[1]], "--", color="0.4", lw=0.9, zorder=2)
    r_arc = half + radius + 1.8
    ang = np.linspace(-beta, 0.0, 30)
    ax.plot(r_arc * np.cos(ang), r_arc * np.sin(ang), color="crimson", lw=1.8, zorder=6)
    ax.text(r_arc - 0.3, -1.0, f"$\\beta$ = {math.degrees(beta):g}°", fontsize=10,
            color="crimson", ha="left", va="top")
    ax.text(-half - radius - 0.2, 3.3, "nose ($-x_2$) up by β, discs tilted back",
            fontsize=8.5, color="0.3", ha="left", va="top")

    lim_x = half + radius + 3.2
    ax.set_xlim(-half - radius - 0.6, lim_x)
    ax.set_ylim(-4.6, 3.6)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=8, pad=1)
    ax.set_xlabel("X − x_c (m)", fontsize=8.5, labelpad=0)
    ax.set_ylabel("Z − z_c (m)", fontsize=8.5, labelpad=0)
    ax.set_title("zoom on C: frame and rotor discs, edge-on", fontsize=9.5, pad=3)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.set_facecolor("white")


def draw_vehicle(path, params: VehicleParams | None = None) -> None:
    """Top view of the vehicle and side view of the tethered system at the representative state."""
    plt = pyplot()
    params = params or VehicleParams()
    x = representative_state(params)
    geo = _vehicle_geometry(params, x)
    width_ratios = (1.0, 1.6)
    fig, (ax_top, ax_side) = plt.subplots(1, 2, figsize=FIGSIZE_IN,
                                          gridspec_kw={"width_ratios": width_ratios})
    fig.subplots_adjust(left=0.055, right=0.99, bottom=0.10, top=0.86, wspace=0.14)
    _top_view(ax_top, params, x, geo)
    pos = ax_side.get_position()
    box_ratio = (pos.height * FIGSIZE_IN[1]) / (pos.width * FIGSIZE_IN[0])
    _side_view(ax_side, params, x, geo, box_ratio)
    fig.suptitle("Tethered quad-rotor autogyro at the representative state "
                 f"(β = {math.degrees(x[layout.BETA]):g}°, rotors at "
                 f"{abs(x[layout.PSI_DOT[0]]):g} rad/s, coning "
                 f"{math.degrees(x[layout.THETA[0, 0]]):g}°)", fontsize=12)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# --- figure 2: the step-size study ----------------------------------------------------------
def draw_step_study(path, rows, t_end_s: float = 10.0) -> None:
    """Log-log RK4 error vs step, one line per error measure, slope-4 guide, default step marked."""
    plt = pyplot()
    rows = sorted(rows, key=lambda r: r["dt_ms"])
    dt = np.array([r["dt_ms"] for r in rows], dtype=float)
    fig, ax = plt.subplots(figsize=(11.0, 5.0))
    finite_all = []
    for key, label, marker in _ERROR_SERIES:
        err = np.array([r[key] for r in rows], dtype=float)
        ok = np.isfinite(err) & (err > 0)
        finite_all.append(err[ok])
        ax.loglog(dt[ok], err[ok], marker=marker, lw=1.8, ms=6, label=label)
    values = np.concatenate(finite_all) if finite_all else np.array([])
    # slope-4 guide through the geometric middle of the data at the smallest step
    if values.size and dt.size >= 2:
        guide_dt = np.array([dt.min(), dt.max()])
        anchor = math.exp(np.mean(np.log(values))) if values.size else 1.0
        mid_dt = math.exp(np.mean(np.log(guide_dt)))
        guide = anchor * (guide_dt / mid_dt) ** 4
        ax.loglog(guide_dt, guide, "--", color="0.35", lw=1.3, label="slope 4 (RK4 order)")
    ax.axvline(DEFAULT_STEP_MS, color="crimson", ls=":", lw=1.6)
    ax.text(DEFAULT_STEP_MS * 1.06, 0.04, f"default step {DEFAULT_STEP_MS:g} ms",
            transform=ax.get_xaxis_transform(), color="crimson", fontsize=10, rotation=90,
            ha="left", va="bottom")
    diverged = [r["dt_ms"] for r in rows
                if not all(np.isfinite(r[key]) for key, _, _ in _ERROR_SERIES)]
    if diverged:
        ax.text(0.98, 0.03, "diverged at dt = " + ", ".join(f"{d:g}" for d in diverged) + " ms",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=9, color="0.3")
    if values.size:
        ax.set_ylim(values.min() / 10.0, values.max() * 10.0)
    ax.set_xlim(dt.min() / 1.4, dt.max() * 1.4)
    ax.set_xticks(dt)
    ax.set_xticklabels([f"{d:g}" for d in dt])
    ax.set_xlabel("RK4 step dt (ms)")
    ax.set_ylabel(f"|RK4 − reference| after {t_end_s:g} s (unit per legend)")
    ax.set_title("Step-size study: fixed-step RK4 vs solve_ivp DOP853 (rtol = atol = 1e-11)")
    ax.grid(True, which="major", lw=0.5, alpha=0.6)
    ax.grid(True, which="minor", lw=0.3, alpha=0.3)
    ax.legend(loc="upper left", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def main(out_dir) -> int:
    os.makedirs(out_dir, exist_ok=True)
    draw_vehicle(os.path.join(out_dir, "vehicle.png"))
    draw_step_study(os.path.join(out_dir, "step_size.png"), step_study_rows())
    print(f"wrote {os.path.join(out_dir, 'vehicle.png')} and "
          f"{os.path.join(out_dir, 'step_size.png')}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: python -m analysis.model_figures OUT_DIR")
    sys.exit(main(sys.argv[1]))
