"""MAVLink 2 message signing for a link: the key file, and turning it on for an endpoint.

Key files hold either 64 hexadecimal digits (the 32-byte key itself) or a passphrase, whose
SHA-256 is the key (MAVProxy's `signing setup PASSPHRASE` convention), so a station set up with
the same passphrase talks to the vehicle. With a key set, every outgoing frame is signed and an
incoming frame is accepted only with a valid signature and a timestamp newer than the last one
of its stream (replays are refused); unsigned HEARTBEATs alone may pass, so a station can see the
vehicle before it has the key. Refusals are counted in the codec's signing state.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

from .endpoint import mavlink

EPOCH_2015 = 1420070400  # MAVLink signing timestamps: 10 us units since 2015-01-01 UTC
UNSIGNED_ALLOWED = frozenset({mavlink.MAVLINK_MSG_ID_HEARTBEAT})


class SigningKeyError(ValueError):
    """A key file cannot be used; the message says why."""


def load_key(path: str | Path) -> bytes:
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8").strip()
    except (OSError, UnicodeDecodeError) as err:
        raise SigningKeyError(f"signing key file {path}: cannot read it "
                              f"({getattr(err, 'strerror', None) or err})") from None
    if not text:
        raise SigningKeyError(f"signing key file {path} is empty (64 hex digits or a passphrase)")
    if len(text) == 64:
        try:
            return bytes.fromhex(text)
        except ValueError:
            pass
    return hashlib.sha256(text.encode()).digest()


def now_timestamp() -> int:
    return int((time.time() - EPOCH_2015) * 1e5)


def enable(mav, key: bytes, link_id: int = 0) -> None:
    """Signs what mav sends and refuses what arrives unsigned or badly signed."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = link_id
    mav.signing.timestamp = now_timestamp()
    mav.signing.allow_unsigned_callback = lambda _mav, msg_id: msg_id in UNSIGNED_ALLOWED


def refused(mav) -> int:
    """Frames refused for a missing, wrong or replayed signature so far."""
    return int(mav.signing.reject_count)
