"""When the flight controller's torques reach the SITL (docs/interfaces.md, Lockstep: the flight
controller's side). Sample by sample (PX4's way), each sample is answered before the filter and
the control law run on it, with the torques of the last control tick, so a tick's new torques go
out with the next answer. Batched, only a tick's sample is answered, after the tick, with its
new torques and a HIL_NEXT naming the next tick. The flight controller runs in-process, fed
HIL_SENSOR frames as the SITL sends them; its control law is replaced by one whose output names
the tick that computed it."""

from __future__ import annotations

import numpy as np
import pytest

from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports, mavlink
from mavlink_io.hil import decode_controls, hil_sensor, trim_brakes
from mavlink_io.identity import HIL_NEXT_NAME, SITL_COMPONENT_ID

TRIM = (-0.4, 0.0, -0.2, -0.2)
STEP_USEC = 4000  # the SITL's 4 ms step
TICKS = [12000, 20000, 32000, 40000]  # 100 Hz on the 4 ms samples: 8 or 12 ms apart (the
# schedule is the period's grid after the first sample, which is no tick)
SAMPLES = 11


def _decoded(msg):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=SITL_COMPONENT_ID)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mav))[0]


def _sensor(time_usec: int, k: int):
    values = {"zacc": -9.81 + 1e-3 * k, "abs_pressure": 1013.0 + 1e-3 * k}  # never stuck
    return _decoded(hil_sensor(mavlink.MAVLink(None), time_usec, values, 0x1FFF))


class Fed:
    """A flight controller fed samples by hand; what it sends is parsed back, per datagram."""

    def __init__(self, batched: bool):
        self.fc = FlightController(FcOptions(sitl_port=free_udp_ports(1)[0], gcs_ports=(),
                                             batched_lockstep=batched))
        self.datagrams, self.ticks = [], []
        parser = mavlink.MAVLink(None)
        self.fc.hil.send_bytes = lambda buf, _address: self.datagrams.append(
            parser.parse_buffer(buf))
        self.fc._control = self._control
        for msg in trim_brakes(mavlink.MAVLink(None), 0, TRIM):
            self.fc._on_hil(_decoded(msg))
        self.fc.controlling = True
        self.fc._ready_to_control = lambda t: True

    def _control(self):  # stands in for the EKF and the PI loops: the torques name their tick
        self.ticks.append(self.fc.time_usec)
        self.fc.autopilot.u = np.full(4, -0.01 * len(self.ticks))

    def feed(self, ks):
        for k in ks:
            self.fc._on_hil(_sensor(k * STEP_USEC, k))

    def answers(self):
        """(sample time, torques, HIL_NEXT value or None) per answering datagram."""
        out = []
        for frames in self.datagrams:
            controls = [decode_controls(m) for m in frames if m.get_type() ==
                        "HIL_ACTUATOR_CONTROLS"]
            nexts = [m.value for m in frames if m.get_type() == "NAMED_VALUE_INT"
                     and m.name == HIL_NEXT_NAME]
            assert len(controls) == 1, frames
            out.append((controls[0].time_usec, tuple(controls[0].brakes_nm),
                        nexts[0] if nexts else None))
        return out


def _fed(batched: bool) -> Fed:
    fed = Fed(batched)
    try:
        fed.feed(range(SAMPLES))
    finally:
        fed.fc.close()
    return fed


@pytest.fixture(scope="module")
def per_sample():
    return _fed(batched=False)


@pytest.fixture(scope="module")
def batched():
    return _fed(batched=True)


def _tick_torques(i: int) -> tuple:
    return (-0.01 * (i + 1),) * 4


def test_every_sample_is_answered_once_with_its_time(per_sample):
    assert [t for t, _, _ in per_sample.answers()] == [k * STEP_USEC for k in range(SAMPLES)]


def test_the_controller_ticks_at_100_hz_on_the_samples(per_sample, batched):
    assert per_sample.ticks == TICKS
    assert batched.ticks == TICKS


def test_a_ticks_torques_go_out_with_the_next_answer(per_sample):
    held = TRIM
    for t, brakes, announced in per_sample.answers():
        assert brakes == pytest.approx(held), f"answer to t = {t} us"
        assert announced is None  # PX4's lockstep: nothing but the answer
        if t in TICKS:  # computed after this answer: the next one carries them
            held = _tick_torques(TICKS.index(t))


def test_batched_answers_the_first_sample_and_the_ticks_with_their_own_torques(batched):
    answers = batched.answers()
    assert [t for t, _, _ in answers] == [0, *TICKS]
    for i, (t, brakes, announced) in enumerate(answers):
        expected = TRIM if i == 0 else _tick_torques(i - 1)
        assert brakes == pytest.approx(expected), f"answer to t = {t} us"
        assert announced == 10000 * (t // 10000 + 1) - t  # the next 10 ms mark: the next tick


def _acting(answers, batched: bool, steps: int) -> list:
    """The torques acting on each step 1..steps as the SITL applies the answers (HilOutbox):
    sample by sample the answer to k-1 acts on step k; batched, the first (to sample 0, taken
    before the SITL knows the flight controller batches) on step 1 and the answer to tick j
    from step j+2."""
    by_step = {t // STEP_USEC: brakes for t, brakes, _ in answers}
    acting, held = [], None
    for k in range(1, steps + 1):
        source = k - 1 if not batched or k == 1 else k - 2
        held = by_step.get(source, held)
        acting.append(held)
    return acting


def test_both_ways_put_the_same_torques_on_every_step(per_sample, batched):
    steps = SAMPLES  # the per-sample answers reach step 11
    assert _acting(batched.answers(), True, steps) == _acting(per_sample.answers(), False,
                                                              steps)


def test_a_resent_batch_gets_its_answer_again_and_leaves_the_filter_alone(batched):
    fed = Fed(batched=True)
    try:
        fed.feed(range(6))  # the first sample and the ticks at 12 and 20 ms: three answers
        before = len(fed.datagrams)
        ekf, u = fed.fc.ekf, fed.fc.u.copy()
        fed.feed([4, 5])  # the batch of 16 and 20 ms again: its answer was lost
        assert len(fed.datagrams) == before + 1
        assert fed.answers()[-1] == fed.answers()[-2]
        assert fed.fc.ekf is ekf and fed.ticks == [12000, 20000]
        np.testing.assert_array_equal(fed.fc.u, u)
    finally:
        fed.fc.close()


def test_a_sample_waited_for_out_of_step_is_answered_with_the_next_tick():
    fed = Fed(batched=True)
    try:
        fed.feed(range(2))  # the first sample answered; 4 ms is no tick's
        fed.feed([1])  # a SITL out of step (after a lockstep loss) resends it, waiting
        t, _, announced = fed.answers()[-1]
        assert (t, announced) == (4000, 6000)  # the next tick: the first sample from 10 ms
    finally:
        fed.fc.close()
