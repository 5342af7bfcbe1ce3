"""`autogyro equilibria`: sweep the equilibrium map, write equilibria.csv and the paper's figures.

The defaults are the paper's three equilibrium figures: beta 3-10 deg every 0.5 deg, V_w 8, 10,
12 m/s and l_t 500, 1000, 1500 m (15 x 3 x 3 = 135 points from 45 rotor balances).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from sitl.model.params import VehicleParams, load_params

from .equilibria_plots import map_figure, profile_figure
from .equilibria_sweep import SweepSpec, run_dask, run_local
from .equilibria_table import point_row, write_csv, write_profiles
from .paper import REFERENCE_TETHER_M, REFERENCE_WIND_M_S

DEFAULT_BETA = "3:10:0.5"
DEFAULT_WIND = "8,10,12"
DEFAULT_TETHER = "500,1000,1500"
PROFILE_BETAS = (3.0, 4.5, 6.0, 7.0, 8.5, 10.0)
LIMITS = {"--beta": (-20.0, 30.0, "deg"), "--wind": (0.0, 60.0, "m/s"),
          "--tether": (1.0, 1e5, "m")}


class SweepInputError(ValueError):
    """A bad --beta/--wind/--tether value; the message names the option and the allowed form."""


def parse_values(option: str, text: str, limits: tuple | None = None) -> tuple:
    """'a:b:step' (inclusive of b), 'a,b,c' or 'a' as a sorted tuple of floats, each within
    limits (low, high, unit), by default the option's in LIMITS."""
    low, high, unit = limits or LIMITS[option]
    examples = (" (e.g. 3:10:0.5)", " (e.g. 8,10,12)") if limits is None else ("", "")
    form = (f"{option} {text!r}: expected START:STOP:STEP{examples[0]} or a comma list"
            f"{examples[1]} of numbers in [{low:g}, {high:g}] {unit}")
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3 or not parts[2] > 0.0 or parts[1] < parts[0]:
                raise ValueError
            n = int(math.floor((parts[1] - parts[0]) / parts[2] + 1e-9)) + 1
            if n > 1000:
                raise ValueError
            values = [round(parts[0] + k * parts[2], 10) for k in range(n)]
        else:
            values = [float(p) for p in text.split(",")]
    except ValueError:
        raise SweepInputError(form) from None
    if not values or not all(math.isfinite(v) and low <= v <= high for v in values):
        raise SweepInputError(form)
    if option != "--beta" and min(values) <= 0.0:
        raise SweepInputError(form.replace(f"[{low:g}", f"({low:g}"))
    return tuple(sorted(set(values)))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--beta", default=DEFAULT_BETA, metavar="VALUES",
                        help=f"pitch references beta_r, deg (default {DEFAULT_BETA})")
    parser.add_argument("--wind", default=DEFAULT_WIND, metavar="VALUES",
                        help=f"wind speeds V_w, m/s (default {DEFAULT_WIND})")
    parser.add_argument("--tether", default=DEFAULT_TETHER, metavar="VALUES",
                        help=f"tether lengths l_t, m (default {DEFAULT_TETHER}); extra lengths "
                             "cost almost nothing (one rotor balance serves them all)")
    parser.add_argument("--params", metavar="FILE", help="vehicle parameter file (TOML)")
    parser.add_argument("--out", metavar="DIR", default="runs/equilibria",
                        help="output directory (default runs/equilibria)")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=int, default=2, metavar="N",
                        help="local worker processes (default 2; 1 = in this process)")
    engine.add_argument("--dask", metavar="ADDRESS",
                        help="run on the Dask cluster whose scheduler is at ADDRESS, e.g. "
                             "tcp://127.0.0.1:8786 (needs the 'cluster' extra)")
    parser.add_argument("--no-figures", action="store_true", help="write the CSV files only")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def spec_from_args(args: argparse.Namespace) -> SweepSpec:
    return SweepSpec(parse_values("--beta", args.beta), parse_values("--wind", args.wind),
                     parse_values("--tether", args.tether))


class Progress:
    def __init__(self, enabled: bool):
        self.enabled, self.start = enabled, time.perf_counter()
        self.tty = sys.stderr.isatty()

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        text = (f"[{'#' * int(30 * done / total):<30}] {done}/{total} rotor balances  "
                f"{time.perf_counter() - self.start:5.0f} s")
        sys.stderr.write(("\r" + text) if self.tty else (text + "\n"))
        if self.tty and done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def _reference(values: tuple, preferred: float) -> float:
    return preferred if preferred in values else values[len(values) // 2]


def write_figures(points, spec: SweepSpec, params: VehicleParams, out: Path) -> list[Path]:
    rows = [point_row(e) for e in points]
    wind = _reference(spec.winds_m_s, REFERENCE_WIND_M_S)
    tether = _reference(spec.tethers_m, REFERENCE_TETHER_M)
    at_reference = [e for e in points if e.wind_m_s == wind and e.tether_length_m == tether]
    betas = [b for b in spec.betas_deg if any(abs(b - p) < 1e-9 for p in PROFILE_BETAS)]
    betas = betas or list(spec.betas_deg[:: max(1, len(spec.betas_deg) // 5)])
    return [
        profile_figure(at_reference, betas, params, out / "tether_profiles.png",
                       f"Equilibrium tether profiles, l_t = {tether:g} m, V_w = {wind:g} m/s"),
        map_figure(rows, "wind_m_s", spec.winds_m_s, {"tether_m": tether},
                   out / "equilibria_wind.png", f"Equilibria over beta, l_t = {tether:g} m"),
        map_figure(rows, "tether_m", spec.tethers_m, {"wind_m_s": wind},
                   out / "equilibria_tether.png", f"Equilibria over beta, V_w = {wind:g} m/s"),
    ]


def run_sweep(spec: SweepSpec, params: VehicleParams, args: argparse.Namespace):
    progress = Progress(not args.quiet)
    if args.dask:
        return run_dask(spec, params, args.dask, progress)
    return run_local(spec, params, max(1, args.workers), progress)


def main(args: argparse.Namespace) -> int:
    try:
        spec = spec_from_args(args)
    except SweepInputError as err:
        print(f"autogyro equilibria: error: {err}", file=sys.stderr)
        return 2
    params = load_params(args.params) if args.params else VehicleParams()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    try:
        points = run_sweep(spec, params, args)
    except (RuntimeError, OSError) as err:  # no 'cluster' extra, or no scheduler at --dask
        print(f"autogyro equilibria: error: {err}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - start
    write_csv(points, out / "equilibria.csv")
    write_profiles(points, out / "tether_profiles.csv")
    if not args.no_figures:
        write_figures(points, spec, params, out)
    converged = sum(e.converged for e in points)
    engine = f"Dask at {args.dask}" if args.dask else f"{max(1, args.workers)} local workers"
    print(f"{len(points)} points ({converged} converged, {len(points) - converged} not) from "
          f"{len(spec.betas_deg) * len(spec.winds_m_s)} rotor balances in {wall:.0f} s on "
          f"{engine}; results in {out}/")
    for e in points:
        if not e.converged:
            print(f"  beta {e.beta_deg:g} deg, V_w {e.wind_m_s:g} m/s, l_t {e.tether_length_m:g}"
                  f" m: {e.status}: {e.reason}")
    return 0
