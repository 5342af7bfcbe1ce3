"""Every message of the pymavlink dialect, with random field values of each field's type and
length: what the framing and log-record tests run over."""

from __future__ import annotations

import numpy as np

from mavlink_io.endpoint import mavlink

INT_RANGES = {"int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-32768, 32767),
              "uint16_t": (0, 65535), "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1),
              "int64_t": (-2**63, 2**63 - 1), "uint64_t": (0, 2**64 - 1),
              "uint8_t_mavlink_version": (0, 255)}
MESSAGES = sorted(mavlink.mavlink_map.values(), key=lambda cls: cls.id)


def _scalar(kind: str, rng: np.random.Generator):
    if kind in ("float", "double"):
        value = float(rng.normal(0.0, 1e3))
        return float(np.float32(value)) if kind == "float" else value
    low, high = INT_RANGES[kind]
    return int(rng.integers(low, high, endpoint=True, dtype=np.uint64 if high >= 2**63
                            else np.int64))


def _value(kind: str, length: int, rng: np.random.Generator, zero: bool):
    if kind == "char":
        size = max(length, 1)
        n = 0 if zero else int(rng.integers(0, size + 1))
        return bytes(rng.integers(32, 127, size=n, dtype=np.uint8)) if length else b"a"[:n] or b"\0"
    if length:
        return [0 if zero else _scalar(kind, rng) for _ in range(length)]
    return 0 if zero else _scalar(kind, rng)


def random_message(cls, rng: np.random.Generator, zero: bool = False):
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    values = [_value(kind, lengths[name], rng, zero)
              for name, kind in zip(cls.fieldnames, cls.fieldtypes)]
    return cls(*values)
