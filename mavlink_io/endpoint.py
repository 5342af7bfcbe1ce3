"""A MAVLink 2 endpoint on one UDP socket: bind safely, send, receive and parse what arrived.

Shared by the SITL, the flight controller and the ground-station tools. The pymavlink dialect
is imported directly (MAVLink 2 framing regardless of the MAVLINK20 environment variable).
A socket is never bound with SO_REUSEADDR: on Linux that would let two processes share a port
and one silently steal the other's packets. Binding a taken port is a PortInUseError that says
which port and which option moves it.
"""

from __future__ import annotations

import errno
import os
import select
import socket
import time
from dataclasses import dataclass

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mavlink  # noqa: E402

from .framing import frame  # noqa: E402
from .identity import LOOPBACK  # noqa: E402

MAX_DATAGRAM = 65535
#: gives the calling process's core to another runnable one, if any (POSIX sched_yield;
#: where there is none a spin simply spins)
yield_core = getattr(os, "sched_yield", lambda: None)


def spin_until_readable(socks: list, seconds: float) -> list:
    """The sockets of `socks` readable within `seconds`, polled without sleeping, the core
    yielded between polls; [] if none became readable."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        ready = select.select(socks, [], [], 0.0)[0]
        if ready:
            return ready
        yield_core()
    return []


class PortInUseError(RuntimeError):
    """A UDP port this process must bind is taken by another process."""


def port_is_free(port: int, host: str = LOOPBACK) -> bool:
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind((host, port))
        return True
    except OSError:
        return False
    finally:
        probe.close()


def free_udp_ports(n: int, host: str = LOOPBACK) -> list[int]:
    """n UDP ports free right now (bound at once, then released: the OS hands out others next)."""
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    try:
        for s in socks:
            s.bind((host, 0))
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def saturate(value: float, low: int, high: int) -> int:
    """A MAVLink integer field: rounded and held in range instead of wrapping."""
    return int(min(high, max(low, round(float(value)))))


def saturate_int16(value: float) -> int:
    return saturate(value, -32768, 32767)


def mavlink_text(raw) -> str:
    """A char[] field (param_id, text) as a str without its NUL padding."""
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return raw.rstrip("\x00")


@dataclass
class LinkCounters:
    received: int = 0
    sent: int = 0
    bad_frames: int = 0  # bytes pymavlink could not parse (bad CRC, truncation, noise)


def pack_in_sequence(mav, msg) -> bytes:
    """msg as one frame from `mav`'s component with its next sequence number. MAVLink numbers
    each component's frames so that receivers count the lost ones by the gaps (pymavlink's
    mavutil, MAVProxy and QGroundControl do); pymavlink's msg.pack alone does not advance it.
    Unsigned frames are built by mavlink_io.framing: the same bytes at half the cost."""
    if mav.signing.sign_outgoing:
        buf = msg.pack(mav)
    else:
        buf = frame(msg, mav.seq, mav.srcSystem, mav.srcComponent)
    mav.seq = (mav.seq + 1) % 256
    return buf


class MavlinkEndpoint:
    """One UDP socket, one MAVLink codec; `remote`, if set, is where send() goes by default."""

    def __init__(self, *, bind_port: int | None = None, bind_host: str = LOOPBACK,
                 remote: tuple[str, int] | None = None, system_id: int = 1,
                 component_id: int = 1, what: str = "MAVLink", option: str = "--instance"):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((bind_host, bind_port or 0))
        except OSError as err:
            self.sock.close()
            if err.errno == errno.EADDRINUSE:
                raise PortInUseError(f"{what}: UDP port {bind_port} on {bind_host} is already in "
                                     f"use by another process (choose another with {option})"
                                     ) from None
            raise
        self.sock.setblocking(False)
        self.mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self.mav.robust_parsing = True
        self.remote = remote
        self.counters = LinkCounters()
        self.clock = None  # a StepClock: receive() laps "wait" and "receive and parse" on it

    @property
    def port(self) -> int:
        return self.sock.getsockname()[1]

    def pack(self, msg) -> bytes:
        """msg as one frame, with this link's next sequence number."""
        return pack_in_sequence(self.mav, msg)

    def send(self, msg, address: tuple[str, int] | None = None) -> bytes | None:
        """Packs and sends msg to `address`, else the remote; returns the bytes (None if there
        is nowhere to send)."""
        target = address or self.remote
        if target is None:
            return None
        buf = self.pack(msg)
        self.send_bytes(buf, target)
        return buf

    def send_bytes(self, buf: bytes, address: tuple[str, int]) -> None:
        try:
            self.sock.sendto(buf, address)
            self.counters.sent += 1
        except OSError:  # nobody listening (ICMP port unreachable) or buffer full: UDP drops it
            pass

    def receive(self, timeout_s: float = 0.0, spin_s: float = 0.0) -> list:
        """Every message that arrived (waiting up to timeout_s for the first datagram).

        spin_s > 0 polls without sleeping for that long first: a process woken from select on
        an idle core answers several times slower than one that never slept (measured here:
        a UDP round trip of 33 us blocking vs 8 us spinning), which is what lockstep pays for
        every step. Between polls the spin yields its core (sched_yield): on a machine with
        more runnable processes than cores it must not hold a core another process needs (two
        chains at once flew a third faster so). Returns a list of (message, source address, raw
        datagram) tuples.
        """
        if not self._wait_readable(timeout_s, spin_s):
            return []
        messages = []
        while True:
            try:
                data, address = self.sock.recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # e.g. ICMP unreachable reported on a later recv
                continue
            messages.extend((msg, address, data) for msg in self._parse(data))
        if self.clock is not None:
            self.clock.lap("receive and parse")
        return messages

    def _wait_readable(self, timeout_s: float, spin_s: float) -> bool:
        """Waits (spinning first for spin_s) until a datagram is there, at most timeout_s.
        Without a timeout it does not ask the kernel first: the socket does not block, so
        reading an empty one costs what asking would (one system call less per answer)."""
        readable = timeout_s <= 0.0 and spin_s <= 0.0
        if not readable and spin_s > 0.0:
            readable = bool(spin_until_readable([self.sock], min(spin_s, timeout_s)))
            timeout_s -= spin_s
        if not readable and timeout_s > 0.0:
            readable = bool(select.select([self.sock], [], [], timeout_s)[0])
        if self.clock is not None:
            self.clock.lap("wait")
        return readable

    def _parse(self, data: bytes) -> list:
        """The frames of one datagram. UDP keeps message boundaries, so the parser starts
        clean for every datagram: a truncated frame cannot swallow the start of the next
        datagram's good one."""
        if self.mav.buf_index < len(self.mav.buf):
            self.counters.bad_frames += 1  # the previous datagram ended inside a frame
        self.mav.buf = bytearray()
        self.mav.buf_index = 0
        self.mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        self.mav.have_prefix_error = False
        try:
            parsed = self.mav.parse_buffer(data) or []
        except Exception:  # pymavlink raises on some malformed input even when robust
            self.counters.bad_frames += 1
            return []
        good = []
        for msg in parsed:
            if msg.get_type() == "BAD_DATA":
                self.counters.bad_frames += 1
                continue
            good.append(msg)
            self.counters.received += 1
        return good

    def close(self) -> None:
        self.sock.close()
