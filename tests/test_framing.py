"""mavlink_io.framing builds pymavlink's frames, bit for bit, for every message of the dialect:
random values of each field's type and length, the all-zero payload (truncated to one byte),
sequence numbers and sources across their ranges; a signed link keeps pymavlink's path."""

from __future__ import annotations

import numpy as np

from mavlink_io.endpoint import mavlink, pack_in_sequence
from mavlink_io.framing import frame
from tests.dialect_messages import MESSAGES, random_message


def _left_on(msg) -> tuple:
    """What a packed message says of the frame it went out in."""
    h = msg.get_header()
    return (bytes(msg.get_msgbuf()), bytes(msg.get_payload()), msg.get_crc(), h.msgId, h.mlen,
            h.seq, h.srcSystem, h.srcComponent, h.incompat_flags, h.compat_flags,
            msg.get_seq(), msg.get_srcSystem(), msg.get_srcComponent())


def _frames_as_pymavlink(cls) -> bool:
    rng = np.random.default_rng(cls.id)
    mav = mavlink.MAVLink(None)
    for i in range(20):
        msg = random_message(cls, rng, zero=i == 0)
        mav.seq, mav.srcSystem, mav.srcComponent = (int(v) for v in rng.integers(0, 256, 3))
        ours = frame(msg, mav.seq, mav.srcSystem, mav.srcComponent), _left_on(msg)
        if ours != (msg.pack(mav), _left_on(msg)):
            return False
    return True


def test_every_message_frames_as_pymavlink_packs_it():
    """The same bytes, and the same frame left on the message (get_msgbuf, the header)."""
    assert len(MESSAGES) > 200
    assert [cls.msgname for cls in MESSAGES if not _frames_as_pymavlink(cls)] == []


def test_the_all_zero_payload_keeps_one_byte():
    msg = mavlink.MAVLink_heartbeat_message(0, 0, 0, 0, 0, 0)
    buf = frame(msg, 7, 1, 1)
    assert buf[1] == 1 and len(buf) == 10 + 1 + 2


def test_pack_in_sequence_numbers_each_frame_and_wraps():
    mav = mavlink.MAVLink(None, srcSystem=3, srcComponent=4)
    mav.seq = 254
    msg = mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                               mavlink.MAV_STATE_ACTIVE)
    seqs = [pack_in_sequence(mav, msg)[4] for _ in range(4)]
    assert seqs == [254, 255, 0, 1] and mav.seq == 2
    parser = mavlink.MAVLink(None)
    decoded = parser.parse_buffer(pack_in_sequence(mav, msg))
    assert [(m.get_srcSystem(), m.get_srcComponent(), m.get_seq()) for m in decoded] == [(3, 4, 2)]


def test_a_signed_link_is_framed_by_pymavlink_with_its_signature():
    key = bytes(range(32))
    ours, theirs = (mavlink.MAVLink(None, srcSystem=1, srcComponent=1) for _ in range(2))
    for mav in (ours, theirs):
        mav.signing.secret_key, mav.signing.sign_outgoing = key, True
        mav.signing.link_id, mav.signing.timestamp = 2, 123456
    msg = ours.attitude_encode(1000, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
    signed = pack_in_sequence(ours, msg)
    assert signed == msg.pack(theirs)
    assert signed[2] & mavlink.MAVLINK_IFLAG_SIGNED and len(signed) == len(frame(msg, 0, 1, 1)) + 13
