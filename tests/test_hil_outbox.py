"""The SITL's rule for which samples go out in which datagram and which step waits for which
answer (sitl/hil_outbox.py), against a flight controller that ticks at 100 Hz on 4 ms steps:
sample by sample, one datagram and one wait per step; batched, one per tick, the answer to tick
j acting from step j+2, which is the step a sample-by-sample answer puts the same torques on."""

from __future__ import annotations

from sitl.hil_outbox import HilOutbox

STEP_USEC = 4000
PERIOD_USEC = 10000  # the flight controller's 100 Hz


def _next_tick(t_usec: int) -> int:
    return (t_usec // PERIOD_USEC + 1) * PERIOD_USEC


def _fly(batched: bool, steps: int = 16):
    """The SITL's loop without sockets: per step, (the step whose answer it waited for or None,
    the steps in the datagram it sent)."""
    box, log = HilOutbox(), []
    for k in range(steps):
        t = k * STEP_USEC
        waited = None
        if box.answer_due(k, lockstep=k > 0):
            waited = box.sent.k
            box.answered(_next_tick(box.sent.time_usec) if batched else None)
        box.add(k, t, bytes([k]))
        sent = box.take(lockstep=k > 0)
        log.append((waited, None if sent is None else list(sent.datagram)))
    return log


def test_sample_by_sample_every_step_sends_and_waits_for_the_last():
    log = _fly(batched=False)
    assert [s for _, s in log] == [[k] for k in range(16)]
    assert [w for w, _ in log] == [None, *range(15)]


def test_batched_one_datagram_per_tick_ending_at_the_ticks_sample():
    sends = [s for _, s in _fly(batched=True) if s is not None]
    # the first sample (answered before the HIL_NEXT is known), then up to each tick's sample:
    # 12, 20, 32, 40, 52, 60 ms (steps 3, 5, 8, 10, 13, 15; the ticks at 10, 20, ... 60 ms)
    assert sends == [[0], [1, 2, 3], [4, 5], [6, 7, 8], [9, 10], [11, 12, 13], [14, 15]]


def test_batched_answers_act_two_steps_after_their_sample():
    log = _fly(batched=True)
    waits = {k: w for k, (w, _) in enumerate(log) if w is not None}
    assert waits == {1: 0, 5: 3, 7: 5, 10: 8, 12: 10, 15: 13}  # step 1: the first answer


def test_a_batch_waits_for_the_last_answer_and_a_loss_goes_back_to_sample_by_sample():
    box = HilOutbox()
    box.add(0, 0, b"a")
    assert box.take(lockstep=False).datagram == b"a"
    box.answered(next_tick_usec=10000)
    box.add(1, 12000, b"b")  # at the tick: out at once
    assert box.take(lockstep=True).datagram == b"b"
    box.add(2, 24000, b"c")  # past the (unknown) next tick, but the last is unanswered
    assert box.take(lockstep=True) is None
    assert not box.answer_due(2, lockstep=True)  # its answer acts from step 3
    assert box.answer_due(3, lockstep=True)
    box.lost()
    assert box.answer_due(2, lockstep=True) and box.take(lockstep=False).datagram == b"c"
