"""Vehicle and environment parameters: frozen dataclasses, loadable from TOML, validated on load.

Every field carries its unit, its allowed range and its provenance in `field(metadata=...)`:
"paper" (Table 1 or the text of Noboni & Das 2026), "assumed" (the original design notes fix a
default the paper
omits) or "calibrated" (fitted to the paper's published results, see docs/calibration.md).
Angles are stored in degrees where a person types them (TOML) and converted once when packed.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any


class ParameterError(ValueError):
    """A parameter file or override is invalid; the message names the field and its range."""


def parameter(default: float | int, unit: str, low: float, high: float, source: str, doc: str):
    """A dataclass field that carries its unit, allowed range, provenance and meaning."""
    return field(default=default, metadata={"unit": unit, "min": low, "max": high,
                                            "source": source, "doc": doc})


def choice(default: str, choices: tuple[str, ...], source: str, doc: str):
    """A dataclass field whose value is one of `choices` (a model option, not a number).

    Packed for the kernels as its index in `choices` (see packing.choice_code)."""
    assert default in choices
    return field(default=default, metadata={"unit": "-", "choices": choices, "source": source,
                                            "doc": doc})


INFLOW_MODELS = ("uniform", "drees")


@dataclass(frozen=True)
class AirframeParams:
    """The rigid frame and the four hubs (docs/model.md §2)."""

    frame_mass_kg: float = parameter(27.2, "kg", 0.1, 1e4, "paper", "frame mass m_f")
    hub_mass_kg: float = parameter(1.0, "kg", 1e-3, 1e3, "paper", "mass of one hub m_h")
    hub_radius_m: float = parameter(0.0762, "m", 0.0, 1.0, "paper",
                                 "hub disc radius r_h; also the flap-hinge offset")
    hub_spacing_m: float = parameter(11.754, "m", 0.1, 100.0, "paper",
                                  "distance l between opposite hub centres [assumed: hub layout]")
    hub_height_m: float = parameter(0.03048, "m", -10.0, 10.0, "paper",
                                 "height d of the hub centres above C along z2")
    parasite_drag_area_m2: float = parameter(0.0, "m^2", 0.0, 10.0, "assumed",
                                             "drag area C_D S of frame and hubs, acting at C "
                                             "(0: left out, as the paper does)")


@dataclass(frozen=True)
class RotorParams:
    """One rotor's blades; all four rotors are identical (lateral ones mirrored)."""

    blade_mass_kg: float = parameter(2.5418, "kg", 1e-3, 1e3, "paper",
                                  "mass m_b of one blade, a uniform slender rod")
    tip_radius_m: float = parameter(3.048, "m", 0.1, 50.0, "paper",
                                 "rotor radius R: hub axis to blade tip at zero flap")
    chord_m: float = parameter(0.130, "m", 0.01, 1.0, "calibrated",
                            "blade chord c (solidity 0.054): fitted with collective_pitch_deg "
                            "to the paper's mu by `autogyro calibrate --out docs/calibration` "
                            "on 2026-12-14; mu residuals -0.0086, +0.0011, +0.0086 at beta "
                            "4.5, 5, 7 deg; docs/calibration.md")
    collective_pitch_deg: float = parameter(3.17, "deg", -10.0, 20.0, "calibrated",
                                         "blade pitch theta_0: fitted with chord_m by "
                                         "`autogyro calibrate` on 2026-12-14 (see chord_m)")
    elements_per_blade: int = parameter(10, "-", 1, 100, "paper",
                                     "spanwise blade elements used by the BEMT")
    tip_loss_factor: float = parameter(1.0, "-", 0.8, 1.0, "assumed",
                                       "Prandtl's effective radius B: no lift outboard of B R "
                                       "(1: no tip loss, the paper's model)")
    root_cutout_fraction: float = parameter(0.0, "-", 0.0, 0.6, "assumed",
                                            "radius / R inside which the blade has no "
                                            "aerodynamic section (0: none)")
    inflow_model: str = choice("uniform", INFLOW_MODELS, "paper",
                               "induced velocity over the disc: uniform (the paper's) or drees "
                               "(Drees' linear inflow: first harmonics in r cos psi, r sin psi)")


