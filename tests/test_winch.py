"""The ground winch (sitl/model/winch.py) and the tether it reels: limits, actions, faults and
the energy it makes, against hand-worked figures; the catenary at a moving length against
MoorPy and against its own stored energy (winch work + vehicle work = change of the tether's
potential)."""

import math

import numpy as np
import pytest
from moorpy.Catenary import catenary as moorpy_catenary

from sitl.model import winch
from sitl.model.model import Model
from sitl.model.params import VehicleParams, WinchParams, params_from_dict
from sitl.model.states import representative_state
from sitl.model.tether import catenary_hv, catenary_profile

P = WinchParams()  # 2 m/s, 0.5 m/s^2, limit 1500 N, efficiency 0.9
DT = 0.004


def run(state, seconds, tension_n=300.0, params=P):
    for _ in range(round(seconds / DT)):
        state = winch.step(state, params, tension_n, DT)
    return state


def test_rate_control_ramps_at_the_acceleration_limit_then_holds_the_rate():
    s = winch.command(winch.initial(1000.0), P, "rate", rate_m_s=1.0)
    s = run(s, 1.0)
    assert s.speed_m_s == pytest.approx(0.5)  # 0.5 m/s^2 for 1 s
    s = run(s, 3.0)
    assert s.speed_m_s == pytest.approx(1.0)
    # 1 s ramp to 0.5 and 1 s more to 1.0 (1 m paid out), then 2 s at 1 m/s
    assert s.length_m == pytest.approx(1003.0, abs=0.01)
    too_fast = winch.command(s, P, "rate", rate_m_s=-50.0)
    assert too_fast.rate_m_s == -P.max_speed_m_per_s


def test_relative_length_stops_exactly_at_the_target_without_overshoot():
    s = winch.command(winch.initial(1000.0), P, "relative_length", length_m=-20.0, rate_m_s=1.0)
    lengths = []
    for _ in range(round(30.0 / DT)):
        s = winch.step(s, P, 300.0, DT)
        lengths.append(s.length_m)
    assert min(lengths) == pytest.approx(980.0, abs=1e-9)
    assert s.length_m == 980.0 and s.speed_m_s == 0.0
    assert max(abs(np.diff(lengths))) <= 1.0 * DT + 1e-12  # never faster than asked


def test_lock_brakes_at_the_acceleration_limit_and_relaxed_pays_out_under_tension():
    moving = run(winch.command(winch.initial(1000.0), P, "rate", rate_m_s=2.0), 5.0)
    locked = run(winch.command(moving, P, "lock"), 2.0)
    assert locked.speed_m_s == pytest.approx(1.0)  # 2 m/s less 0.5 m/s^2 x 2 s
    assert run(locked, 3.0).speed_m_s == 0.0
    relaxed = winch.command(winch.initial(1000.0), P, "relaxed")
    assert run(relaxed, 10.0).speed_m_s == P.max_speed_m_per_s
    assert run(relaxed, 10.0, tension_n=0.0).length_m == 1000.0  # nothing pulls


def test_above_the_tension_limit_the_clutch_slips_in_proportion():
    s = run(winch.initial(1000.0), 10.0, tension_n=P.tension_limit_n + 50.0)
    assert s.slipping and s.speed_m_s == pytest.approx(P.slip_gain_m_per_s_per_n * 50.0)
    reeling_in = winch.command(winch.initial(1000.0), P, "rate", rate_m_s=-1.0)
    assert run(reeling_in, 10.0, tension_n=P.tension_limit_n + 50.0).speed_m_s > 0.0


def test_energy_is_the_integral_of_tension_times_speed_and_the_generator_loses_a_tenth():
    s = run(winch.command(winch.initial(1000.0), P, "rate", rate_m_s=1.0), 10.0)
    paid_out = s.length_m - 1000.0  # 9 m: 1 m during the 2 s ramp, 8 m at 1 m/s
    assert paid_out == pytest.approx(9.0, abs=0.01)
    assert s.energy_j == pytest.approx(300.0 * paid_out, rel=1e-9)
    assert s.electrical_energy_j == pytest.approx(0.9 * s.energy_j)
    back = run(winch.command(winch.initial(1000.0), P, "rate", rate_m_s=-1.0), 10.0)
    assert back.energy_j == pytest.approx(-300.0 * 9.0, rel=1e-3)  # motoring: negative
    assert back.electrical_energy_j == pytest.approx(back.energy_j / 0.9)  # takes 1 / 0.9


def test_snag_holds_the_length_and_runaway_pays_out_whatever_is_commanded():
    s = winch.command(winch.initial(1000.0), P, "rate", rate_m_s=1.0)
    snagged = s._replace(snagged=True)
    assert run(snagged, 5.0).length_m == 1000.0
    runaway = winch.command(s, P, "lock")._replace(runaway=True)
    assert run(runaway, 10.0).speed_m_s == P.max_speed_m_per_s


