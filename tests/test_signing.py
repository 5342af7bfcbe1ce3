"""MAVLink 2 signing on the ground-station link: a station with the key commands the vehicle;
unsigned, wrongly signed and replayed commands change nothing and are counted; heartbeats pass.
The flight controller runs as a real process; the stations are real UDP sockets."""

from __future__ import annotations

import hashlib
import json
import time

import pytest

from mavlink_io import signing
from mavlink_io.endpoint import mavlink, mavlink_text
from tests.sitl_harness import finish, free_ports, start_fc
from tests.station import Station

PASSPHRASE = "tethered autogyro"


def test_key_files(tmp_path):
    hexed = tmp_path / "hex.key"
    hexed.write_text("ab" * 32 + "\n")
    assert signing.load_key(hexed) == bytes([0xAB]) * 32
    phrase = tmp_path / "phrase.key"
    phrase.write_text(PASSPHRASE)
    assert signing.load_key(phrase) == hashlib.sha256(PASSPHRASE.encode()).digest()
    empty = tmp_path / "empty.key"
    empty.write_text("  \n")
    with pytest.raises(signing.SigningKeyError, match="empty"):
        signing.load_key(empty)
    with pytest.raises(signing.SigningKeyError, match="cannot read"):
        signing.load_key(tmp_path / "missing.key")


def _param_set(station, value: float) -> bytes:
    return station.send(station.mav.param_set_encode(1, 1, b"KP_BETA", value, 9))


def _kp(station) -> float | None:
    station.send(station.mav.param_request_read_encode(1, 1, b"KP_BETA", -1))
    reply = station.maybe_message("PARAM_VALUE", lambda m: mavlink_text(m.param_id) == "KP_BETA",
                                  3)
    return None if reply is None else reply.param_value


@pytest.mark.reliability
def test_signed_link_refuses_the_unsigned_the_wrong_and_the_replayed(tmp_path, reliability):
    key_file = tmp_path / "gcs.key"
    key_file.write_text(PASSPHRASE)
    key = signing.load_key(key_file)
    good, unsigned, wrong = [Station(signing_key=k) for k in (key, None, b"\x01" * 32)]
    hil, = free_ports(1)
    stats = tmp_path / "fc.json"
    ports = [a for s in (good, unsigned, wrong) for a in ("--gcs-port", str(s.port))]
    fc = start_fc(hil, *ports, "--signing-key", str(key_file), "--stats", str(stats))
    try:
        for station in (good, unsigned, wrong):  # the vehicle is visible to all
            assert station.maybe_message("HEARTBEAT", timeout=10) is not None
        assert _kp(good) == 100.0
        captured = _param_set(good, 70.0)
        assert good.maybe_message("PARAM_VALUE", lambda m: m.param_value == 70.0, 3) is not None
        _param_set(good, 75.0)
        assert good.maybe_message("PARAM_VALUE", lambda m: m.param_value == 75.0, 3) is not None
        _param_set(unsigned, 10.0)
        _param_set(wrong, 20.0)
        good.send_bytes(captured)  # a replay of the signed 70
        unsigned.send(unsigned.mav.command_long_encode(
            1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0))
        assert unsigned.maybe_message("COMMAND_ACK", timeout=1.0) is None  # not even acknowledged
        time.sleep(0.3)
        assert _kp(good) == 75.0  # none of the three took effect
        assert unsigned.maybe_message("HEARTBEAT", lambda m: m.base_mode &
                                      mavlink.MAV_MODE_FLAG_SAFETY_ARMED, 3) is not None  # armed
    finally:
        fc.terminate()
        finish(fc, timeout=30)
        for station in (good, unsigned, wrong):
            station.close()
    result = json.loads(stats.read_text())
    assert result["station_signature_refusals"] >= 4
    assert result["parameters"]["KP_BETA"] == 75.0
    reliability("unsigned, wrongly signed, replayed commands (signing on)",
                "PARAM_SET unsigned, with a wrong key, a replayed signed frame; unsigned ARM",
                4, f"none applied, no ACK; vehicle still armed; "
                   f"{result['station_signature_refusals']} refusals counted")
