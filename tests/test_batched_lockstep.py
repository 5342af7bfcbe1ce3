"""Batched lockstep with real processes (docs/interfaces.md, Lockstep): the SITL and the
flight controller exchange one datagram each way per control tick instead of per 4 ms step,
and the trajectory is bit for bit the one of PX4's sample-by-sample lockstep, at --speed max,
at --speed 4 and through a link that loses 10 % of the datagrams each way."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.sitl_harness import finish, free_ports, start_fc, start_proxy, start_sitl, stop

pytestmark = pytest.mark.slow  # real processes: the whole suite, not the fast tier

DURATION_S = 15  # the filter settles and the PI loops fly for the last seconds or more
FC_ARGS = ("--initial-brakes=-0.41,-0.21", "--idle-exit", "4")


def _fly(tmp_path, name: str, speed: str = "max", fc_args=(), loss: float | None = None):
    hil, truth, proxy_port = free_ports(3)
    sitl = start_sitl(hil, truth, "--speed", speed, "--duration", str(DURATION_S), "--seed",
                      "7", "--resend-ms", "5", "--stats", str(tmp_path / f"{name}.json"))
    procs, port = [sitl], hil
    try:
        if loss is not None:
            procs.append(start_proxy(proxy_port, hil, "--loss", str(loss), "--seed", "3"))
            port = proxy_port
        fc = start_fc(port, *FC_ARGS, *fc_args, "--stats", str(tmp_path / f"{name}-fc.json"))
        procs.append(fc)
        code, err = finish(sitl)
        finish(fc)
    finally:
        stop(*procs)
    assert code == 0, err
    return (json.loads((tmp_path / f"{name}.json").read_text()),
            json.loads((tmp_path / f"{name}-fc.json").read_text()))


@pytest.fixture(scope="module")
def batched(tmp_path_factory):
    return _fly(tmp_path_factory.mktemp("batched"), "batched")


def test_one_datagram_per_tick_and_the_controller_flies(batched):
    sitl, fc = batched
    steps = sitl["steps"]
    assert steps == DURATION_S * 250 and sitl["lockstep_losses"] == 0
    ticks = DURATION_S * 100
    assert ticks - 2 <= sitl["sensor_datagrams"] <= ticks + 2  # not one per step: 2.5 x fewer
    assert fc["control_updates"] > 300  # the PI loops act on the trajectory compared below
    assert fc["sim_time_s"] == pytest.approx((steps - 1) * 0.004)  # the held samples went
    # out at the end: the flight controller saw the last step, as sample by sample


def test_the_same_trajectory_as_sample_by_sample(tmp_path, batched):
    sitl, _ = _fly(tmp_path, "per-sample", fc_args=("--answer-every-sample",))
    assert sitl["sensor_datagrams"] == sitl["steps"]
    np.testing.assert_array_equal(sitl["final_state"], batched[0]["final_state"])


def test_the_same_trajectory_at_speed_4(tmp_path, batched):
    sitl, _ = _fly(tmp_path, "paced", speed="4")
    np.testing.assert_array_equal(sitl["final_state"], batched[0]["final_state"])


@pytest.mark.parametrize("fc_args", [(), ("--answer-every-sample",)], ids=["batched",
                                                                          "per-sample"])
def test_the_same_trajectory_through_a_lossy_link(tmp_path, batched, fc_args):
    """Each resend repeats a whole datagram, so a step's HIL_GPS comes again too: the flight
    controller fuses a fix only with the sample of its own time."""
    sitl, _ = _fly(tmp_path, "lossy", fc_args=fc_args, loss=0.1)
    assert sitl["resends"] > 50 and sitl["lockstep_losses"] == 0
    np.testing.assert_array_equal(sitl["final_state"], batched[0]["final_state"])
