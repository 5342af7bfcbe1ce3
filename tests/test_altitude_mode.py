"""Altitude hold: the outer loop alone (bumpless start, beta_r within its bounds, the tension
limit, no wind-up at a bound), the autopilot's targets and modes, and the flight controller's
face in-process: SET_POSITION_TARGET_LOCAL_NED (z only) and MAV_CMD_DO_CHANGE_ALTITUDE select
the mode and set the target, POSITION_TARGET_LOCAL_NED echoes it, HEARTBEAT reports 2 << 16, a
target out of reach is flown at the nearest reachable altitude and said so, bad ones refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flight_controller import mode_protocol
from flight_controller.autopilot import Autopilot
from flight_controller.modes import ALTITUDE, BY_CUSTOM_MODE, Estimate, Target
from flight_controller.modes.altitude import (
    AltitudeGains,
    AltitudeState,
    beta_ceiling_deg,
    pitch_for_altitude,
)
from flight_controller.position_targets import Z_ONLY
from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports, mavlink

GAINS = AltitudeGains()


def _estimate(z=900.0, climb=0.0, beta_deg=4.5, tension=400.0):
    return Estimate(np.array([0.0, math.radians(beta_deg), 0.0]), np.array([400.0, 0.0, z]),
                    np.array([0.0, 0.0, climb]), tension)


def _beta_r(target_z, estimate, state=AltitudeState(4.5), gains=GAINS, dt=0.01):
    reference, state = pitch_for_altitude(Target((0.01, 0.0, -0.02), target_z), estimate,
                                          gains, state, dt)
    return math.degrees(reference[1]), state, reference


def test_on_target_the_reference_is_the_integrator_and_roll_yaw_are_the_stations():
    beta, state, reference = _beta_r(900.0, _estimate())
    assert beta == pytest.approx(4.5) and state.clipped == 0
    assert reference[0] == 0.01 and reference[2] == -0.02


def test_below_the_target_beta_r_rises_but_never_past_the_ceiling():
    beta, _, _ = _beta_r(905.0, _estimate())
    assert beta == pytest.approx(4.5 + 5 * GAINS.alt_kp)
    beta, state, _ = _beta_r(1200.0, _estimate())
    assert beta == GAINS.alt_beta_max_deg and state.clipped == 1
    assert state.beta_i_deg == 4.5  # no wind-up at the ceiling
    beta, state, _ = _beta_r(100.0, _estimate())
    assert beta == GAINS.alt_beta_min_deg and state.clipped == -1


def test_climbing_damps_and_the_integrator_integrates():
    assert _beta_r(900.0, _estimate(climb=1.0))[0] == pytest.approx(4.5 - GAINS.alt_kd)
    _, state, _ = _beta_r(901.0, _estimate(), dt=10.0)
    assert state.beta_i_deg == pytest.approx(4.5 + GAINS.alt_ki * 10.0)


def test_the_tension_limit_lowers_the_ceiling_below_the_present_pitch():
    assert beta_ceiling_deg(GAINS, 6.0, 1000.0) == GAINS.alt_beta_max_deg
    assert beta_ceiling_deg(GAINS, 6.0, math.nan) == GAINS.alt_beta_max_deg
    assert beta_ceiling_deg(GAINS, 6.0, GAINS.alt_tension_max_n + 250.0) == pytest.approx(5.0)
    beta, _, _ = _beta_r(1200.0, _estimate(beta_deg=6.0, tension=1750.0))
    assert beta == pytest.approx(5.0)


def test_the_autopilot_takes_over_bumplessly_and_holds_where_it_was_entered():
    autopilot = Autopilot(target_rad=(0.0, math.radians(4.7), 0.0))
    autopilot.set_mode("altitude")
    autopilot.update(_estimate(z=912.0))
    assert autopilot.altitude_target_m == 912.0
    assert math.degrees(autopilot.reference_rad[1]) == pytest.approx(4.7)
    assert autopilot.set_altitude_target(2000.0) == GAINS.alt_z_max_m  # out of reach
    autopilot.set_target((0.0, math.radians(5.0), 0.0))  # an attitude target: attitude mode
    assert autopilot.mode.name == "attitude" and math.isnan(autopilot.altitude_target_m)


def test_the_mode_is_registered_by_number_and_standard_mode():
    assert BY_CUSTOM_MODE[2 << 16] is ALTITUDE
    assert mode_protocol.mode_for_set_mode(2 << 16, 0) is ALTITUDE
    assert mode_protocol.mode_for_set_mode(2, 0) is ALTITUDE  # PX4's main mode, as MAVSDK
    assert mode_protocol.mode_for_standard(mavlink.MAV_STANDARD_MODE_ALTITUDE_HOLD) is ALTITUDE
    listed = {m.mode_name: m.custom_mode for m in mode_protocol.available_modes(0)}
    assert listed["ALTITUDE"] == 2 << 16


def test_gains_that_make_no_loop_are_refused():
    autopilot = Autopilot()
    assert not autopilot.set_gain("alt_beta_min_deg", 8.0)  # above the ceiling
    assert not autopilot.set_gain("alt_z_max_m", 50.0)  # below ALT_Z_MIN
    assert autopilot.set_gain("alt_kp", 0.3) and autopilot.gain("alt_kp") == 0.3


# --- the face, in-process ----------------------------------------------------------------------
@pytest.fixture()
def face():
    fc = FlightController(FcOptions(sitl_port=free_udp_ports(1)[0], gcs_ports=()))
    sent = []
    fc.face._send = sent.append
    fc.face.link.send = lambda msg, address=None: sent.append(msg)
    fc.face.statustext = lambda text: sent.append(text)
    yield fc, sent
    fc.close()


def _decoded(msg):
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mav))[0]


def _position_target(fc, z, mask=Z_ONLY, frame=mavlink.MAV_FRAME_LOCAL_NED):
    msg = fc.face.link.mav.set_position_target_local_ned_encode(0, 1, 1, frame, mask, 0, 0, z,
                                                                0, 0, 0, 0, 0, 0, 0, 0)
    fc.face.handle(_decoded(msg), ("127.0.0.1", 1))


def _command(fc, sent, number, *params):
    msg = fc.face.link.mav.command_long_encode(1, 1, number, 0, *params,
                                               *[0] * (7 - len(params)))
    fc.face.handle(_decoded(msg), ("127.0.0.1", 1))
    return next(m for m in reversed(sent) if getattr(m, "get_type", lambda: "")() ==
                "COMMAND_ACK").result


def _echoes(sent):
    return [m for m in sent if getattr(m, "get_type", lambda: "")() ==
            "POSITION_TARGET_LOCAL_NED"]


def test_a_z_only_position_target_selects_altitude_hold_and_is_echoed(face):
    fc, sent = face
    _position_target(fc, -900.0)
    assert fc.autopilot.mode is ALTITUDE and fc.autopilot.altitude_target_m == 900.0
    assert "FC: mode ALTITUDE" in sent
    echo = _echoes(sent)[-1]
    assert echo.z == -900.0 and echo.type_mask == Z_ONLY
    assert fc.face._build(mavlink.MAVLINK_MSG_ID_HEARTBEAT).custom_mode == 2 << 16
    assert fc.face._build(mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED).z == -900.0


def test_out_of_reach_is_flown_at_the_nearest_and_said(face):
    fc, sent = face
    _position_target(fc, -1500.0)
    assert fc.autopilot.altitude_target_m == GAINS.alt_z_max_m
    assert any("out of reach" in t for t in sent if isinstance(t, str))
    assert _echoes(sent)[-1].z == -GAINS.alt_z_max_m


def test_what_sets_no_z_or_is_not_local_ned_is_not_flown(face):
    fc, sent = face
    _position_target(fc, -900.0, mask=Z_ONLY | mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE)
    assert fc.autopilot.mode.name == "attitude"
    _position_target(fc, -900.0, frame=mavlink.MAV_FRAME_BODY_NED)
    assert fc.autopilot.mode.name == "attitude" and any("frame" in t for t in sent
                                                        if isinstance(t, str))
    _position_target(fc, math.nan)
    assert fc.autopilot.mode.name == "attitude"


def test_do_change_altitude_and_do_set_mode(face):
    fc, sent = face
    relative = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    assert _command(fc, sent, mavlink.MAV_CMD_DO_CHANGE_ALTITUDE, 910.0, relative) == \
        mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode is ALTITUDE and fc.autopilot.altitude_target_m == 910.0
    home_alt = fc.options.home[2]
    assert _command(fc, sent, mavlink.MAV_CMD_DO_CHANGE_ALTITUDE, home_alt + 905.0,
                    mavlink.MAV_FRAME_GLOBAL) == mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.altitude_target_m == pytest.approx(905.0)
    assert _command(fc, sent, mavlink.MAV_CMD_DO_CHANGE_ALTITUDE, 900.0,
                    mavlink.MAV_FRAME_BODY_FRD) == mavlink.MAV_RESULT_DENIED
    assert _command(fc, sent, mavlink.MAV_CMD_DO_SET_MODE, 1, 6 << 16) == \
        mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode.name == "attitude"
    assert fc.face._build(mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED) is None
    assert _command(fc, sent, mavlink.MAV_CMD_DO_SET_MODE, 1, 2 << 16) == \
        mavlink.MAV_RESULT_ACCEPTED
    assert fc.autopilot.mode is ALTITUDE and math.isnan(fc.autopilot.altitude_target_m)


def test_guided_waypoint_and_reposition_set_the_altitude_target(face):
    """ArduPilot's guided "fly to" (MISSION_ITEM_INT, current = 2) and DO_REPOSITION: their
    altitude is flown, the point is the tether's; a terrain frame is refused."""
    fc, sent = face
    mav, address = fc.face.link.mav, ("127.0.0.1", 1)
    relative = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    item = mav.mission_item_int_encode(1, 1, 0, relative, mavlink.MAV_CMD_NAV_WAYPOINT, 2, 0,
                                       0, 0, 0, 0, 286034000, -812001000, 915.0)
    fc.face.handle(_decoded(item), address)
    ack = next(m for m in reversed(sent) if getattr(m, "get_type", lambda: "")() ==
               "MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    assert fc.autopilot.mode is ALTITUDE and fc.autopilot.altitude_target_m == 915.0
    assert any("only the altitude is flown" in t for t in sent if isinstance(t, str))
    reposition = mav.command_int_encode(1, 1, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                        mavlink.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, 0,
                                        286034000, -812001000, 905.0)
    fc.face.handle(_decoded(reposition), address)
    assert fc.autopilot.altitude_target_m == 905.0
    terrain = mav.mission_item_int_encode(1, 1, 0, mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
                                          mavlink.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0, 0, 0,
                                          800.0)
    fc.face.handle(_decoded(terrain), address)
    ack = next(m for m in reversed(sent) if getattr(m, "get_type", lambda: "")() ==
               "MISSION_ACK")
    assert ack.type == mavlink.MAV_MISSION_ERROR and fc.autopilot.altitude_target_m == 905.0


# --- station keeping (position hold) ----------------------------------------------------------
def test_a_z_and_y_position_target_selects_position_hold_and_is_echoed(face):
    fc, sent = face
    _position_target(fc, -900.0, mask=Z_ONLY & ~mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE)
    assert fc.autopilot.mode.name == "position" and fc.autopilot.altitude_target_m == 900.0
    assert fc.autopilot.lateral_target_m == 0.0
    echo = _echoes(sent)[-1]
    assert (echo.z, echo.y) == (-900.0, 0.0)
    assert not echo.type_mask & mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
    assert fc.face._build(mavlink.MAVLINK_MSG_ID_HEARTBEAT).custom_mode == 3 << 16


def test_position_hold_rolls_toward_its_lateral_target():
    autopilot = Autopilot(target_rad=(0.0, math.radians(4.5), 0.0))
    autopilot.set_position_target(900.0, 10.0)  # 10 m toward +y: roll negative
    autopilot.update(_estimate(z=900.0))
    xi_r, beta_r, _ = autopilot.reference_rad
    assert xi_r < 0.0 and math.degrees(beta_r) == pytest.approx(4.5)
    autopilot.set_position_target(math.nan, -1000.0)  # far: the roll bound, altitude kept
    autopilot.update(_estimate(z=900.0))
    assert math.degrees(autopilot.reference_rad[0]) == pytest.approx(5.0)
    assert autopilot.altitude_target_m == 900.0


# --- maximum altitude --------------------------------------------------------------------------
def test_the_wind_is_read_from_the_maps_tension_and_the_top_follows_it():
    from flight_controller.modes.max_altitude import top_beta_deg, wind_from_tension
    assert wind_from_tension(4.5, 396.6) == pytest.approx(10.0)
    assert wind_from_tension(6.5, 1203.4) == pytest.approx(11.0)
    assert wind_from_tension(6.75, (1562.9 + 1747.9) / 2) == pytest.approx(12.0)
    assert wind_from_tension(4.5, 5000.0) == 12.0  # held to the map
    assert top_beta_deg(10.0) == pytest.approx(8.53) and top_beta_deg(12.0) == pytest.approx(6.48)


def test_maximum_altitude_moves_beta_r_at_its_rate_toward_the_top():
    autopilot = Autopilot(target_rad=(0.0, math.radians(4.5), 0.0))
    assert autopilot.set_mode("max_altitude")
    for _ in range(100):  # 1 s at 100 Hz
        autopilot.update(_estimate(z=876.5, beta_deg=4.5, tension=396.6))
    assert math.degrees(autopilot.reference_rad[1]) == pytest.approx(4.5 + 0.02, abs=1e-6)
    assert math.isnan(autopilot.altitude_target_m)  # no altitude target is flown
    assert BY_CUSTOM_MODE[4 << 16 | 3 << 24].name == "max_altitude"


def test_a_target_that_sets_more_than_is_flown_is_taken_for_its_z_and_said_once(face):
    fc, sent = face
    everything = 0  # x, y, z, velocities, accelerations, yaw: all set
    _position_target(fc, -905.0, mask=everything)
    _position_target(fc, -906.0, mask=everything)
    assert fc.autopilot.mode.name == "position" and fc.autopilot.altitude_target_m == 906.0
    assert sum("only z and y flown" in t for t in sent if isinstance(t, str)) == 1
