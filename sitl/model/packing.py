"""Parameters packed into flat arrays for the compiled kernels, and the layout of the outputs.

The kernels take plain float64 arrays; the names below are the only place their slots are defined.
"""

from __future__ import annotations

import math
from dataclasses import fields
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from . import layout
from .params import WIND_PROFILES, VehicleParams

# Slots of the scalar parameter vector p.
(P_FRAME_MASS, P_HUB_MASS, P_HUB_RADIUS, P_BLADE_MASS, P_TIP_RADIUS, P_CHORD, P_PITCH,
 P_RHO, P_G, P_LIFT_SLOPE, P_CD0, P_CD1, P_CD2, P_STALL, P_STALL_WIDTH, P_CN_MAX,
 P_TETHER_LENGTH, P_TETHER_WEIGHT, P_TETHER_EA, P_AERO_ON, P_TETHER_ON,
 P_WIND_PROFILE, P_WIND_REF_HEIGHT, P_WIND_SHEAR, P_WIND_Z0, P_DRAG_AREA, P_TIP_LOSS,
 P_INFLOW_MODEL, N_P) = range(29)


class WindProfile(IntEnum):
    """p[P_WIND_PROFILE]: the index of params.EnvironmentParams.wind_profile in WIND_PROFILES."""

    UNIFORM = 0
    POWER_LAW = 1
    LOG_LAW = 2


def choice_code(params_section, name: str) -> int:
    """The index of a choice field's value among its allowed values (what the kernels read)."""
    meta = next(f.metadata for f in fields(params_section) if f.name == name)
    return meta["choices"].index(getattr(params_section, name))

# Outputs per rotor, at OUT_ROTOR + rotor * N_OUT_PER_ROTOR + slot.
(R_OMEGA, R_THRUST, R_TORQUE, R_HFORCE, R_MU, R_INFLOW, R_AERO_POWER, R_BRAKE_POWER,
 N_OUT_PER_ROTOR) = range(9)
ROTOR_OUTPUT_NAMES = ("omega_rad_s", "thrust_n", "torque_nm", "h_force_n", "mu", "inflow_m_s",
                      "aero_power_w", "brake_power_w")
OUT_ROTOR = 0
OUT_TETHER_H = OUT_ROTOR + layout.N_ROTORS * N_OUT_PER_ROTOR
(OUT_TETHER_H, OUT_TETHER_V, OUT_TETHER_TENSION, OUT_TETHER_ANGLE, OUT_TETHER_REGIME,
 OUT_INFLOW_PASSES, OUT_STATUS, N_OUT) = range(OUT_TETHER_H, OUT_TETHER_H + 8)


class ModelStatus(IntEnum):
    """What the derivative kernel returns, and writes (as .value) to out[OUT_STATUS].

    An RK4 step reports the largest of its four stages' statuses.
    """

    OK = 0
    TETHER_BELOW_GROUND = 1
    TETHER_NOT_CONVERGED = 2
    TETHER_INVALID_INPUT = 3
    INFLOW_NOT_CONVERGED = 4
    MASS_MATRIX_NOT_POSITIVE_DEFINITE = 5


def output_names() -> list[str]:
    """Names of every output slot, e.g. 'A.thrust_n', 'tether.tension_n'."""
    names = [f"{rotor}.{name}" for rotor in layout.ROTOR_NAMES for name in ROTOR_OUTPUT_NAMES]
    names += ["tether.horizontal_n", "tether.vertical_n", "tether.tension_n",
              "tether.angle_from_vertical_rad", "tether.regime", "inflow_passes", "status"]
    assert len(names) == N_OUT
    return names


class PackedModel(NamedTuple):
    """What the kernels need, as arrays. Build with `pack`."""

    p: np.ndarray  # (N_P,) scalars, slots P_*
    hub_pos: np.ndarray  # (n_rotors, 3) hub centres in frame coordinates, m
    spin: np.ndarray  # (n_rotors,) sigma_i
    frame_inertia: np.ndarray  # (3, 3) frame inertia about C in frame coordinates, kg m^2
    elem_s: np.ndarray  # (n_el,) element mid-span distance from the flap hinge, m
    elem_ds: np.ndarray  # (n_el,) element span width, m
    n_blades: int
    free: np.ndarray  # (n_q,) 1.0 for a free coordinate, 0.0 for one held still


def hub_positions(spacing_m: float, height_m: float) -> np.ndarray:
    """Rotor A upwind (-x2), B downwind (+x2), D at +y2, E at -y2 (docs/model.md §2) [assumed]."""
    h = spacing_m / 2.0
    return np.array([[-h, 0.0, height_m], [h, 0.0, height_m],
                     [0.0, h, height_m], [0.0, -h, height_m]])


