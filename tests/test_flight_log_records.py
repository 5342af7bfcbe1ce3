"""The log's decoded-message channels carry what the wire carried: for every message of the
dialect, each float field written by `wire_record` and `json_bytes` reads back to the frame's
float32 bit for bit (7 significant digits would not: two values in three change), a double
keeps its 17 digits, integers and text are pymavlink's, and NaN and infinities are null."""

from __future__ import annotations

import json
import math

import numpy as np

from gcs_tools.flight_log import json_bytes, json_safe, wire_record
from mavlink_io.endpoint import mavlink
from tests.dialect_messages import MESSAGES, random_message


def _decoded(msg):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    (decoded,) = mavlink.MAVLink(None).parse_buffer(msg.pack(mav))
    return decoded


def _fields_read_back(cls) -> list[str]:
    """The fields of cls whose logged value is not what the wire carried (10 random messages)."""
    rng = np.random.default_rng(cls.id)
    wrong = []
    for _ in range(10):
        wire = _decoded(random_message(cls, rng))
        logged = json.loads(json_bytes(wire_record(wire)))
        expected = wire.to_dict()
        del expected["mavpackettype"]
        if logged.keys() != expected.keys():
            return [f"{cls.msgname}: keys"]
        for name, kind in zip(cls.fieldnames, cls.fieldtypes):
            value, sent = logged[name], expected[name]
            if kind == "float":
                same = (np.array(value, dtype=np.float32).tobytes() ==
                        np.array(sent, dtype=np.float32).tobytes())
            else:
                same = value == sent
            if not same:
                wrong.append(f"{cls.msgname}.{name}")
    return wrong


def test_every_field_reads_back_as_the_wire_carried_it():
    assert [field for cls in MESSAGES for field in _fields_read_back(cls)] == []


def test_non_finite_floats_are_null_and_the_shortest_form_is_written():
    msg = _decoded(mavlink.MAVLink_attitude_message(1000, math.nan, math.inf, 0.1, -0.0,
                                                    1e-7, 16777217.0))
    text = json_bytes(wire_record(msg)).decode()
    assert '"roll":null' in text and '"pitch":null' in text and '"yaw":0.1,' in text
    assert '"yawspeed":16777216.0' in text  # the float32 the wire carried, not the double sent
    controls = _decoded(mavlink.MAVLink_hil_actuator_controls_message(
        5, [0.3, math.nan] + [0.0] * 14, 0, 0))
    assert json.loads(json_bytes(wire_record(controls)))["controls"][:3] == [0.3, None, 0.0]


def test_a_double_keeps_its_seventeen_digits():
    wheel = _decoded(mavlink.MAVLink_wheel_distance_message(1, 2, [0.1] + [0.0] * 15))
    assert json.loads(json_bytes(wire_record(wheel)))["distance"][0] == 0.1


def test_the_slow_path_writes_the_same_values():
    msg = _decoded(mavlink.MAVLink_attitude_message(1000, 0.1, math.nan, -1.234567, 0, 0, 0))
    record = wire_record(msg)
    assert json_safe(record) == json.loads(json_bytes(record))
    assert json.loads(json_bytes({**record, "raw": b"\x01\x02"}))["raw"] == [1, 2]
