"""`autogyro linearize`: the linear model at the periodic equilibrium, its modes, Floquet
multipliers and a linear-against-nonlinear check (analysis/linearize.py says how).

Writes DIR/linear_model.npz (A, B, C, D and the state, input and output names: python-control's
StateSpace(A, B, C, D) takes them as they are), DIR/modes.csv (open loop), DIR/
closed_loop_modes.csv (the paper's PI loops closed around the model), DIR/floquet.csv, and
prints the line `linear vs nonlinear: max error N % of peak`.
"""

from __future__ import annotations

import argparse
import cmath
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from sitl.model.params import VehicleParams, load_params

from . import linearize as lin
from .paper import REFERENCE_TETHER_M, REFERENCE_WIND_M_S

SHOWN_MODES = 14


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--beta", type=float, default=5.0, metavar="DEG",
                        help="pitch of the equilibrium, deg (default 5)")
    parser.add_argument("--wind", type=float, default=REFERENCE_WIND_M_S, metavar="M_S",
                        help=f"wind speed, m/s (default {REFERENCE_WIND_M_S:g})")
    parser.add_argument("--tether", type=float, default=REFERENCE_TETHER_M, metavar="M",
                        help=f"tether length, m (default {REFERENCE_TETHER_M:g})")
    parser.add_argument("--params", metavar="FILE", help="TOML parameter file (default: built-in)")
    parser.add_argument("--out", metavar="DIR", required=True, help="output directory")
    parser.add_argument("--pulse-nm", type=float, default=-0.2, metavar="NM",
                        help="brake pulse on rotor A for the check, Nm (default -0.2, 2 s)")
    parser.add_argument("--horizon", type=float, default=30.0, metavar="S",
                        help="length of the check, s (default 30)")
    parser.add_argument("--no-floquet", action="store_true",
                        help="skip the monodromy matrix (104 short runs)")


def _params(args) -> VehicleParams:
    base = load_params(args.params) if args.params else VehicleParams()
    env = replace(base.environment, wind_speed_m_per_s=args.wind)
    return replace(base, environment=env, tether=replace(base.tether, length_m=args.tether))


def _print_modes(title: str, found: list[lin.Mode]) -> None:
    print(title)
    print("  eigenvalue [1/s]          period [s]  damping  name (dominant states)")
    for m in found[:SHOWN_MODES]:
        period = "-" if math.isinf(m.period_s) else f"{m.period_s:.1f}"
        states = ", ".join(f"{n} {s:.2f}" for n, s in m.participation)
        print(f"  {m.eigenvalue.real:+9.4f} {m.eigenvalue.imag:+9.4f}j  {period:>10}  "
              f"{m.damping_ratio:+7.3f}  {m.name} ({states})")


def write_floquet_csv(path: Path, multipliers: np.ndarray, period_s: float) -> None:
    lines = ["multiplier_real,multiplier_imag,modulus,exponent_real_1_per_s,"
             "exponent_imag_rad_per_s"]
    for mu in sorted(multipliers, key=abs, reverse=True):
        exponent = cmath.log(mu) / period_s if mu != 0 else complex(-math.inf, 0.0)
        lines.append(f"{mu.real:.8g},{mu.imag:.8g},{abs(mu):.8g},{exponent.real:.6g},"
                     f"{exponent.imag:.6g}")
    path.write_text("\n".join(lines) + "\n")


def _floquet(params, start, model: lin.LinearModel, out: Path) -> None:
    multipliers = lin.floquet_multipliers(params, start)
    write_floquet_csv(out / "floquet.csv", multipliers, model.rotor_period_s)
    largest = max(multipliers, key=abs)
    averaged = np.exp(np.linalg.eigvals(model.a) * model.rotor_period_s)
    print(f"Floquet (one revolution of rotor A, T = {model.rotor_period_s:.4f} s): largest "
          f"|multiplier| {abs(largest):.5f}; averaged model exp(lambda T): largest "
          f"{np.abs(averaged).max():.5f}; multipliers within 1e-3 of 1: "
          f"{int(np.sum(np.abs(multipliers - 1.0) < 1e-3))}")


def _closed_loop_oscillation(found: list[lin.Mode]) -> str:
    slow = [m for m in found if 20.0 < m.period_s < 200.0]
    if not slow:
        return "closed loop: no oscillation with a period between 20 and 200 s"
    m = min(slow, key=lambda m: m.damping_ratio)
    states = ", ".join(f"{n} {s:.2f}" for n, s in m.participation)
    return (f"closed loop (paper gains): least damped slow oscillation period {m.period_s:.1f} s,"
            f" damping ratio {m.damping_ratio:.3f}, {m.name} ({states})")


def main(args: argparse.Namespace) -> int:
    params = _params(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start = lin.operating_point(params, args.beta)
    print(f"equilibrium: beta {args.beta:g} deg, V_w {args.wind:g} m/s, l_t {args.tether:g} m: "
          f"z_c {start.x[2]:.1f} m, x_c {start.x[0]:.1f} m, brakes "
          f"{np.round(start.brakes_nm, 3)} Nm")
    model, full = lin.averaged_model(params, start)
    model.save(out / "linear_model.npz")
    open_loop = lin.modes(model.a, model.state_names)
    lin.write_modes_csv(out / "modes.csv", open_loop)
    _print_modes("open-loop modes (inputs: brakes), slowest first:", open_loop)
    a_cl, names = lin.closed_loop(model)
    closed = lin.modes(a_cl, names)
    lin.write_modes_csv(out / "closed_loop_modes.csv", closed)
    _print_modes("closed-loop modes (the paper's PI loops, active branches):", closed)
    print(_closed_loop_oscillation(closed))
    azimuth = np.abs(full[:, lin.layout.PSI]).max() / np.abs(full).max()
    print(f"averaged dependence on the rotor azimuths (dropped): {azimuth:.1e} of the largest "
          f"entry")
    if not args.no_floquet:
        _floquet(params, start, model, out)
    check = lin.pulse_comparison(params, start, model, torque_nm=args.pulse_nm,
                                 horizon_s=args.horizon)
    print(f"linear vs nonlinear: max error {check.max_error_percent:.1f} % of peak "
          f"(worst output {check.worst_output}; {args.pulse_nm:g} Nm on rotor A for 2 s, "
          f"{args.horizon:g} s)")
    return 0