@dataclass(frozen=True)
class AirfoilParams:
    """NACA 0012 section polar over the full range of angle of attack [assumed]."""

    lift_slope_per_rad: float = parameter(5.73, "1/rad", 0.1, 10.0, "assumed",
                                       "attached-flow lift slope a")
    drag_c0: float = parameter(0.0087, "-", 0.0, 1.0, "assumed", "C_d = c0 + c1 alpha + c2 alpha^2")
    drag_c1: float = parameter(-0.0216, "1/rad", -1.0, 1.0, "assumed", "linear drag coefficient c1")
    drag_c2: float = parameter(0.400, "1/rad^2", 0.0, 10.0, "assumed",
                               "quadratic drag coefficient c2")
    stall_angle_deg: float = parameter(12.0, "deg", 2.0, 30.0, "assumed",
                                    "angle where the blend to the flat plate is half way")
    stall_blend_width_deg: float = parameter(2.0, "deg", 0.1, 10.0, "assumed",
                                          "width of the smooth attached-to-flat-plate blend")
    flat_plate_normal_coefficient: float = parameter(1.98, "-", 0.5, 3.0, "assumed",
                                                  "post-stall normal-force coefficient C_N,max")


@dataclass(frozen=True)
class TetherParams:
    """Elastic catenary tether from the ground anchor O to the frame centre C (docs/model.md §6)."""

    length_m: float = parameter(1000.0, "m", 1.0, 1e5, "paper", "unstretched tether length l_t")
    linear_density_kg_per_m: float = parameter(0.022, "kg/m", 1e-5, 10.0, "paper",
                                            "mass per unit length sigma_t")
    axial_stiffness_n: float = parameter(4.17e6, "N", 1.0, 1e12, "paper", "axial stiffness EA")


WIND_PROFILES = ("uniform", "power_law", "log_law")


@dataclass(frozen=True)
class EnvironmentParams:
    """Uniform wind along +X by default, standard air, standard gravity.

    With a wind profile, wind_speed_m_per_s is the mean speed at wind_reference_height_m and the
    mean wind at height z is that speed times the profile's factor (docs/model.md section 7)."""

    gravity_m_per_s2: float = parameter(9.81, "m/s^2", 0.0, 100.0, "paper", "gravity g")
    air_density_kg_per_m3: float = parameter(1.225, "kg/m^3", 0.0, 10.0, "assumed",
                                          "air density rho (sea level ISA)")
    wind_speed_m_per_s: float = parameter(10.0, "m/s", 0.0, 60.0, "paper",
                                          "mean wind V_w (at the reference height if profiled)")
    wind_direction_deg: float = parameter(0.0, "deg", -360.0, 360.0, "assumed",
                                       "direction the wind blows toward, from +X toward +Y")
    wind_profile: str = choice("uniform", WIND_PROFILES, "paper",
                               "mean wind with height: uniform (the paper's), power_law "
                               "(z/z_ref)^alpha or log_law ln(z/z0)/ln(z_ref/z0)")
    wind_reference_height_m: float = parameter(10.0, "m", 0.1, 5000.0, "assumed",
                                               "height z_ref where the wind speed is "
                                               "wind_speed_m_per_s (10 m: meteorological mast)")
    wind_shear_exponent: float = parameter(1.0 / 7.0, "-", 0.0, 1.0, "assumed",
                                           "power-law exponent alpha (1/7: neutral, open "
                                           "terrain)")
    wind_roughness_length_m: float = parameter(0.03, "m", 1e-5, 10.0, "assumed",
                                               "log-law roughness length z0 (0.03 m: open "
                                               "flat terrain)")
    turbulence_sigma_m_per_s: float = parameter(
        0.0, "m/s", 0.0, 10.0, "assumed",
        "Dryden turbulence intensity per axis (0 = steady wind); see sitl/model/turbulence.py")
    turbulence_length_m: float = parameter(533.0, "m", 1.0, 5000.0, "assumed",
                                        "Dryden scale length L (MIL-F-8785C, high altitude)")


