"""equilibria.csv: one row per sweep point, units in the header, blanks where a point has no
numbers (status not_converged or infeasible, with the reason)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from sitl.model.equilibrium import Equilibrium

ROTORS = ("A", "B", "D", "E")

# (header with unit, key in a row dict)
COLUMNS = (
    ("beta [deg]", "beta_deg"), ("V_w [m/s]", "wind_m_s"), ("l_t [m]", "tether_m"),
    ("status", "status"),
    ("z_ce [m]", "z_ce_m"), ("x_ce [m]", "x_ce_m"), ("tension [N]", "tension_n"),
    ("H [N]", "tether_horizontal_n"), ("V [N]", "tether_vertical_n"),
    ("lift margin V - w l_t [N]", "lift_margin_n"), ("tether regime", "tether_regime"),
    ("mu mean [-]", "mu_mean"),
    *((f"mu_{r} [-]", f"mu_{r}") for r in ROTORS),
    *((f"Omega_{r} [rad/s]", f"omega_{r}") for r in ROTORS),
    *((f"u_{i} [Nm]", f"u{i}") for i in range(1, 5)),
    *((f"thrust_{r} [N]", f"thrust_{r}") for r in ROTORS),
    ("roll moment residual [Nm]", "m_xi"), ("pitch moment residual [Nm]", "m_beta"),
    ("yaw moment residual [Nm]", "m_chi"), ("side force [N]", "side_force_n"),
    ("rotor spin-up [s]", "spin_up_s"),
    ("reason", "reason"),
)
TEXT_KEYS = {"status", "tether_regime", "reason"}


def point_row(e: Equilibrium) -> dict:
    """A point as {key: value}; numbers are None unless converged."""
    row = {key: None for _, key in COLUMNS}
    row.update(beta_deg=e.beta_deg, wind_m_s=e.wind_m_s, tether_m=e.tether_length_m,
               status=e.status, reason=e.reason,
               spin_up_s=None if math.isnan(e.spin_up_s) else e.spin_up_s)
    s = e.steady
    if s is None:
        return row
    row.update(z_ce_m=s.z_ce_m, x_ce_m=s.x_ce_m, tension_n=s.tension_n,
               tether_horizontal_n=s.tether_horizontal_n, tether_vertical_n=s.tether_vertical_n,
               lift_margin_n=s.lift_margin_n, tether_regime=s.tether_regime,
               mu_mean=float(s.mu.mean()), side_force_n=s.side_force_n,
               m_xi=s.moment_residual_nm[0], m_beta=s.moment_residual_nm[1],
               m_chi=s.moment_residual_nm[2])
    for k, r in enumerate(ROTORS):
        row[f"mu_{r}"] = float(s.mu[k])
        row[f"omega_{r}"] = float(s.omega_rad_s[k])
        row[f"thrust_{r}"] = float(s.thrust_n[k])
        row[f"u{k + 1}"] = float(s.u_nm[k])
    return row


def _text(key: str, value) -> str:
    if value is None:
        return ""
    if key in TEXT_KEYS:
        return str(value)
    return repr(float(value))  # round-trips exactly


def write_csv(points: list[Equilibrium], path: Path) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow([header for header, _ in COLUMNS])
        for e in points:
            row = point_row(e)
            writer.writerow([_text(key, row[key]) for _, key in COLUMNS])
    return path


def read_csv(path: Path) -> list[dict]:
    """Rows as written by write_csv, numbers as floats, blanks as None."""
    keys = {header: key for header, key in COLUMNS}
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        rows = []
        for raw in reader:
            row = {}
            for header, text in raw.items():
                key = keys[header]
                row[key] = text if key in TEXT_KEYS else (float(text) if text else None)
            rows.append(row)
    return rows


def write_profiles(points: list[Equilibrium], path: Path) -> Path:
    """tether_profiles.csv: the sampled catenary of every converged point, anchor to C."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(["beta [deg]", "V_w [m/s]", "l_t [m]", "horizontal [m]", "z [m]"])
        for e in points:
            if e.steady is None:
                continue
            for x, z in zip(e.steady.profile_horizontal_m, e.steady.profile_z_m):
                writer.writerow([e.beta_deg, e.wind_m_s, e.tether_length_m, f"{x:.3f}",
                                 f"{z:.3f}"])
    return path
