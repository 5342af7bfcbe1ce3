"""SITL and flight controller as real processes in lockstep, with a ground station written here
on the flight controller's MAVSDK port: the EKF flies the vehicle and SET_ATTITUDE_TARGET moves
the pitch reference."""

import json
import math

import numpy as np
import pytest

from mavlink_io import conventions
from mavlink_io.endpoint import mavlink
from tests.sitl_harness import finish, free_ports, start_fc, start_sitl
from tests.station import Station

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier
UNSUPPORTED_COMMAND = mavlink.MAV_CMD_WAYPOINT_USER_1  # 31000: a command the vehicle does not take
REAL32 = mavlink.MAV_PARAM_TYPE_REAL32


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("chain")
    hil, truth = free_ports(2)
    gcs = Station()
    fc = start_fc(hil, "--gcs-port", str(gcs.port), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--stats", str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "4", "--duration", "60", "--stats",
                      str(tmp / "sitl.json"))
    heartbeat = gcs.wait_message("HEARTBEAT", timeout=30)
    q = conventions.quaternion_from_euler(0.0, math.radians(5.0), 0.0)
    gcs.send(gcs.mav.set_attitude_target_encode(0, 1, 1, 0, [float(c) for c in q], 0, 0, 0, 0))
    target = gcs.wait_message("ATTITUDE_TARGET", lambda m: abs(
        conventions.euler_from_quaternion(m.q)[1] - math.radians(5.0)) < 1e-6, 10)
    gcs.send(gcs.mav.set_attitude_target_encode(0, 1, 1, 0, [0.0, 0.0, 0.0, 0.0], 0, 0, 0, 0))
    gcs.wait_message("STATUSTEXT", lambda m: "refused" in m.text, 10)  # raises if absent
    gcs.send(gcs.mav.command_long_encode(1, 1, UNSUPPORTED_COMMAND, 0, 0, 0, 0, 0, 0, 0, 0))
    ack = gcs.wait_message("COMMAND_ACK", timeout=10)
    attitude = gcs.wait_message("ATTITUDE", timeout=10)
    gcs.send(gcs.mav.param_request_list_encode(1, 1))
    listed = gcs.wait_message("PARAM_VALUE", timeout=10)
    gcs.send(gcs.mav.param_set_encode(1, 1, b"KP_BETA", 90.0, REAL32))
    accepted = gcs.wait_message("PARAM_VALUE", lambda m: m.param_id == "KP_BETA"
                                and m.param_value == 90.0, 10)
    gcs.send(gcs.mav.param_set_encode(1, 1, b"KP_BETA", -5.0, REAL32))
    refused = gcs.wait_message("PARAM_VALUE", lambda m: m.param_id == "KP_BETA", 10)
    gcs.send(gcs.mav.param_request_read_encode(1, 1, b"", 3))  # QGC's re-reads
    by_index = gcs.wait_message("PARAM_VALUE", lambda m: m.param_index == 3, 10)
    gcs.send(gcs.mav.param_request_read_encode(1, 1, b"KI_CHI", -1))
    by_name = gcs.wait_message("PARAM_VALUE", lambda m: m.param_id == "KI_CHI", 10)
    gcs.send(gcs.mav.mission_request_list_encode(1, 1, 0))
    missions = gcs.wait_message("MISSION_COUNT", timeout=10)
    gcs.send(gcs.mav.ping_encode(123, 7, 0, 0))
    ping = gcs.wait_message("PING", timeout=10)
    gcs.send(gcs.mav.command_long_encode(1, 1, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
                                        mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0))
    version = gcs.wait_message("AUTOPILOT_VERSION", timeout=10)
    gcs.send(gcs.mav.file_transfer_protocol_encode(0, 1, 1, [1, 0, 0, 3] + [0] * 247))
    ftp = gcs.wait_message("FILE_TRANSFER_PROTOCOL", timeout=10)
    position = gcs.wait_message("GLOBAL_POSITION_INT", timeout=10)
    code_sitl, err_sitl = finish(sitl, timeout=300)
    code_fc, err_fc = finish(fc, timeout=60)
    gcs.close()
    assert code_sitl == 0, err_sitl
    assert code_fc == 0, err_fc
    return {"heartbeat": heartbeat, "target": target, "ack": ack, "attitude": attitude,
            "listed": listed, "accepted": accepted, "refused": refused, "missions": missions,
            "by_index": by_index, "by_name": by_name,
            "ping": ping, "version": version, "ftp": ftp, "position": position,
            "sitl": json.loads((tmp / "sitl.json").read_text()),
            "fc": json.loads((tmp / "fc.json").read_text())}


def test_flight_controller_identity(chain):
    hb = chain["heartbeat"]
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.type == 17 and hb.autopilot == 0  # MAV_TYPE_KITE, MAV_AUTOPILOT_GENERIC
    assert hb.custom_mode == 6 << 16 and hb.base_mode & 128  # offboard, armed


def test_lockstep_chain_flies_on_the_estimate(chain):
    sitl, fc = chain["sitl"], chain["fc"]
    assert sitl["lockstep_steps"] == sitl["steps"] == 15000 and sitl["lockstep_losses"] == 0
    truth = np.degrees(sitl["final_state"][3:6])
    estimate = np.array(conventions.model_from_euler(*np.radians(fc["euler_deg"])))
    np.testing.assert_allclose(np.degrees(estimate), truth, atol=0.15)
    assert abs(truth[0]) < 0.5 and abs(truth[2]) < 0.5


def test_set_attitude_target_moves_beta_r(chain):
    assert chain["fc"]["reference_deg"][1] == pytest.approx(5.0, abs=1e-6)
    assert np.degrees(chain["sitl"]["final_state"][4]) > 4.55  # on its way up from 4.5


def test_unsupported_command_is_acknowledged_as_such(chain):
    ack = chain["ack"]
    assert ack.command == UNSUPPORTED_COMMAND and ack.result == mavlink.MAV_RESULT_UNSUPPORTED


def test_parameter_protocol_sets_and_refuses(chain):
    assert chain["listed"].param_count == 36  # 32 own, the SITL's 4 relayed (SIM_*)
    assert chain["accepted"].param_value == 90.0
    assert chain["refused"].param_value == 90.0  # -5 is out of range: unchanged


def test_mission_count_zero_and_ping(chain):
    assert chain["missions"].count == 0
    assert chain["ping"].seq == 7 and chain["ping"].time_usec == 123


def test_autopilot_version_on_request_and_ftp_refused(chain):
    assert chain["version"].capabilities & 0x2000  # MAV_PROTOCOL_CAPABILITY_MAVLINK2
    payload = bytes(chain["ftp"].payload)
    assert payload[3] == 129 and payload[5] == 3  # NAK of the request's opcode


def test_global_position_from_the_estimate(chain):
    pos = chain["position"]
    assert pos.relative_alt > 800_000  # mm: the vehicle flies ~900 m up


def test_parameter_re_reads_by_index_and_by_name(chain):
    """QGroundControl re-reads missing parameters one by one after the list."""
    assert chain["by_index"].param_id == "KI_XI" and chain["by_index"].param_count == 36
    assert chain["by_name"].param_index == 5 and chain["by_name"].param_value == 2.0
