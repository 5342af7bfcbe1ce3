"""The fidelity study (docs/fidelity.md): each aerodynamic hypothesis as a parameter change,
its effect on mu at the paper's three pitches and on the pitch of the altitude maximum.

    PYTHONPATH=. python -m analysis.fidelity --out runs/fidelity [--only NAME ...]
        [--recalibrate CHORD_M ...]

One equilibrium per pitch of BETA_GRID_DEG at the paper's operating point (V_w = 10 m/s,
l_t = 1000 m), one hypothesis after another; results appended to DIR/fidelity.csv as they come.
The decision rule (docs/model.md section 12, issue 17): a hypothesis qualifies if the altitude
maximum is within 0.5 deg of 7 deg, mu within +-0.01 of the paper's at 4.5, 5 and 7 deg, and
the vehicle flies at every grid pitch from 4.5 to 9 deg with the tether clear of the ground.
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from sitl.model.equilibrium import solve_equilibrium
from sitl.model.params import VehicleParams

from . import calibration
from .paper import (
    ADMISSIBLE_BETA_RANGE_DEG,
    ALTITUDE_PEAK_BETA_DEG,
    MU_GOAL,
    MU_TARGETS,
    REFERENCE_TETHER_M,
    REFERENCE_WIND_M_S,
)

BETA_GRID_DEG = (4.5, 5.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5)
PEAK_TOLERANCE_DEG = 0.5


def _with(params: VehicleParams, section: str, **changes) -> VehicleParams:
    return replace(params, **{section: replace(getattr(params, section), **changes)})


def hypotheses(base: VehicleParams) -> dict[str, VehicleParams]:
    """name -> parameters: one change each from the calibrated default."""
    return {
        "baseline": base,
        "tip loss B = 0.978 (Prandtl)": _with(base, "rotor", tip_loss_factor=0.978),
        "root cut-out 15 % R": _with(base, "rotor", root_cutout_fraction=0.15),
        "frame and hub drag 0.5 m^2": _with(base, "airframe", parasite_drag_area_m2=0.5),
        "lift slope 2 pi": _with(base, "airfoil", lift_slope_per_rad=2.0 * math.pi),
        "profile drag c0 x 1.5": _with(base, "airfoil", drag_c0=1.5 * base.airfoil.drag_c0),
        "stall at 10 deg": _with(base, "airfoil", stall_angle_deg=10.0),
        "Drees linear inflow": _with(base, "rotor", inflow_model="drees"),
        "profile drag c0 x 0.8": _with(base, "airfoil", drag_c0=0.8 * base.airfoil.drag_c0),
        "profile drag c0 x 0.67": _with(base, "airfoil", drag_c0=0.67 * base.airfoil.drag_c0),
        "lift slope 2 pi + c0 x 0.8": _with(base, "airfoil", lift_slope_per_rad=2.0 * math.pi,
                                            drag_c0=0.8 * base.airfoil.drag_c0),
    }


def recalibrated(params: VehicleParams, chords_m, executor) -> VehicleParams | None:
    """The hypothesis with chord and pitch fitted again to the paper's mu (analysis.calibration:
    per chord the pitch of least max |residual|, then the admissible blade that fits best), or
    None if no blade of those chords flies."""
    candidates = [c for c in calibration.frontier(params, executor, chords=tuple(chords_m),
                                                  log=lambda text: print(text, flush=True))
                  if c.admissible]
    if not candidates:
        return None
    best = min(candidates, key=lambda c: c.max_abs_residual)
    print(f"  recalibrated: chord {best.chord_m} m, theta_0 {best.pitch_deg} deg, max |mu "
          f"residual| {best.max_abs_residual:.4f}", flush=True)
    return calibration.candidate_params(params, best.chord_m, best.pitch_deg)


def _peak(betas, heights) -> float:
    """The pitch of the largest z_c: the vertex of the parabola through the best grid point and
    its neighbours (the grid point itself at an end of the grid)."""
    k = int(np.nanargmax(heights))
    if k == 0 or k == len(betas) - 1 or not np.all(np.isfinite(heights[k - 1:k + 2])):
        return float(betas[k])
    b, z = np.asarray(betas[k - 1:k + 2]), np.asarray(heights[k - 1:k + 2])
    a2, a1, _ = np.polyfit(b, z, 2)
    return float(-a1 / (2.0 * a2)) if a2 < 0 else float(betas[k])


def measure(params: VehicleParams, betas=BETA_GRID_DEG) -> dict:
    """mu (hub-plane and free-stream definitions) at the paper's pitches, the peak, and the
    admissibility, from one equilibrium per grid pitch."""
    params = _with(_with(params, "environment", wind_speed_m_per_s=REFERENCE_WIND_M_S),
                   "tether", length_m=REFERENCE_TETHER_M)
    tip = params.rotor.tip_radius_m
    rows = {}
    for beta in betas:
        eq = solve_equilibrium(params, beta)
        s = eq.steady
        rows[beta] = (s.z_ce_m, float(np.mean(s.mu)),
                      REFERENCE_WIND_M_S / (float(np.mean(s.omega_rad_s)) * tip),
                      s.lift_margin_n) if eq.converged else None
    heights = np.array([rows[b][0] if rows[b] else np.nan for b in betas])
    low, high = ADMISSIBLE_BETA_RANGE_DEG
    flies = all(rows[b] is not None and rows[b][3] >= 0.0 for b in betas if low <= b <= high)
    result = {"beta_peak_deg": _peak(betas, heights), "admissible": flies,
              "z_peak_m": float(np.nanmax(heights))}
    for beta, _ in MU_TARGETS:
        row = rows.get(beta)
        result[f"mu_{beta:g}"] = row[1] if row else math.nan
        result[f"mu_free_{beta:g}"] = row[2] if row else math.nan
    return result


def qualifies(result: dict, mu_key: str = "mu") -> bool:
    mu_ok = all(abs(result[f"{mu_key}_{beta:g}"] - mu) <= MU_GOAL for beta, mu in MU_TARGETS)
    peak_ok = abs(result["beta_peak_deg"] - ALTITUDE_PEAK_BETA_DEG) <= PEAK_TOLERANCE_DEG
    return mu_ok and peak_ok and result["admissible"]


COLUMNS = ("hypothesis", "mu_4.5", "mu_5", "mu_7", "mu_free_4.5", "mu_free_5", "mu_free_7",
           "beta_peak_deg", "z_peak_m", "admissible", "qualifies", "qualifies_free_mu",
           "wall_s")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.fidelity")
    parser.add_argument("--out", required=True, metavar="DIR")
    parser.add_argument("--only", nargs="*", metavar="NAME", help="hypotheses to run")
    parser.add_argument("--beta", type=float, nargs="*", default=BETA_GRID_DEG, metavar="DEG",
                        help="pitch grid (must contain 4.5, 5 and 7)")
    parser.add_argument("--recalibrate", type=float, nargs="+", metavar="CHORD_M",
                        help="fit chord and pitch again under each hypothesis (over these "
                             "chords, m) before measuring it; a row named '... recalibrated'")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    table = out / "fidelity.csv"
    if not table.exists():
        table.write_text(",".join(COLUMNS) + "\n")
    for name, params in hypotheses(VehicleParams()).items():
        if args.only and name not in args.only:
            continue
        start = time.monotonic()
        if args.recalibrate:
            with ProcessPoolExecutor(1) as executor:
                params = recalibrated(params, args.recalibrate, executor)
            name += " recalibrated"
            if params is None:
                print(f"{name}: no blade of chords {args.recalibrate} m flies", flush=True)
                continue
        r = measure(params, tuple(args.beta))
        r.update(hypothesis=name, qualifies=qualifies(r), qualifies_free_mu=qualifies(r, "mu_free"),
                 wall_s=round(time.monotonic() - start))
        with table.open("a") as f:
            f.write(",".join(str(r[c]) for c in COLUMNS) + "\n")
        print(name, {k: r[k] for k in COLUMNS[1:]}, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