def arm_inertia(mass_kg: float, hub_pos: np.ndarray) -> np.ndarray:
    """Inertia about C of uniform slender arms from C to each hub, mass shared equally [assumed]."""
    inertia = np.zeros((3, 3))
    m_arm = mass_kg / len(hub_pos)
    for p in hub_pos:
        inertia += m_arm / 3.0 * (p @ p * np.eye(3) - np.outer(p, p))
    return inertia


def blade_elements(hinge_radius_m: float, tip_radius_m: float, n: int):
    """Mid-points and widths of n equal spanwise elements, measured from the flap hinge."""
    length = tip_radius_m - hinge_radius_m
    ds = np.full(n, length / n)
    s = (np.arange(n) + 0.5) * length / n
    return s, ds


def aerodynamic_widths(hinge_radius_m: float, elem_s, elem_ds, cutout_radius_m: float):
    """Each element's span outboard of the root cut-out (its loads keep their mid-point)."""
    inner = hinge_radius_m + elem_s - 0.5 * elem_ds
    return np.clip(inner + elem_ds - np.maximum(inner, cutout_radius_m), 0.0, elem_ds)


def pack(params: VehicleParams, *, aero: bool = True, tether: bool = True,
         free: np.ndarray | None = None) -> PackedModel:
    """Packs parameters for the kernels; `aero`/`tether` switch those forces off for tests."""
    a, r, f, t, e = params.airframe, params.rotor, params.airfoil, params.tether, params.environment
    p = np.zeros(N_P)
    p[P_FRAME_MASS] = a.frame_mass_kg
    p[P_HUB_MASS] = a.hub_mass_kg
    p[P_HUB_RADIUS] = a.hub_radius_m
    p[P_BLADE_MASS] = r.blade_mass_kg
    p[P_TIP_RADIUS] = r.tip_radius_m
    p[P_CHORD] = r.chord_m
    p[P_PITCH] = math.radians(r.collective_pitch_deg)
    p[P_RHO] = e.air_density_kg_per_m3
    p[P_G] = e.gravity_m_per_s2
    p[P_LIFT_SLOPE] = f.lift_slope_per_rad
    p[P_CD0], p[P_CD1], p[P_CD2] = f.drag_c0, f.drag_c1, f.drag_c2
    p[P_STALL] = math.radians(f.stall_angle_deg)
    p[P_STALL_WIDTH] = math.radians(f.stall_blend_width_deg)
    p[P_CN_MAX] = f.flat_plate_normal_coefficient
    p[P_TETHER_LENGTH] = t.length_m
    p[P_TETHER_WEIGHT] = t.linear_density_kg_per_m * e.gravity_m_per_s2
    p[P_TETHER_EA] = t.axial_stiffness_n
    p[P_AERO_ON] = 1.0 if aero else 0.0
    p[P_TETHER_ON] = 1.0 if tether else 0.0
    p[P_WIND_PROFILE] = choice_code(e, "wind_profile")
    p[P_WIND_REF_HEIGHT] = e.wind_reference_height_m
    p[P_WIND_SHEAR] = e.wind_shear_exponent
    p[P_WIND_Z0] = e.wind_roughness_length_m
    p[P_DRAG_AREA] = a.parasite_drag_area_m2
    p[P_TIP_LOSS] = r.tip_loss_factor
    p[P_INFLOW_MODEL] = choice_code(r, "inflow_model")
    hubs = hub_positions(a.hub_spacing_m, a.hub_height_m)
    elem_s, elem_ds = blade_elements(a.hub_radius_m, r.tip_radius_m, r.elements_per_blade)
    if r.root_cutout_fraction > 0.0:
        elem_ds = aerodynamic_widths(a.hub_radius_m, elem_s, elem_ds,
                                     r.root_cutout_fraction * r.tip_radius_m)
    n_q = layout.N_Q
    free = np.ones(n_q) if free is None else np.asarray(free, dtype=float)
    if free.shape != (n_q,):
        raise ValueError(f"free mask must have {n_q} entries, got {free.shape}")
    return PackedModel(p, hubs, layout.SPIN_SIGN.copy(), arm_inertia(a.frame_mass_kg, hubs),
                       elem_s, elem_ds, layout.BLADES_PER_ROTOR, free)


def wind_vector(speed_m_s: float, direction_deg: float) -> np.ndarray:
    """Horizontal mean wind blowing toward `direction_deg` (0 = +X, 90 = +Y), m/s; under a wind
    profile this is the wind at the reference height."""
    d = math.radians(direction_deg)
    return np.array([speed_m_s * math.cos(d), speed_m_s * math.sin(d), 0.0])


assert tuple(m.name.lower() for m in WindProfile) == WIND_PROFILES
