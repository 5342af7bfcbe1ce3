"""MavlinkEndpoint.receive on real UDP sockets: without a timeout it reads what is there (without
asking the kernel first), with one it waits for the first datagram or gives up after it, and a
spin finds a datagram that comes while it polls."""

from __future__ import annotations

import threading
import time

import pytest

from mavlink_io.endpoint import MavlinkEndpoint
from mavlink_io.step_clock import StepClock


@pytest.fixture()
def pair():
    rx, tx = MavlinkEndpoint(), MavlinkEndpoint(system_id=7)
    tx.remote = ("127.0.0.1", rx.port)
    yield rx, tx
    rx.close()
    tx.close()


def _heartbeat(tx):
    return tx.mav.heartbeat_encode(0, 0, 0, 0, 0)


def _send_later(tx, delay_s):
    timer = threading.Timer(delay_s, lambda: tx.send(_heartbeat(tx)))
    timer.start()
    return timer


def test_without_a_timeout_nothing_there_is_an_empty_list_at_once(pair):
    rx, _ = pair
    start = time.monotonic()
    assert rx.receive() == []
    assert time.monotonic() - start < 0.05


def test_without_a_timeout_it_reads_every_frame_already_there(pair):
    rx, tx = pair
    for _ in range(3):
        tx.send(_heartbeat(tx))
    time.sleep(0.05)
    got = rx.receive()
    assert [m.get_type() for m, _, _ in got] == ["HEARTBEAT"] * 3
    assert {m.get_srcSystem() for m, _, _ in got} == {7}
    assert got[0][1] == ("127.0.0.1", tx.port)


@pytest.mark.parametrize("spin_s", [0.0, 0.5])
def test_with_a_timeout_it_waits_for_the_first_datagram(pair, spin_s):
    rx, tx = pair
    timer = _send_later(tx, 0.1)
    start = time.monotonic()
    got = rx.receive(2.0, spin_s=spin_s)
    elapsed = time.monotonic() - start
    timer.join()
    assert [m.get_type() for m, _, _ in got] == ["HEARTBEAT"]
    assert 0.05 < elapsed < 1.5


@pytest.mark.parametrize("spin_s", [0.0, 0.05])
def test_with_a_timeout_and_nothing_it_gives_up_after_it(pair, spin_s):
    rx, _ = pair
    start = time.monotonic()
    assert rx.receive(0.2, spin_s=spin_s) == []
    assert 0.18 < time.monotonic() - start < 1.0


def test_the_clock_sees_the_wait_and_the_parse(pair):
    rx, tx = pair
    rx.clock = StepClock()
    rx.clock.start()
    timer = _send_later(tx, 0.05)
    assert len(rx.receive(1.0)) == 1
    timer.join()
    rx.clock.step()
    stages = rx.clock.us_per_step()
    assert stages["wait"] > 20_000 and "receive and parse" in stages
