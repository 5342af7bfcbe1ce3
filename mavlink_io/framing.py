"""MAVLink 2 frames, unsigned: pymavlink's bytes at half its cost.

pymavlink's `msg.pack(mav)` builds a header object, three bytearrays and a CRC object for
every frame: about 5 us here, twice what `frame` costs. The SITL packs a
HIL_SENSOR at every 4 ms step and the flight controller answers each one, so `frame` keeps
pymavlink's own payload (the message class's generated pack, which knows its field order,
arrays and strings) and does the framing itself: the payload's trailing zeros cut (never below
one byte), the 10-byte header, the CRC-16/MCRF4XX over header, payload and the message's
CRC_EXTRA. The bytes are pymavlink's, bit for bit (tests/test_framing.py checks every message
of the dialect), and the frame is left on the message as pymavlink leaves it. A signed link
keeps pymavlink's path: signing needs its state.
"""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")


def _payload_only(_mav, _crc_extra, payload, force_mavlink1=False):
    """Stands in for MAVLink_message._pack: the generated pack() hands it the payload."""
    return payload


def payload(msg) -> bytes:
    """msg's payload as pymavlink packs it, before the MAVLink 2 truncation."""
    msg._pack = _payload_only  # an instance attribute shadows the method for this one call
    try:
        return msg.pack(None)
    finally:
        del msg._pack


def _crc(data: bytes) -> int:
    if mavlink.mcrf4xx is not None:  # fastcrc's, which pymavlink found and uses itself
        return mavlink.mcrf4xx(data)
    return mavlink.x25crc(data).crc


def frame(msg, seq: int, system_id: int, component_id: int) -> bytes:
    """msg as an unsigned MAVLink 2 frame with this sequence number and source. Like
    pymavlink's pack it leaves the frame on msg: get_msgbuf(), get_header(), get_payload()
    and get_crc() then describe what was sent (the station logs its sent frames so)."""
    body = payload(msg).rstrip(b"\0") or b"\0"
    msg_id = msg.get_msgId()
    header = _HEADER.pack(mavlink.PROTOCOL_MARKER_V2, len(body), 0, 0, seq, system_id,
                          component_id, msg_id & 0xFFFF, msg_id >> 16)
    crc = _crc(header[1:] + body + bytes((msg.crc_extra,)))
    buf = b"".join((header, body, crc.to_bytes(2, "little")))
    msg._header = mavlink.MAVLink_header(msg_id, 0, 0, len(body), seq, system_id, component_id)
    msg._payload, msg._crc, msg._msgbuf = body, crc, bytearray(buf)
    return buf
