"""A lossy UDP proxy for the HIL link: the flight controller talks to the proxy as if it were
the SITL, and every datagram crosses with configurable loss, delay, duplication and reordering.

    python -m tests.faults.lossy_proxy --listen 5000 --sitl-port 4560 --loss 0.1

A blackout (--blackout START:LENGTH) drops everything for a while, as a cut cable would;
START `usr1` starts it when the proxy gets SIGUSR1 (a test cuts the link on an event of the
flight, not at a wall-clock time a loaded machine may reach before the event).
Both directions get the same fault settings; each direction has its own generator drawn from
the seed, so a run is reproducible as far as wall-clock timing allows. Reordering holds a
datagram back by an extra 1-3 delay periods so that the next one overtakes it. Binds to
loopback only. Counts are printed on exit (SIGTERM or SIGINT) and written with --stats.
"""

from __future__ import annotations

import argparse
import heapq
import json
import select
import signal
import socket
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

LOOPBACK = "127.0.0.1"


@dataclass(frozen=True)
class LinkFaults:
    loss: float = 0.0  # probability a datagram is dropped
    delay_s: float = 0.0  # added to every datagram
    duplicate: float = 0.0  # probability a datagram is sent twice
    reorder: float = 0.0  # probability a datagram is held back behind the next
    blackout: tuple[float | None, float] | None = None  # (start, length) s after the first
    # datagram; start None: from SIGUSR1 (LossyProxy.start_blackout)

    def __post_init__(self):
        for name in ("loss", "duplicate", "reorder"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"--{name} {value}: a probability in [0, 1]")
        if not 0.0 <= self.delay_s <= 5.0:
            raise ValueError(f"--delay-ms {self.delay_s * 1e3:g}: must be in [0, 5000] ms")


@dataclass
class ProxyCounts:
    forwarded: dict = field(default_factory=lambda: {"to_sitl": 0, "to_fc": 0})
    dropped: dict = field(default_factory=lambda: {"to_sitl": 0, "to_fc": 0})
    duplicated: dict = field(default_factory=lambda: {"to_sitl": 0, "to_fc": 0})
    reordered: dict = field(default_factory=lambda: {"to_sitl": 0, "to_fc": 0})
    blacked_out: int = 0


class LossyProxy:
    REORDER_HOLD_S = 0.004  # at least one sensor period, so the next datagram overtakes

    def __init__(self, listen_port: int, sitl_port: int, faults: LinkFaults, seed: int = 0):
        self.faults = faults
        self.fc_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.fc_side.bind((LOOPBACK, listen_port))
        self.sitl_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sitl_side.bind((LOOPBACK, 0))
        self.sitl = (LOOPBACK, sitl_port)
        self.fc = None
        seeds = np.random.SeedSequence(seed).spawn(2)
        self.rng = {"to_sitl": np.random.default_rng(seeds[0]),
                    "to_fc": np.random.default_rng(seeds[1])}
        self.queue: list = []  # (due, order, direction, data)
        self._order = 0
        self._first: float | None = None
        self._blackout_from: float | None = None  # monotonic s
        self.counts = ProxyCounts()
        self._stop = False

    def stop(self, *_args) -> None:
        self._stop = True

    def start_blackout(self, *_args) -> None:
        """The blackout of --blackout usr1:LENGTH starts now."""
        if self._blackout_from is None:
            self._blackout_from = time.monotonic()

    def _admit(self, direction: str, data: bytes, now: float) -> None:
        f, rng = self.faults, self.rng[direction]
        if self._first is None:
            self._first = now
            if f.blackout and f.blackout[0] is not None:
                self._blackout_from = now + f.blackout[0]
        if self._blackout_from is not None and \
                0.0 <= now - self._blackout_from < f.blackout[1]:
            self.counts.blacked_out += 1
            return
        if rng.random() < f.loss:
            self.counts.dropped[direction] += 1
            return
        copies = 2 if rng.random() < f.duplicate else 1
        if copies == 2:
            self.counts.duplicated[direction] += 1
        hold = 0.0
        if rng.random() < f.reorder:
            hold = self.REORDER_HOLD_S * int(rng.integers(1, 4)) + f.delay_s
            self.counts.reordered[direction] += 1
        for _ in range(copies):
            self._order += 1
            heapq.heappush(self.queue, (now + f.delay_s + hold, self._order, direction, data))

    def _release(self, now: float) -> None:
        while self.queue and self.queue[0][0] <= now:
            _, _, direction, data = heapq.heappop(self.queue)
            if direction == "to_sitl":
                self.sitl_side.sendto(data, self.sitl)
            elif self.fc is not None:
                self.fc_side.sendto(data, self.fc)
            self.counts.forwarded[direction] += 1

    def run(self) -> None:
        while not self._stop:
            now = time.monotonic()
            timeout = max(0.0, min(0.05, self.queue[0][0] - now)) if self.queue else 0.05
            ready, _, _ = select.select([self.fc_side, self.sitl_side], [], [], timeout)
            now = time.monotonic()
            for sock in ready:
                try:
                    data, address = sock.recvfrom(65535)
                except OSError:
                    continue
                if sock is self.fc_side:
                    self.fc = address
                    self._admit("to_sitl", data, now)
                else:
                    self._admit("to_fc", data, now)
            self._release(now)

    def close(self) -> None:
        self.fc_side.close()
        self.sitl_side.close()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m tests.faults.lossy_proxy",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--listen", type=int, required=True, help="port the flight controller uses")
    p.add_argument("--sitl-port", type=int, required=True, help="the SITL's HIL port")
    p.add_argument("--loss", type=float, default=0.0, help="drop probability per datagram")
    p.add_argument("--delay-ms", type=float, default=0.0, help="added latency, ms")
    p.add_argument("--duplicate", type=float, default=0.0, help="duplication probability")
    p.add_argument("--reorder", type=float, default=0.0, help="reordering probability")
    p.add_argument("--blackout", metavar="START:LENGTH",
                   help="drop everything for LENGTH s from START s after the first datagram "
                        "(START usr1: from when the proxy gets SIGUSR1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--stats", metavar="FILE", help="write the counts as JSON on exit")
    args = p.parse_args(argv)
    try:
        blackout = None
        if args.blackout:
            try:
                start, length = args.blackout.split(":")
                blackout = (None if start == "usr1" else float(start), float(length))
                assert (blackout[0] is None or blackout[0] >= 0) and blackout[1] > 0
            except (ValueError, AssertionError):
                raise ValueError(f"--blackout {args.blackout!r}: START:LENGTH in seconds, "
                                 f"START >= 0 or usr1, LENGTH > 0") from None
        faults = LinkFaults(args.loss, args.delay_ms / 1000.0, args.duplicate, args.reorder,
                            blackout)
        proxy = LossyProxy(args.listen, args.sitl_port, faults, args.seed)
    except (ValueError, OSError) as err:
        print(f"lossy_proxy: error: {err}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, proxy.stop)
    signal.signal(signal.SIGINT, proxy.stop)
    signal.signal(signal.SIGUSR1, proxy.start_blackout)
    print(f"lossy_proxy: ready, {LOOPBACK}:{args.listen} <-> SITL {args.sitl_port}",
          file=sys.stderr, flush=True)
    try:
        proxy.run()
    finally:
        proxy.close()
    counts = asdict(proxy.counts)
    print(f"lossy_proxy: {json.dumps(counts)}", file=sys.stderr)
    if args.stats:
        Path(args.stats).write_text(json.dumps(counts) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
