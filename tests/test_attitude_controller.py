"""The paper's braking PI law, branch by branch, with hand-computed numbers."""

import math

import numpy as np
import pytest

from flight_controller.attitude import AttitudeGains, GainError, Integrators, control

GAINS = AttitudeGains()
DEG = math.pi / 180.0


def _u(attitude_deg, reference_deg, integrators=Integrators(), dt=0.01):
    out = control(GAINS, integrators, np.radians(attitude_deg), np.radians(reference_deg), dt)
    return out.u, out


def test_paper_gains_are_the_defaults():
    assert (GAINS.kp_beta, GAINS.kp_xi, GAINS.kp_chi) == (100.0, 100.0, 25.0)
    assert (GAINS.ki_beta, GAINS.ki_xi, GAINS.ki_chi) == (2.0, 2.0, 2.0)
    assert (GAINS.u_min_nm, GAINS.u_max_nm) == (-1.0, 0.0)


def test_beta_above_reference_brakes_rotor_1():
    u, _ = _u([0, 5.1, 0], [0, 5.0, 0], Integrators(beta=-0.01))
    # 100 * (-0.1 deg) + 2 * (-0.01) = -0.174533 - 0.02
    np.testing.assert_allclose(u, [-0.1945329, 0, 0, 0], atol=1e-7)


def test_beta_below_reference_brakes_rotor_2():
    u, _ = _u([0, 4.9, 0], [0, 5.0, 0], Integrators(beta=0.001))
    np.testing.assert_allclose(u, [0, -0.1765329, 0, 0], atol=1e-7)


def test_xi_above_reference_brakes_rotor_3_and_below_rotor_4():
    u, _ = _u([0.2, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(u, [0, 0, -0.3490659, 0], atol=1e-7)
    u, _ = _u([-0.2, 0, 0], [0, 0, 0])
    np.testing.assert_allclose(u, [0, 0, 0, -0.3490659], atol=1e-7)


def test_negative_yaw_command_brakes_the_lateral_rotors():
    u, out = _u([0, 0, 0.5], [0, 0, 0])
    assert out.u_yaw == pytest.approx(-0.2181662, abs=1e-7)  # 25 * (-0.5 deg)
    np.testing.assert_allclose(u, [0, 0, -0.1090831, -0.1090831], atol=1e-7)


def test_positive_yaw_command_brakes_the_longitudinal_rotors():
    u, out = _u([0, 0, -0.5], [0, 0, 0])
    assert out.u_yaw == pytest.approx(0.2181662, abs=1e-7)
    np.testing.assert_allclose(u, [-0.1090831, -0.1090831, 0, 0], atol=1e-7)


def test_yaw_adds_to_the_pitch_and_roll_torques():
    u, _ = _u([0.1, 5.05, -0.2], [0, 5.0, 0])
    pitch = 100 * -0.05 * DEG
    yaw = 25 * 0.2 * DEG
    roll = 100 * -0.1 * DEG
    np.testing.assert_allclose(u, [pitch - yaw / 2, -yaw / 2, roll, 0], atol=1e-12)


def test_at_the_reference_both_brakes_are_released():
    u, _ = _u([0, 5.0, 0], [0, 5.0, 0], Integrators(beta=-0.1))
    np.testing.assert_array_equal(u, np.zeros(4))


def test_torques_stay_within_limits():
    u, _ = _u([3, 7, 0], [0, 5, 0])
    np.testing.assert_array_equal(u, [-1.0, 0, -1.0, 0])
    u, _ = _u([0, 5.1, 0], [0, 5, 0], Integrators(beta=0.5))  # braking would be positive
    np.testing.assert_array_equal(u, np.zeros(4))


def test_integrators_integrate_the_error():
    _, out = _u([0.1, 5.2, -0.3], [0, 5, 0], Integrators(beta=0.01, xi=0.0, chi=0.0), dt=0.5)
    assert out.integrators.beta == pytest.approx(0.01 - 0.2 * DEG * 0.5)
    assert out.integrators.xi == pytest.approx(-0.1 * DEG * 0.5)
    assert out.integrators.chi == pytest.approx(0.3 * DEG * 0.5)


def test_anti_windup_holds_a_pinned_integrator():
    pinned, out = _u([0, 7, 0], [0, 5, 0], Integrators(beta=-0.1), dt=1.0)
    assert pinned[0] == -1.0
    assert out.integrators.beta == -0.1  # held: integrating would only wind up
    free, out = _u([0, 5.001, 0], [0, 5, 0], Integrators(beta=-0.1), dt=1.0)
    assert free[0] > -1.0 and out.integrators.beta < -0.1


def test_integrator_never_exceeds_the_torque_span():
    integral_only = AttitudeGains(kp_beta=0.0)
    out = control(integral_only, Integrators(beta=0.4), np.radians([0, 4, 0]),
                  np.radians([0, 5, 0]), 100.0)
    assert out.u[1] == pytest.approx(-0.8)  # not pinned, so it integrates...
    assert integral_only.ki_beta * out.integrators.beta == pytest.approx(1.0)  # ...to the span


def test_inconsistent_limits_are_refused():
    with pytest.raises(GainError, match="u_min_nm = 0.0 must be below u_max_nm = -0.5"):
        AttitudeGains(u_min_nm=0.0, u_max_nm=-0.5)