def test_after_a_runaway_the_length_control_reels_back_without_a_jump():
    s = winch.command(winch.initial(1000.0), P, "relative_length", length_m=5.0, rate_m_s=1.0)
    s = run(s._replace(runaway=True), 10.0)  # well past the target: 1000 + 16 m
    before = s.length_m
    s = winch.step(s._replace(runaway=False), P, 300.0, DT)
    assert abs(s.length_m - before) <= P.max_speed_m_per_s * DT  # no jump to the target
    s = run(s, 60.0)
    assert s.length_m == 1005.0 and s.speed_m_s == 0.0


def test_the_slip_clutch_acts_at_once_not_at_the_motors_acceleration():
    s = winch.command(winch.initial(1000.0), P, "rate", rate_m_s=-1.0)
    s = run(s, 4.0)  # reeling in at 1 m/s
    s = winch.step(s, P, P.tension_limit_n + 100.0, DT)
    assert s.speed_m_s == pytest.approx(P.slip_gain_m_per_s_per_n * 100.0)


def test_the_drum_ends_stop_the_line_and_bad_targets_name_the_range():
    short = winch.command(winch.initial(P.min_length_m + 1.0), P, "rate", rate_m_s=-2.0)
    assert run(short, 10.0).length_m == pytest.approx(P.min_length_m, abs=0.01)
    with pytest.raises(ValueError, match=r"2100.0 m is out of range \[50, 2000\] m"):
        winch.command(winch.initial(1000.0), P, "relative_length", length_m=1100.0)
    with pytest.raises(ValueError, match="one of relaxed, relative_length, rate, lock"):
        winch.command(winch.initial(1000.0), P, "deliver")


def test_drum_tension_is_the_anchor_end_of_the_catenary():
    w = 0.022 * 9.81
    assert winch.drum_tension(150.0, 480.0, 1000.0, w) == pytest.approx(
        math.hypot(150.0, 480.0 - w * 1000.0))
    assert winch.drum_tension(150.0, 100.0, 1000.0, w) == 150.0  # touchdown: H alone


def test_a_model_with_a_reeled_tether_is_the_model_built_with_that_length():
    x = representative_state()
    u, wind = np.array([-0.4, 0.0, -0.2, -0.2]), np.array([10.0, 0.0, 0.0])
    reeled = Model(VehicleParams()).with_tether(1100.0)
    built = Model(params_from_dict({"tether": {"length_m": 1100.0}}))
    assert np.array_equal(reeled.evaluate(x, u, wind)[0], built.evaluate(x, u, wind)[0])
    free = Model(VehicleParams()).with_tether(1000.0, attached=False)
    assert not np.any(free.generalized_forces(x, u, wind)["tether"])
    assert free.tether_length_m == 1000.0 and not free.tether_attached


# --- the catenary at a moving length --------------------------------------------------------
W, EA = 0.022 * 9.81, 4.17e6
REEL_OUT_PATH = [(393.4 + 1.075 * k, 917.4 + 0.843 * k, 1000.0 + k) for k in range(0, 201, 25)]


@pytest.mark.parametrize("l_p, z_c, length", REEL_OUT_PATH)
def test_reeled_catenary_matches_moorpy(l_p, z_c, length):
    h, v, _ = catenary_hv(l_p, z_c, length, W, EA)
    f_ah, f_av, f_bh, f_bv, info = moorpy_catenary(l_p, z_c, length, EA, W, CB=0, Tol=1e-10,
                                                   MaxIter=200)
    assert info["ProfileType"] == 1  # suspended, as at the equilibria
    assert (h, v) == pytest.approx((-f_bh, -f_bv), rel=1e-6)
    assert winch.drum_tension(h, v, length, W) == pytest.approx(math.hypot(f_ah, f_av), rel=1e-6)


def potential_energy(l_p, z_c, length, n=4001):
    """Gravity plus strain energy of the tether, J, by the trapezoid rule along its length."""
    h, v, _ = catenary_hv(l_p, z_c, length, W, EA)
    _, z = catenary_profile(l_p, z_c, length, W, EA, n_points=n)
    s = np.linspace(0.0, length, n)
    tension = np.hypot(h, v - W * (length - s))
    return np.trapezoid(W * z + tension**2 / (2.0 * EA), s)


def test_winch_work_plus_vehicle_work_is_the_change_of_the_tethers_stored_energy():
    """Along the reel-out path: the vehicle's work on the tether (H dl_p + V dz_c, the force it
    resists) less the energy the drum takes (T_a (1 + T_a / 2EA) per metre paid out: the drum's
    T_a v of sitl/model/winch.py to 1e-4, the line's strain) is the tether's potential change."""
    path = np.linspace(REEL_OUT_PATH[0], REEL_OUT_PATH[-1], 201)
    work = 0.0
    for a, b in zip(path[:-1], path[1:]):
        mid = 0.5 * (a + b)
        h, v, _ = catenary_hv(*mid, W, EA)
        t_a = winch.drum_tension(h, v, mid[2], W)
        work += h * (b[0] - a[0]) + v * (b[1] - a[1]) - t_a * (1 + t_a / (2 * EA)) * (b[2] - a[2])
    change = potential_energy(*path[-1]) - potential_energy(*path[0])
    assert work == pytest.approx(change, rel=1e-4, abs=50.0)
    assert abs(change) > 1e4  # the comparison is not of two small numbers
