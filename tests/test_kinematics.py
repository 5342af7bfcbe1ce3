"""Frame conventions of docs/model.md §1, each a consequence of the paper's rotation matrices."""

import math

import numpy as np
import pytest

from sitl.model import layout
from sitl.model.kinematics import (
    blade_axes,
    frame_angular,
    frame_rotation,
    rotation_and_body_rate,
)
from sitl.model.packing import hub_positions


def _axes(xi=0.0, beta=0.0, chi=0.0):
    return np.array(frame_rotation(xi, beta, chi))  # rows x2, y2, z2 in inertial coordinates


def test_rotation_is_orthonormal_and_proper(rng):
    for xi, beta, chi in rng.uniform(-3, 3, (20, 3)):
        c = _axes(xi, beta, chi)
        np.testing.assert_allclose(c @ c.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(c) == pytest.approx(1.0)


def test_matches_the_papers_matrices():
    xi, beta, chi = 0.3, -0.2, 1.1
    rx = np.array([[1, 0, 0], [0, math.cos(xi), math.sin(xi)], [0, -math.sin(xi), math.cos(xi)]])
    ry = np.array([[math.cos(beta), 0, -math.sin(beta)], [0, 1, 0],
                   [math.sin(beta), 0, math.cos(beta)]])
    rz = np.array([[math.cos(chi), math.sin(chi), 0], [-math.sin(chi), math.cos(chi), 0],
                   [0, 0, 1]])
    np.testing.assert_allclose(_axes(xi, beta, chi), rx @ ry @ rz, atol=1e-15)


def test_the_truth_records_attitude_is_frame_angular_bit_for_bit(rng):
    """The one-array form the truth record takes: C_f row by row, then C_f omega_f (the rate in
    frame axes), the same bits as NumPy on frame_angular's tuples."""
    for _ in range(50):
        q, qd = rng.uniform(-3, 3, layout.N_Q), rng.normal(0, 2, layout.N_Q)
        rows, _, omega, _ = frame_angular(q, qd)
        c_f = np.array(rows)
        packed = rotation_and_body_rate(q, qd)
        np.testing.assert_array_equal(packed[:9].reshape(3, 3), c_f)
        np.testing.assert_array_equal(packed[9:], c_f @ np.array(omega))


def test_positive_beta_tilts_rotor_axes_downwind_and_raises_the_nose():
    x2, _, z2 = _axes(beta=math.radians(5))
    assert z2[0] > 0.0  # the wind (+X) flows up through the discs
    nose = -x2  # the upwind end, where rotor A sits
    assert nose[2] > 0.0


def test_positive_xi_raises_the_plus_y2_end():
    assert _axes(xi=0.1)[1][2] > 0.0


def test_positive_chi_turns_counter_clockwise_from_above():
    x2 = _axes(chi=0.1)[0]
    assert x2[1] > 0.0 and x2[0] > 0.0


def test_hub_layout():
    hubs = hub_positions(11.754, 0.03048)
    assert hubs[0, 0] < 0 and hubs[1, 0] > 0 and hubs[2, 1] > 0 and hubs[3, 1] < 0
    assert np.linalg.norm(hubs[0] - hubs[1]) == pytest.approx(11.754)


def test_positive_flap_raises_the_blade():
    c = frame_rotation(0.0, 0.0, 0.0)
    for azimuth in np.linspace(0, 2 * math.pi, 7):
        e_a, y_a, e_b, z_b = (np.array(v) for v in blade_axes(c, azimuth, 0.1))
        assert e_b[2] == pytest.approx(math.sin(0.1))
        np.testing.assert_allclose(np.cross(e_b, y_a), z_b, atol=1e-15)  # right-handed blade
        assert e_a @ np.array([math.cos(azimuth), math.sin(azimuth), 0]) == pytest.approx(1.0)


def test_coordinate_names_follow_the_paper():
    names = layout.coordinate_names()
    assert len(names) == 26 and len(layout.state_names()) == 52
    assert names[:7] == ["x_c", "y_c", "z_c", "xi", "beta", "chi", "psi_1"]
    assert names[7:11] == ["theta_A1", "theta_A2", "theta_A3", "theta_A4"]
    assert names[layout.psi_index(3)] == "psi_4" and names[-1] == "theta_E4"
    assert names[layout.theta_index(2, 0)] == "theta_D1"
