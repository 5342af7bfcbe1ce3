"""When the flight controller's torques reach the SITL (docs/interfaces.md, Lockstep: the flight
controller's side): each sample is answered before the filter and the control law run on it,
with the torques of the last control tick, so a tick's new torques go out with the next answer.
The flight controller runs in-process, fed HIL_SENSOR frames as the SITL sends them; its
control law is replaced by one whose output names the tick that computed it."""

from __future__ import annotations

import numpy as np
import pytest

from flight_controller.process import FcOptions, FlightController
from mavlink_io.endpoint import free_udp_ports, mavlink
from mavlink_io.hil import decode_controls, hil_sensor, trim_brakes
from mavlink_io.identity import SITL_COMPONENT_ID

TRIM = (-0.4, 0.0, -0.2, -0.2)
STEP_USEC = 4000  # the SITL's 4 ms step


def _decoded(msg):
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=SITL_COMPONENT_ID)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(mav))[0]


def _sensor(time_usec: int, k: int):
    values = {"zacc": -9.81 + 1e-3 * k, "abs_pressure": 1013.0 + 1e-3 * k}  # never stuck
    return _decoded(hil_sensor(mavlink.MAVLink(None), time_usec, values, 0x1FFF))


@pytest.fixture()
def answers():
    """(sample time, torques answered) for the first 11 samples, and the ticks' times."""
    fc = FlightController(FcOptions(sitl_port=free_udp_ports(1)[0], gcs_ports=()))
    sent, ticks = [], []

    def control():  # stands in for the EKF and the PI loops: the torques name their tick
        ticks.append(fc.time_usec)
        fc.autopilot.u = np.full(4, -0.01 * len(ticks))

    fc._control = control
    fc.hil.send = lambda msg, address=None: sent.append(decode_controls(msg))
    try:
        for msg in trim_brakes(mavlink.MAVLink(None), 0, TRIM):
            fc._on_hil(_decoded(msg))
        fc.controlling = True
        fc._ready_to_control = lambda t: True
        for k in range(11):
            fc._on_hil(_sensor(k * STEP_USEC, k))
    finally:
        fc.close()
    return [(c.time_usec, tuple(c.brakes_nm)) for c in sent], ticks


def test_every_sample_is_answered_once_with_its_time(answers):
    sent, _ = answers
    assert [t for t, _ in sent] == [k * STEP_USEC for k in range(11)]


def test_the_controller_ticks_at_100_hz_on_the_samples(answers):
    _, ticks = answers
    assert ticks == [0, 12000, 20000, 32000, 40000]  # 10 ms on average, 8 or 12 ms apart


def test_a_ticks_torques_go_out_with_the_next_answer(answers):
    sent, ticks = answers
    held = TRIM
    for t, brakes in sent:
        assert brakes == pytest.approx(held), f"answer to t = {t} us"
        if t in ticks:  # computed after this answer: the next one carries them
            held = (-0.01 * (ticks.index(t) + 1),) * 4
