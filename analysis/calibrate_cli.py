"""`autogyro calibrate`: fit blade chord and collective pitch to the paper's tip-speed ratios.

Writes into DIR: candidates.csv (every point evaluated, stage by stage), tradeoff.png (max |mu
residual| against lift margin, the frontier highlighted) and calibration.json (the choice, its
residuals, its verification over beta 4.5-9 deg). The defaults in sitl/model/params.py are
set by hand from calibration.json, with the command and the date in their provenance.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import date
from pathlib import Path

from sitl.model.params import VehicleParams
from sitl.model.trim import total_weight

from . import calibration as cal
from .equilibria_cli import SweepInputError, parse_values
from .paper import ADMISSIBLE_BETA_RANGE_DEG, MU_GOAL, MU_TARGETS

_ADMISSIBLE = "{:g}-{:g} deg".format(*ADMISSIBLE_BETA_RANGE_DEG)  # "4.5-9 deg"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", metavar="DIR", default="runs/calibration",
                        help="output directory (default: runs/calibration)")
    parser.add_argument("--workers", type=int, default=2, metavar="N",
                        help="worker processes (default: 2)")
    parser.add_argument("--grid-from", metavar="CSV",
                        help="reuse the coarse grid of an earlier run's candidates.csv")
    default = ",".join(f"{c:g}" for c in cal.FRONTIER_CHORDS_M)
    parser.add_argument("--chords", type=_chords, default=cal.FRONTIER_CHORDS_M,
                        metavar="VALUES",
                        help=f"the frontier's chords, m: START:STOP:STEP or a comma list "
                             f"(default {default}); one chord with --grid-from re-checks its "
                             f"pitch and the verification in about a minute")


def _chords(text: str) -> tuple:
    low, high = cal.chord_bounds_m(VehicleParams())
    try:
        return parse_values("--chords", text, (low, high, "m (solidity 0.02-0.10)"))
    except SweepInputError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _log(text: str) -> None:
    sys.stderr.write(text + "\n")
    sys.stderr.flush()


def _row(stage: str, c: cal.Candidate, base: VehicleParams) -> dict:
    row = {"stage": stage, "chord_m": f"{c.chord_m:.5f}",
           "solidity": f"{cal.solidity(base, c.chord_m):.4f}",
           "pitch_deg": f"{c.pitch_deg:.4f}"}
    for (beta, _), mu, res in zip(MU_TARGETS, c.mu, c.residuals):
        row[f"mu_{beta:g}deg"] = f"{mu:.5f}"
        row[f"residual_{beta:g}deg"] = f"{res:+.5f}"
    row["max_abs_residual"] = f"{c.max_abs_residual:.5f}"
    row["min_lift_margin_n"] = f"{c.min_lift_margin_n:.1f}"
    goal_room, lift_room = cal.headrooms(c, total_weight(base))
    row["goal_headroom"] = f"{goal_room:.3f}"
    row["lift_headroom"] = f"{lift_room:.3f}"
    row["admissible"] = "yes" if c.admissible else "no"
    row["failure"] = c.failure[:200]
    return row


def _tradeoff_figure(staged, path: Path) -> None:
    from .agg_pyplot import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = {"grid": dict(marker=".", color="0.6", ls="none"),
              "frontier": dict(marker="o", color="tab:blue", ls="-"),
              "chosen": dict(marker="*", color="tab:red", ls="none", ms=14)}
    for stage, cands in staged.items():
        pts = sorted((c for c in cands if c.max_abs_residual < 0.2 and not c.failure),
                     key=lambda c: c.chord_m)
        if pts:
            ax.plot([c.min_lift_margin_n for c in pts], [c.max_abs_residual for c in pts],
                    label=stage, **styles[stage])
    for c in staged.get("frontier", []):
        if c.max_abs_residual < 0.2 and not c.failure:
            ax.annotate(f"c={c.chord_m:.3f}", (c.min_lift_margin_n, c.max_abs_residual),
                        fontsize=7, textcoords="offset points", xytext=(4, 4))
    ax.axvline(0.0, color="k", lw=0.8)
    ax.axhline(MU_GOAL, color="tab:green", lw=0.8, ls="--", label=f"goal {MU_GOAL:g}")
    ax.set_xlabel(f"lift margin min(V - w l_t) over beta {_ADMISSIBLE} [N]  (>= 0: admissible)")
    ax.set_ylabel("max |mu - paper| at " + ", ".join(f"{b:g}" for b, _ in MU_TARGETS) + " deg")
    ax.set_ylim(0.0, 0.05)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _read_grid(path: Path, base: VehicleParams) -> list[cal.Candidate]:
    """The grid stage of an earlier run's candidates.csv (skips ~8 minutes)."""
    out = []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            if row["stage"] != "grid":
                continue
            mu = tuple(float(row[f"mu_{b:g}deg"]) for b, _ in MU_TARGETS)
            margin = float(row["min_lift_margin_n"])
            betas = cal._betas(ADMISSIBLE_BETA_RANGE_DEG)
            out.append(cal.Candidate(float(row["chord_m"]), float(row["pitch_deg"]), mu,
                                     (margin,) * len(betas), betas, row["failure"]))
    return out


