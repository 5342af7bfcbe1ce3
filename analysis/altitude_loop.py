"""The altitude-hold loop on the linear model: pitch reference beta_r -> altitude z_c through
the paper's PI loops, and the outer loop's margins (docs/guided_flight.md).

    python -m analysis.altitude_loop --beta 4.75 --kp 0.1 0.15 --ki 0.0015 --kd 0.5

The closed inner loop (analysis.linearize.closed_loop) gets beta_r as an input: it enters the
pitch law as e_beta = beta_r - beta, so u_1 gains Kp_beta beta_r and I_beta integrates it. The
outer law is the flight controller's (flight_controller/modes/altitude.py) with the gains in
its units (deg/m, deg/(m s), deg/(m/s)): beta_r = beta_I + kp e - kd z_dot, beta_I' = ki e.
analysis may not import the flight controller, so the gains are numbers here.
"""

from __future__ import annotations

import argparse
import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from sitl.model.params import params_from_dict

from . import linearize as lin

DEG = math.pi / 180.0


@dataclass(frozen=True)
class AltitudeLoop:
    """The outer loop's gains in the flight controller's units."""

    kp_deg_per_m: float
    ki_deg_per_m_s: float
    kd_deg_per_m_s: float


@dataclass(frozen=True)
class Margins:
    crossover_rad_s: float
    phase_margin_deg: float
    gain_margin_db: float  # inf when the phase never crosses -180 deg below the crossover
    static_gain_m_per_deg: float
    slowest_pole: complex  # of the full closed loop (outer loop included)
    max_real_part: float


def pitch_input(lm: lin.LinearModel, gains: lin.PaperGains) -> np.ndarray:
    """B column of the inner closed loop for beta_r (rad)."""
    n_z = lm.a.shape[0]
    column = np.zeros(n_z + 3)
    column[:n_z] = lm.b[:, 0] * gains.kp_beta
    column[n_z] = 1.0  # I_beta integrates beta_r - beta
    return column


def altitude_rows(lm: lin.LinearModel) -> tuple[np.ndarray, np.ndarray]:
    """(z_c, z_c rate) rows over the inner closed loop's states."""
    n_z = lm.a.shape[0]
    z_row, rate_row = np.zeros(n_z + 3), np.zeros(n_z + 3)
    z_row[lm.state_names.index("z_c")] = 1.0
    rate_row[lm.state_names.index("z_c_dot")] = 1.0
    return z_row, rate_row


def frequency_response(a_cl, b_r, z_row, omegas) -> np.ndarray:
    """z_c / beta_r (m/rad) at each s = j omega."""
    eye = np.eye(a_cl.shape[0])
    return np.array([z_row @ np.linalg.solve(1j * w * eye - a_cl, b_r) for w in omegas])


def with_outer_loop(a_cl, b_r, z_row, rate_row, loop: AltitudeLoop) -> np.ndarray:
    """The full closed loop's A with the altitude loop (its integrator appended)."""
    n = a_cl.shape[0]
    k_r = -loop.kp_deg_per_m * DEG * z_row - loop.kd_deg_per_m_s * DEG * rate_row
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = a_cl + np.outer(b_r, k_r)
    a[:n, n] = b_r
    a[n, :n] = -loop.ki_deg_per_m_s * DEG * z_row
    return a


def margins(lm: lin.LinearModel, loop: AltitudeLoop,
            gains: lin.PaperGains = lin.PaperGains()) -> Margins:
    a_cl, _ = lin.closed_loop(lm, gains)
    b_r = pitch_input(lm, gains)
    z_row, rate_row = altitude_rows(lm)
    omegas = np.logspace(-5, 1, 3000)
    plant = frequency_response(a_cl, b_r, z_row, omegas) * DEG  # m per deg
    s = 1j * omegas
    open_loop = plant * (loop.kp_deg_per_m + loop.ki_deg_per_m_s / s + loop.kd_deg_per_m_s * s)
    magnitude, phase = np.abs(open_loop), np.unwrap(np.angle(open_loop))
    cross = int(np.argmax(magnitude < 1.0))
    phase_margin = math.degrees(phase[cross]) + 180.0
    below = np.nonzero(phase[cross:] < -math.pi)[0]
    gain_margin = (-20.0 * math.log10(magnitude[cross + below[0]]) if below.size else math.inf)
    static = float(np.real(z_row @ np.linalg.solve(-a_cl, b_r))) * DEG
    poles = np.linalg.eigvals(with_outer_loop(a_cl, b_r, z_row, rate_row, loop))
    slow = poles[np.argmin(np.abs(poles))]
    return Margins(float(omegas[cross]), phase_margin, gain_margin, static, complex(slow),
                   float(np.max(poles.real)))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--beta", type=float, default=4.7)
    parser.add_argument("--wind", type=float, default=10.0)
    parser.add_argument("--tether", type=float, default=1000.0)
    parser.add_argument("--kp", type=float, nargs="+", default=[0.15])
    parser.add_argument("--ki", type=float, nargs="+", default=[0.0015])
    parser.add_argument("--kd", type=float, nargs="+", default=[0.5])
    args = parser.parse_args(argv)
    params = params_from_dict({"tether": {"length_m": args.tether}})
    params = replace(params, environment=replace(params.environment,
                                                 wind_speed_m_per_s=args.wind))
    lm, _ = lin.averaged_model(params, lin.operating_point(params, args.beta))
    for kp, ki, kd in itertools.product(args.kp, args.ki, args.kd):
        m = margins(lm, AltitudeLoop(kp, ki, kd))
        print(f"kp {kp:g} deg/m, ki {ki:g}, kd {kd:g}: static dz/dbeta "
              f"{m.static_gain_m_per_deg:.1f} m/deg, crossover {m.crossover_rad_s:.4f} rad/s, "
              f"phase margin {m.phase_margin_deg:.1f} deg, gain margin {m.gain_margin_db:.1f} "
              f"dB, slowest pole {m.slowest_pole:.4f} /s, max Re {m.max_real_part:.4f} /s")


if __name__ == "__main__":
    main()
