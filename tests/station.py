"""A MAVLink station for the tests: one UDP endpoint that sends heartbeats, collects what
arrives and waits for a message kind with a predicate within a timeout (in the spirit of
ArduPilot's autotest: wait_message(kind, predicate, timeout), collect(seconds, until=...)).

    station = Station()                                  # an ephemeral port: --gcs-port PORT
    truth = Station(bind_port=truth_port)                 # the SITL's truth stream
    hb = station.wait_message("HEARTBEAT", lambda m: m.get_srcComponent() == 1, timeout=30)
    station.send(station.mav.param_request_list_encode(1, 1))   # to the vehicle
    station.wait_text("control on", timeout=40)          # a STATUSTEXT containing the words
    messages = collect([truth, station], 60, until=lambda: sitl.poll() is not None)

Messages that arrived with the one a wait matched (one datagram may hold several frames) are
kept for the next wait or receive; those before it are consumed, as a ground station reading
its link would. Every STATUSTEXT ever received is kept in `texts`; kinds named in `keep` are
kept in `kept[kind]` (the truth stream's ATTITUDE, for a trajectory).
"""

from __future__ import annotations

import select
import time
from collections.abc import Callable, Iterable
from typing import Self

from mavlink_io import signing
from mavlink_io.endpoint import MavlinkEndpoint, mavlink, mavlink_text
from mavlink_io.identity import GCS_COMPONENT_ID, GCS_SYSTEM_ID, SYSTEM_ID

POLL_S = 0.05  # one wait on the socket; short enough for a deadline to be kept


class Station:
    """A ground station (or a truth-stream listener) on one UDP socket."""

    def __init__(self, bind_port: int | None = None, *, system_id: int = GCS_SYSTEM_ID,
                 component_id: int = GCS_COMPONENT_ID, signing_key: bytes | None = None,
                 keep: Iterable[str] = ()):
        self.link = MavlinkEndpoint(bind_port=bind_port, system_id=system_id,
                                    component_id=component_id)
        if signing_key is not None:
            signing.enable(self.link.mav, signing_key)
        self.vehicle: tuple[str, int] | None = None  # where system 1 speaks from (replies go)
        self.texts: list[str] = []  # every STATUSTEXT received, in order
        self.kept: dict[str, list] = {kind: [] for kind in keep}
        self._backlog: list = []  # received, not yet handed out

    @property
    def port(self) -> int:
        return self.link.port

    @property
    def mav(self):
        return self.link.mav

    # --- receiving --------------------------------------------------------------------------
    def _poll(self, timeout_s: float) -> list:
        """What arrives within timeout_s (waiting for the first datagram), noted."""
        new = []
        for msg, address, _ in self.link.receive(timeout_s):
            if msg.get_srcSystem() == SYSTEM_ID:
                self.vehicle = address
            kind = msg.get_type()
            if kind == "STATUSTEXT":
                self.texts.append(mavlink_text(msg.text))
            if kind in self.kept:
                self.kept[kind].append(msg)
            new.append(msg)
        return new

    def receive(self, timeout_s: float = 0.0) -> list:
        """Every message not yet handed out, waiting up to timeout_s if there is none."""
        found, self._backlog = self._backlog, []
        return found + self._poll(0.0 if found else timeout_s)

    def maybe_message(self, kind: str, predicate: Callable | None = None,
                      timeout: float = 10.0):
        """The first `kind` message (satisfying predicate) within timeout s, else None."""
        end = time.monotonic() + timeout
        while True:
            pending, self._backlog = self._backlog, []
            for i, msg in enumerate(pending):
                if msg.get_type() == kind and (predicate is None or predicate(msg)):
                    self._backlog = pending[i + 1:]
                    return msg
            remaining = end - time.monotonic()
            if remaining <= 0.0:
                return None
            self._backlog = self._poll(min(POLL_S, remaining))

    def wait_message(self, kind: str, predicate: Callable | None = None,
                     timeout: float = 10.0, what: str | None = None):
        """The first `kind` message (satisfying predicate) within timeout s; AssertionError if
        none came (`what` says what was awaited)."""
        msg = self.maybe_message(kind, predicate, timeout)
        if msg is None:
            raise AssertionError(f"no {what or kind} within {timeout:g} s")
        return msg

    def wait_text(self, words: str, timeout: float = 10.0):
        """The first STATUSTEXT containing `words` within timeout s."""
        return self.wait_message("STATUSTEXT", lambda m: words in mavlink_text(m.text), timeout,
                                 what=f"STATUSTEXT saying {words!r}")

    def collect(self, seconds: float, until: Callable | None = None) -> list:
        """Everything received for `seconds`, or until until(messages so far) is true."""
        return collect([self], seconds, until)

    def said(self, words: str) -> bool:
        """Whether any STATUSTEXT received so far contains `words`."""
        return any(words in text for text in self.texts)

    def drain(self) -> None:
        """Forgets everything received so far (before a question whose answer must be new)."""
        self._backlog = []
        while self._poll(0.0):
            pass

    # --- sending ----------------------------------------------------------------------------
    def send(self, msg, address: tuple[str, int] | None = None) -> bytes | None:
        """Packs and sends msg to `address`, else to the vehicle; returns the bytes sent."""
        return self.link.send(msg, address or self.vehicle)

    def send_bytes(self, data: bytes, address: tuple[str, int] | None = None) -> None:
        self.link.send_bytes(data, address or self.vehicle)

    def heartbeat(self, address: tuple[str, int] | None = None) -> None:
        self.send(self.mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, 0), address)

    def close(self) -> None:
        self.link.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *_exc) -> None:
        self.close()


def collect(stations: list[Station], seconds: float, until: Callable | None = None) -> list:
    """Polls every station for `seconds`, or until until(messages so far) is true (checked
    after each round); returns the messages in the order they were handed out."""
    found: list = []
    end = time.monotonic() + seconds
    while True:
        for station in stations:
            found += station.receive()
        if until is not None and until(found):
            return found
        remaining = end - time.monotonic()
        if remaining <= 0.0:
            return found
        select.select([s.link.sock for s in stations], [], [], min(POLL_S, remaining))