def _rounded(chord: float, pitch: float) -> tuple[float, float]:
    return (round(round(chord / cal.ROUND_CHORD_M) * cal.ROUND_CHORD_M, 6),
            round(round(pitch / cal.ROUND_PITCH_DEG) * cal.ROUND_PITCH_DEG, 6))


def main(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = VehicleParams()
    start = time.perf_counter()
    staged = {}
    with ProcessPoolExecutor(max_workers=max(1, args.workers)) as pool:
        if args.grid_from:
            _log(f"calibrate: coarse grid read from {args.grid_from}")
            staged["grid"] = _read_grid(Path(args.grid_from), base)
        else:
            _log("calibrate: coarse grid")
            staged["grid"] = cal.evaluate(base, cal.grid_points(base), pool)
        _log(f"calibrate: frontier ({time.perf_counter() - start:.0f} s)")
        staged["frontier"] = cal.frontier(base, pool, args.chords, log=_log)
        best = cal.choose(staged["frontier"], total_weight(base))
        if best is None:
            _log("calibrate: no admissible candidate on the frontier")
            return 1
        chord, pitch = _rounded(best.chord_m, best.pitch_deg)
        _log(f"calibrate: verify c = {chord} m, theta_0 = {pitch} deg "
             f"({time.perf_counter() - start:.0f} s)")
        chosen, checks = cal.verify(base, chord, pitch, pool)
    staged["chosen"] = [chosen]
    wall = time.perf_counter() - start
    rows = [_row(stage, c, base) for stage, cands in staged.items() for c in cands]
    with open(out / "candidates.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _tradeoff_figure(staged, out / "tradeoff.png")
    verified = chosen.admissible
    result = {
        "command": "autogyro calibrate " + " ".join(sys.argv[2:]),
        "date": date.today().isoformat(), "wall_time_s": round(wall, 1),
        "chord_m": chord, "solidity": cal.solidity(base, chord),
        "collective_pitch_deg": pitch,
        "targets": [{"beta_deg": b, "paper_mu": m, "model_mu": mu, "residual": r}
                    for (b, m), mu, r in zip(MU_TARGETS, chosen.mu, chosen.residuals)],
        "max_abs_residual": chosen.max_abs_residual,
        "verified_admissible_4p5_to_9deg": verified,
        "verification": [{"beta_deg": e.beta_deg, "status": e.status, "reason": e.reason,
                          "lift_margin_n": e.steady.lift_margin_n if e.converged else None,
                          "z_ce_m": e.steady.z_ce_m if e.converged else None,
                          "mu": float(e.steady.mu.mean()) if e.converged else None}
                         for e in checks],
    }
    (out / "calibration.json").write_text(json.dumps(result, indent=2) + "\n")
    print(f"chord {chord:.3f} m (solidity {result['solidity']:.4f}), theta_0 {pitch:.2f} deg")
    for t in result["targets"]:
        print(f"  beta {t['beta_deg']:g} deg: mu {t['model_mu']:.4f} (paper {t['paper_mu']}), "
              f"residual {t['residual']:+.4f}")
    print(f"  admissible over beta {_ADMISSIBLE}: {'yes' if verified else 'NO'}; "
          f"min lift margin {chosen.min_lift_margin_n:.1f} N")
    print(f"{len(rows)} candidates in {wall:.0f} s; results in {out}/")
    return 0 if verified else 1