@dataclass(frozen=True)
class LimitParams:
    """Where the integrator declares the run diverged (non-finite states are always fatal)."""

    max_flap_deg: float = parameter(45.0, "deg", 1.0, 90.0, "assumed",
                                    "largest |theta| before a flap stop")
    min_rotor_speed_rad_per_s: float = parameter(-5.0, "rad/s", -1e3, 0.0, "assumed",
                                              "slowest sigma_i psi_dot_i (negative = reversed)")
    max_rotor_speed_rad_per_s: float = parameter(100.0, "rad/s", 1.0, 1e3, "assumed",
                                              "fastest sigma_i psi_dot_i (tip near Mach 0.9)")
    max_tilt_deg: float = parameter(80.0, "deg", 1.0, 180.0, "assumed", "largest |xi| or |beta|")


@dataclass(frozen=True)
class WinchParams:
    """The ground winch at the anchor that reels the tether (sitl/model/winch.py, docs/winch.md);
    the tether's length_m is its length at the start."""

    max_speed_m_per_s: float = parameter(2.0, "m/s", 0.01, 20.0, "assumed",
                                         "fastest line speed, either way")
    max_acceleration_m_per_s2: float = parameter(0.5, "m/s^2", 0.01, 20.0, "assumed",
                                                 "largest change of line speed per second")
    tension_limit_n: float = parameter(1500.0, "N", 1.0, 1e6, "assumed",
                                       "tension at the drum above which the slip clutch pays out")
    slip_gain_m_per_s_per_n: float = parameter(0.01, "m/s/N", 1e-5, 10.0, "assumed",
                                               "pay-out speed per newton above the limit")
    min_length_m: float = parameter(50.0, "m", 1.0, 1e5, "assumed",
                                    "shortest line: fully retracted")
    max_length_m: float = parameter(2000.0, "m", 1.0, 1e5, "assumed",
                                    "longest line: the drum's capacity")
    efficiency: float = parameter(0.9, "-", 0.1, 1.0, "assumed",
                                  "motor/generator efficiency, each way")


@dataclass(frozen=True)
class VehicleParams:
    """Everything the model needs: one section per physical part."""

    airframe: AirframeParams = field(default_factory=AirframeParams)
    rotor: RotorParams = field(default_factory=RotorParams)
    airfoil: AirfoilParams = field(default_factory=AirfoilParams)
    tether: TetherParams = field(default_factory=TetherParams)
    environment: EnvironmentParams = field(default_factory=EnvironmentParams)
    limits: LimitParams = field(default_factory=LimitParams)
    winch: WinchParams = field(default_factory=WinchParams)

    def __post_init__(self) -> None:
        check_consistency(self)


SECTIONS: dict[str, type] = {f.name: f.default_factory  # type: ignore[misc]
                             for f in fields(VehicleParams)}


def check_choice(section: str, name: str, value: Any, meta: Mapping[str, Any]) -> str:
    """value if it is one of meta's choices; else one line naming the field and the choices."""
    if not isinstance(value, str) or value not in meta["choices"]:
        raise ParameterError(f"[{section}] {name} = {value!r}: expected one of "
                             f"{', '.join(repr(c) for c in meta['choices'])}")
    return value


def check_value(section: str, name: str, value: Any, meta: Mapping[str, Any], kind: type) -> Any:
    """value as `kind` if it is a number within meta's range; else one line naming the field."""
    where = f"[{section}] {name}"
    if "choices" in meta:
        return check_choice(section, name, value, meta)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{where} = {value!r}: expected a number in {meta['unit']}")
    if kind is int and not float(value).is_integer():
        raise ParameterError(f"{where} = {value!r}: expected a whole number ({meta['unit']})")
    if not math.isfinite(value) or not meta["min"] <= value <= meta["max"]:
        raise ParameterError(f"{where} = {value!r} {meta['unit']} is out of range "
                             f"[{meta['min']:g}, {meta['max']:g}]")
    return kind(value)


