"""The aerodynamic options of the fidelity study (docs/fidelity.md): off by default, and each
what its formula says when on."""

import math
from dataclasses import replace

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.aerodynamics import drees_coefficients, tip_loss_weights
from sitl.model.equilibrium import solve_equilibrium
from sitl.model.model import Model
from sitl.model.packing import wind_vector
from sitl.model.params import VehicleParams


def _with(section, **changes):
    base = VehicleParams()
    return replace(base, **{section: replace(getattr(base, section), **changes)})


def _state():
    x = np.zeros(layout.N_X)
    x[layout.Z_C], x[layout.BETA] = 900.0, math.radians(5.0)
    x[layout.PSI_DOT] = layout.SPIN_SIGN * 15.0
    x[layout.N_Q:layout.N_Q + 3] = [0.4, -0.2, 0.1]  # C moving
    return x


@pytest.mark.slow
def test_frame_drag_is_half_rho_cds_w_squared_at_c(model):
    dragged = Model(_with("airframe", parasite_drag_area_m2=0.5))
    x, u, wind = _state(), np.zeros(4), wind_vector(10.0, 20.0)
    delta = (dragged.generalized_forces(x, u, wind)["aero"]
             - model.generalized_forces(x, u, wind)["aero"])
    w = wind - x[layout.N_Q:layout.N_Q + 3]
    np.testing.assert_allclose(delta[:3], 0.5 * 1.225 * 0.5 * np.linalg.norm(w) * w, rtol=1e-12)
    assert np.abs(delta[3:]).max() < 1e-12  # at C: no moment, nothing on the rotors


def test_tip_loss_keeps_lift_inboard_of_the_effective_radius():
    model = Model(_with("rotor", tip_loss_factor=0.95))
    k = model.packed
    weights = tip_loss_weights(k.elem_s, k.p)
    width = 2.0 * k.elem_s[0]
    inner = VehicleParams().airframe.hub_radius_m + k.elem_s - 0.5 * width
    expected = np.clip((0.95 * 3.048 - inner) / width, 0.0, 1.0)
    np.testing.assert_allclose(weights, expected, rtol=1e-14)
    assert weights[0] == 1.0 and 0.0 < weights[-1] < 1.0
    assert np.all(tip_loss_weights(k.elem_s, Model().packed.p) == 1.0)


def test_root_cutout_removes_the_inboard_span(model):
    cut = Model(_with("rotor", root_cutout_fraction=0.2)).packed
    assert cut.elem_ds.sum() == pytest.approx(3.048 * 0.8, rel=1e-12)
    np.testing.assert_array_equal(cut.elem_s, model.packed.elem_s)
    assert cut.elem_ds[0] == 0.0 and cut.elem_ds[-1] == model.packed.elem_ds[-1]


def test_options_change_the_loads_only_when_set(model):
    x, u, wind = _state(), np.zeros(4), wind_vector(10.0, 0.0)
    base = model.derivative(0.0, x, u, wind)
    for section, change in (("rotor", {"tip_loss_factor": 0.97}),
                            ("rotor", {"root_cutout_fraction": 0.15}),
                            ("rotor", {"inflow_model": "drees"})):
        assert np.abs(Model(_with(section, **change)).derivative(0.0, x, u, wind)
                      - base).max() > 1e-3


def test_drees_coefficients_are_drees_formulas_with_the_skew_from_the_wakes_side():
    tip = 15.0 * 3.048
    for mu, lam in ((0.21, -0.02), (0.3, 0.05), (0.1, -0.3)):
        chi = math.atan2(mu, abs(lam))
        k_x, k_y = drees_coefficients(mu * tip, -lam * tip, 0.0, tip)  # lambda = -V_perp here
        assert k_x == pytest.approx(4 / 3 * (1 - math.cos(chi) - 1.8 * mu**2) / math.sin(chi))
        assert k_y == pytest.approx(-2 * mu)
        assert drees_coefficients(mu * tip, lam * tip, 0.0, tip)[0] == pytest.approx(k_x)
    edgewise = drees_coefficients(0.2 * tip, 0.0, 0.0, tip)[0]  # chi = 90 deg
    assert edgewise == pytest.approx(4 / 3 * (1 - 1.8 * 0.04))
    assert abs(drees_coefficients(1e-6 * tip, -0.02 * tip, 0.0, tip)[0]) < 1e-3  # -> 0 at mu 0


@pytest.mark.slow
def test_drees_inflow_keeps_the_lateral_symmetry_and_changes_mu_a_little():
    """Rotors D and E are mirror images (they spin opposite ways): under Drees' lateral term
    (k_y sin psi, psi in each rotor's own sense of rotation) their steady brakes stay equal
    and the vehicle stays on the downwind line, as with uniform inflow."""
    drees = solve_equilibrium(_with("rotor", inflow_model="drees"), 5.0)
    uniform = solve_equilibrium(VehicleParams(), 5.0)
    assert drees.converged
    u = drees.steady.u_nm
    assert u[2] == pytest.approx(u[3], abs=1e-4) and abs(drees.steady.side_force_n) < 0.1
    assert np.mean(drees.steady.mu) == pytest.approx(np.mean(uniform.steady.mu), abs=0.01)
