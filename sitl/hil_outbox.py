"""Which sensor samples go to the flight controller in which datagram, and which step waits for
which answer (docs/interfaces.md, Lockstep). No sockets: the SITL's loop asks, then sends.

Sample by sample (PX4's lockstep, what any flight controller may speak): every step's sensors
go out at once, and step k waits for the answer to the sensors of step k-1.

Batched (a flight controller that announces its ticks with HIL_NEXT): the samples are held
until the one its next control tick falls on and go out together, one datagram per tick; that
sample alone is answered, after its tick, and its answer acts from two steps after it. A
flight controller answering sample by sample sends its tick's torques with the answer to the
sample after the tick, which the SITL applies one step later: the same step. So the two give
the same trajectory, bit for bit, with 2 or 3 steps per exchange instead of 1 at 100 Hz on the
250 Hz IMU. Only one batch is out at a time: a lost one is resent whole, and the flight
controller passes over the samples it has seen.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Sent:
    time_usec: int  # the last sample of the datagram: the one answered
    k: int  # its step
    datagram: bytes  # what a resend sends again


@dataclass
class HilOutbox:
    pending: list = field(default_factory=list)  # (k, time_usec, frames) not yet sent
    sent: Sent | None = None  # the datagram whose answer has not come
    next_tick_usec: int | None = None  # batched: the flight controller's next tick

    def answer_due(self, k: int, lockstep: bool) -> bool:
        """Step k needs the answer to the datagram out: sample by sample (and outside the
        lockstep, where it is only looked for) always; batched, when its sample is two steps
        back. The first answer comes before the flight controller's first HIL_NEXT is known,
        so it acts from step 1 whichever way the flight controller answers (its first sample
        is no tick's: docs/interfaces.md)."""
        if self.sent is None:
            return False
        if self.next_tick_usec is None or not lockstep:
            return True
        return self.sent.k <= k - 2

    def add(self, k: int, time_usec: int, frames: bytes) -> None:
        self.pending.append((k, time_usec, frames))

    def take(self, lockstep: bool) -> Sent | None:
        """The datagram to send now, if any: sample by sample (or outside the lockstep) all
        that is held; batched, once the last batch is answered, the samples up to the first at
        or after the next tick."""
        pending, tick = self.pending, self.next_tick_usec
        if tick is None or not lockstep:
            count = len(pending)
        elif self.sent is not None:
            return None
        else:
            count = next((i + 1 for i, (_, t, _) in enumerate(pending) if t >= tick), 0)
        if count == 0:
            return None
        k, time_usec, _ = pending[count - 1]
        self.sent = Sent(time_usec, k, b"".join(frames for _, _, frames in pending[:count]))
        del pending[:count]
        return self.sent

    def answered(self, next_tick_usec: int | None) -> None:
        """The answer is in; it names the next tick (batched) or not (sample by sample)."""
        self.sent = None
        self.next_tick_usec = next_tick_usec

    def lost(self) -> None:
        """The lockstep is lost: until an answer names a tick again, sample by sample."""
        self.next_tick_usec = None