def _build_section(section: str, values: Mapping[str, Any]):
    cls = SECTIONS[section]
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ParameterError(f"[{section}] unknown key {unknown[0]!r}; allowed: {', '.join(known)}")
    kwargs = {}
    for name, value in values.items():
        kind = int if isinstance(known[name].default, int) else float
        kwargs[name] = check_value(section, name, value, known[name].metadata, kind)
    return cls(**kwargs)


def check_consistency(params: VehicleParams) -> None:
    """Checks that involve more than one field, and every choice (however it was built)."""
    for section in SECTIONS:
        part = getattr(params, section)
        for f in fields(part):
            if "choices" in f.metadata:
                check_choice(section, f.name, getattr(part, f.name), f.metadata)
    e = params.environment
    if e.wind_profile == "log_law" and e.wind_reference_height_m <= e.wind_roughness_length_m:
        raise ParameterError(f"[environment] wind_reference_height_m = "
                             f"{e.wind_reference_height_m} m must exceed "
                             f"wind_roughness_length_m = {e.wind_roughness_length_m} m")
    a, r = params.airframe, params.rotor
    if r.tip_radius_m <= a.hub_radius_m:
        raise ParameterError(f"[rotor] tip_radius_m = {r.tip_radius_m} m must exceed "
                             f"[airframe] hub_radius_m = {a.hub_radius_m} m")
    adjacent_hub_distance = a.hub_spacing_m / math.sqrt(2.0)
    if 2.0 * r.tip_radius_m >= adjacent_hub_distance:
        raise ParameterError(f"[rotor] tip_radius_m = {r.tip_radius_m} m: adjacent rotors overlap "
                             f"(must be < {adjacent_hub_distance / 2:.3f} m for hub_spacing_m = "
                             f"{a.hub_spacing_m} m)")


def params_from_dict(data: Mapping[str, Any], base: VehicleParams | None = None) -> VehicleParams:
    """Overrides `base` (defaults if None) with a {section: {key: value}} mapping, validated."""
    base = base or VehicleParams()
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise ParameterError(f"unknown section [{unknown[0]}]; allowed: {', '.join(SECTIONS)}")
    changes = {}
    for section, values in data.items():
        if not isinstance(values, Mapping):
            raise ParameterError(f"[{section}] must be a table of key = value pairs")
        current = {f.name: getattr(getattr(base, section), f.name)
                   for f in fields(SECTIONS[section])}
        changes[section] = _build_section(section, {**current, **values})
    return replace(base, **changes)


def params_to_dict(params: VehicleParams) -> dict[str, dict[str, Any]]:
    """{section: {key: value}}: what params_from_dict reads back to the same parameters."""
    return {section: {f.name: getattr(getattr(params, section), f.name) for f in fields(cls)}
            for section, cls in SECTIONS.items()}


def load_params(path: str | Path) -> VehicleParams:
    """Reads a TOML parameter file; any section or key may be omitted (defaults apply)."""
    path = Path(path)
    if path.is_dir():
        raise ParameterError(f"parameter file {path} is a directory")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"parameter file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ParameterError(f"parameter file {path}: cannot read it "
                             f"({getattr(err, 'strerror', None) or err})") from None
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"{path}: not valid TOML ({err})") from None
    try:
        return params_from_dict(data)
    except ParameterError as err:
        raise ParameterError(f"{path}: {err}") from None


def describe_params() -> list[dict[str, Any]]:
    """One row per parameter (section, name, default, unit, range, source, doc)."""
    rows = []
    for section, cls in SECTIONS.items():
        for f in fields(cls):
            rows.append({"section": section, "name": f.name, "default": f.default, **f.metadata})
    return rows
