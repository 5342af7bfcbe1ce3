"""docs/model.md §12's equilibrium trends, checked on sweep rows (analysis.equilibria_table rows).

Each check states its criterion and the numbers behind the verdict. Only converged points are
used; a trend with too few converged points fails with that reason. Tolerances:
"nearly unchanged" is a spread below 0.01 in mu and 2 % in tension; "near 7 deg" is within 1 deg;
curve shapes ignore wiggles below FLAT_M (the rotor balance's own noise is ~0.01 m). The paper's
numbers (the mu targets, the altitude maximum, the operating point) come from analysis.paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .paper import (
    ADMISSIBLE_BETA_RANGE_DEG,
    ALTITUDE_PEAK_BETA_DEG,
    MU_AT_ALTITUDE_PEAK,
    MU_GOAL,
    MU_TARGETS,
    MU_VALID_RANGE,
    REFERENCE_TETHER_M,
    REFERENCE_WIND_M_S,
)

PEAK_TOLERANCE_DEG = 1.0
FLAT_M = 0.1
MU_SPREAD = 0.01
TENSION_SPREAD = 0.02


@dataclass(frozen=True)
class TrendCheck:
    line: str  # the docs/model.md §12 statement
    criterion: str
    numbers: str
    passed: bool


def _series(rows, key, wind, tether):
    pts = sorted((r["beta_deg"], r[key]) for r in rows
                 if r["wind_m_s"] == wind and r["tether_m"] == tether
                 and r["status"] == "converged")
    return np.array([p[0] for p in pts]), np.array([p[1] for p in pts])


def _value(rows, key, beta, wind, tether):
    for r in rows:
        if (abs(r["beta_deg"] - beta) < 1e-9 and r["wind_m_s"] == wind and r["tether_m"] == tether
                and r["status"] == "converged"):
            return r[key]
    return None


def _single_peak(y, flat):
    """(index of max, True if y rises to it and falls after it, ignoring steps below flat)."""
    k = int(np.argmax(y))
    rises = np.all(np.diff(y[: k + 1]) > -flat)
    falls = np.all(np.diff(y[k:]) < flat)
    return k, bool(rises and falls and 0 < k < len(y) - 1)


def _common_betas(rows, key, pairs):
    curves = [dict(zip(*_series(rows, key, w, t))) for w, t in pairs]
    betas = sorted(set.intersection(*(set(c) for c in curves))) if curves else []
    return betas, [[c[b] for b in betas] for c in curves]


def _mu_targets(rows, wind, tether):
    out = []
    for beta, target in MU_TARGETS:
        mu = _value(rows, "mu_mean", beta, wind, tether)
        if mu is None:
            out.append(TrendCheck(f"mu ~ {target} at beta = {beta:g} deg",
                                  f"|mu - {target}| <= {MU_GOAL}", "point not converged", False))
            continue
        out.append(TrendCheck(f"mu ~ {target} at beta = {beta:g} deg",
                              f"|mu - {target}| <= {MU_GOAL}",
                              f"mu = {mu:.4f}, residual {mu - target:+.4f}",
                              abs(mu - target) <= MU_GOAL))
    return out


def _mu_range(rows):
    low, high = MU_VALID_RANGE
    line = f"{low:g} < mu < {high:g} always"
    mus = [r[f"mu_{x}"] for r in rows if r["status"] == "converged" for x in "ABDE"]
    if not mus:
        return TrendCheck(line, "every rotor at every converged point", "no converged point",
                          False)
    return TrendCheck(line, "every rotor at every converged point",
                      f"mu in [{min(mus):.4f}, {max(mus):.4f}] over {len(mus) // 4} points",
                      low < min(mus) and max(mus) < high)


def _admissible(rows, wind, tether):
    low, high = ADMISSIBLE_BETA_RANGE_DEG
    inside = [r for r in rows if r["wind_m_s"] == wind and r["tether_m"] == tether
              and low - 1e-9 <= r["beta_deg"] <= high + 1e-9]
    bad = [r for r in inside if r["status"] != "converged" or r["lift_margin_n"] < 0.0]
    margins = [r["lift_margin_n"] for r in inside if r["status"] == "converged"]
    numbers = (f"{len(inside)} points, min lift margin {min(margins):.1f} N" if margins
               else "no converged point")
    if bad:
        numbers += "; fails at beta " + ", ".join(f"{r['beta_deg']:g}" for r in bad)
    return TrendCheck(f"the vehicle flies at every beta {low:g}-{high:g} deg with the tether "
                      "clear of the ground (admissibility)",
                      "converged and V - w l_t >= 0 at every sweep beta in "
                      f"[{low:g}, {high:g}] deg",
                      numbers, bool(inside) and not bad)


def _peak(rows, wind, tether):
    beta, z = _series(rows, "z_ce_m", wind, tether)
    _, x = _series(rows, "x_ce_m", wind, tether)
    _, mu = _series(rows, "mu_mean", wind, tether)
    if len(beta) < 3:
        return [TrendCheck("z_c rises with beta to a maximum, then falls", "", "too few points",
                           False)]
    k, shaped = _single_peak(z, FLAT_M)
    kx, x_shaped = _single_peak(-x, FLAT_M)
    return [
        TrendCheck("z_c rises with beta to a maximum, then falls",
                   f"single interior peak (steps < {FLAT_M} m ignored)",
                   f"z_c {z[0]:.1f} m at {beta[0]:g} deg, max {z[k]:.1f} m at {beta[k]:g} deg, "
                   f"{z[-1]:.1f} m at {beta[-1]:g} deg", shaped),
        TrendCheck(f"the maximum is near beta = {ALTITUDE_PEAK_BETA_DEG:g} deg",
                   f"|beta_max - {ALTITUDE_PEAK_BETA_DEG:g}| <= {PEAK_TOLERANCE_DEG:g} deg",
                   f"beta_max = {beta[k]:g} deg (z_c within 1 m of the max over "
                   f"{beta[z > z[k] - 1.0].min():g}-{beta[z > z[k] - 1.0].max():g} deg)",
                   abs(beta[k] - ALTITUDE_PEAK_BETA_DEG) <= PEAK_TOLERANCE_DEG),
        TrendCheck(f"mu ~ {MU_AT_ALTITUDE_PEAK} at the maximum",
                   f"|mu(beta_max) - {MU_AT_ALTITUDE_PEAK}| <= {MU_GOAL}",
                   f"mu = {mu[k]:.4f} at {beta[k]:g} deg",
                   abs(mu[k] - MU_AT_ALTITUDE_PEAK) <= MU_GOAL),
        TrendCheck("x_c mirrors z_c (falls, then rises)",
                   "single interior minimum within 1 deg of z_c's maximum",
                   f"min x_c {x[kx]:.1f} m at {beta[kx]:g} deg",
                   x_shaped and abs(beta[kx] - beta[k]) <= 1.0 + 1e-9),
    ]


def _increasing_with(rows, key, pairs, label, what, suspended_only=False):
    """key strictly increasing along pairs at every beta they share. suspended_only: only
    betas where the tether is clear of the ground at every pair (with tether on the ground the
    extra length just lies there, so z_c cannot depend on l_t)."""
    used = [r for r in rows if r["tether_regime"] == "suspended"] if suspended_only else rows
    betas, curves = _common_betas(used, key, pairs)
    if not betas or len(curves) < 2:
        return TrendCheck(f"{what}", "", "too few converged points", False)
    c = np.array(curves)
    steps = np.diff(c, axis=0)
    k = np.unravel_index(np.argmin(steps), steps.shape)
    where = " with the tether clear of the ground at every length" if suspended_only else ""
    numbers = (f"{len(betas)} betas; smallest increase {steps[k]:+.2f} "
               f"(beta {betas[k[1]]:g} deg)")
    if suspended_only:
        all_betas, _ = _common_betas(rows, key, pairs)
        left_out = [b for b in all_betas if b not in betas]
        if left_out:
            numbers += ("; tether on the ground at some length, left out: beta "
                        + ", ".join(f"{b:g}" for b in left_out))
    return TrendCheck(what, f"at every common beta{where}, {key} strictly increases with "
                      f"{label}", numbers, bool(np.all(steps > 0.0)))


def _peak_moves(rows, winds, tether):
    located = []
    for w in winds:
        beta, z = _series(rows, "z_ce_m", w, tether)
        if len(beta):
            located.append((w, beta[int(np.argmax(z))]))
    numbers = ", ".join(f"{b:g} deg at {w:g} m/s" for w, b in located)
    peaks = [b for _, b in located]
    ok = (len(peaks) == len(winds) >= 2 and all(np.diff(peaks) <= 0.0)
          and peaks[-1] < peaks[0])
    return TrendCheck("higher V_w moves the z_c maximum to a lower beta",
                      "beta_max non-increasing with V_w, lower at the highest than the lowest",
                      f"beta_max: {numbers}", ok)


def _tension_rises_with_beta(rows, winds, tethers):
    worst = None
    for w in winds:
        for t in tethers:
            beta, tension = _series(rows, "tension_n", w, t)
            if len(beta) > 1:
                step = np.diff(tension).min()
                if worst is None or step < worst[0]:
                    worst = (step, w, t)
    if worst is None:
        return TrendCheck("tension rises with beta", "", "too few points", False)
    return TrendCheck("tension rises with beta",
                      "strictly increasing over beta on every (V_w, l_t) curve",
                      f"smallest step {worst[0]:+.2f} N (V_w {worst[1]:g} m/s, "
                      f"l_t {worst[2]:g} m)", worst[0] > 0.0)


def _spread(rows, key, pairs, what, limit, relative):
    betas, curves = _common_betas(rows, key, pairs)
    if not betas:
        return TrendCheck(what, "", "too few converged points", False)
    c = np.array(curves)
    spread = c.max(axis=0) - c.min(axis=0)
    if relative:
        spread = spread / np.abs(c).mean(axis=0)
    k = int(np.argmax(spread))
    unit = " (relative)" if relative else ""
    return TrendCheck(what, f"spread{unit} at every common beta <= {limit:g}",
                      f"largest spread {spread[k]:.4g}{unit} at beta {betas[k]:g} deg",
                      bool(spread.max() <= limit))


def check_trends(rows: list[dict], winds, tethers, wind0: float = REFERENCE_WIND_M_S,
                 tether0: float = REFERENCE_TETHER_M) -> list[TrendCheck]:
    """Every docs/model.md §12 equilibrium line on the sweep's rows."""
    at_wind = [(w, tether0) for w in winds]
    at_tether = [(wind0, t) for t in tethers]
    checks = _mu_targets(rows, wind0, tether0)
    checks.append(_mu_range(rows))
    checks.append(_admissible(rows, wind0, tether0))
    checks += _peak(rows, wind0, tether0)
    checks.append(_increasing_with(rows, "z_ce_m", at_wind, "V_w",
                                   "higher V_w: higher z_c at the same beta"))
    checks.append(_peak_moves(rows, winds, tether0))
    checks.append(_increasing_with(rows, "z_ce_m", at_tether, "l_t",
                                   "longer l_t: the z_c curve shifts up", suspended_only=True))
    checks.append(_increasing_with(rows, "x_ce_m", at_tether, "l_t",
                                   "longer l_t: the x_c curve shifts up"))
    checks.append(_tension_rises_with_beta(rows, winds, tethers))
    checks.append(_increasing_with(rows, "tension_n", at_wind, "V_w", "tension rises with V_w"))
    checks.append(_spread(rows, "tension_n", at_tether, "tension nearly unchanged by l_t",
                          TENSION_SPREAD, True))
    checks.append(_spread(rows, "mu_mean", at_wind, "mu at a given beta nearly unchanged by V_w",
                          MU_SPREAD, False))
    checks.append(_spread(rows, "mu_mean", at_tether,
                          "mu at a given beta nearly unchanged by l_t", MU_SPREAD, False))
    return checks
