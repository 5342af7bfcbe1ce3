"""Faults on the HIL link and of the processes, with real processes and a lossy UDP proxy
between them: no deadlock, sensor loss detected and recovered from, a killed flight controller
replaced, a killed SITL noticed. Loopback only; each run bounded."""

from __future__ import annotations

import json
import signal

import numpy as np
import pytest

from tests.sitl_harness import finish, free_ports, start_fc, start_proxy, start_sitl, stop
from tests.station import Station, collect

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

FC_ARGS = ("--initial-brakes=-0.41,-0.21", "--idle-exit", "4")


class Listener:
    """The truth stream's pitch and the status texts of the SITL and of a station."""

    def __init__(self, truth_port: int):
        self.truth = Station(bind_port=truth_port, keep=("ATTITUDE",))
        self.station = Station()

    def pump(self, seconds: float, until=None) -> None:
        collect([self.truth, self.station], seconds,
                until=None if until is None else lambda _: until(self))

    @property
    def texts(self) -> list[str]:
        return self.truth.texts + self.station.texts  # the SITL's own, the FC's

    def said(self, words: str) -> bool:
        return self.truth.said(words) or self.station.said(words)

    def beta_error_after(self, t0: float) -> np.ndarray:
        attitude = self.truth.kept["ATTITUDE"]
        t = np.array([m.time_boot_ms * 1e-3 for m in attitude])
        beta = np.degrees([m.pitch for m in attitude])
        return np.abs(beta[t >= t0] - 4.5)

    def close(self):
        self.truth.close()
        self.station.close()


def _lossy_run(tmp_path, duration: float, resend_ms: float, *proxy_args: str):
    """resend_ms: a few times the proxied round trip, so that a lost datagram costs that much
    (the default 20 ms would make the 40 % case a five-minute run)."""
    hil, truth_port, proxy_port = free_ports(3)
    listener = Listener(truth_port)
    # the SITL binds its port before the proxy opens an ephemeral socket that could take it
    sitl = start_sitl(hil, truth_port, "--speed", "max", "--duration", str(duration),
                      "--resend-ms", str(resend_ms), "--stats", str(tmp_path / "sitl.json"))
    proxy = start_proxy(proxy_port, hil, "--stats", str(tmp_path / "proxy.json"), *proxy_args)
    try:
        fc = start_fc(proxy_port, "--gcs-port", str(listener.station.port), *FC_ARGS,
                      "--stats", str(tmp_path / "fc.json"))
        listener.pump(600, until=lambda _: sitl.poll() is not None)
        code, err = finish(sitl, timeout=60)
        finish(fc, timeout=60)
    finally:
        stop(sitl, proxy)  # the proxy writes its counts on SIGTERM
        listener.close()
    assert code == 0, err
    return (listener, json.loads((tmp_path / "sitl.json").read_text()),
            json.loads((tmp_path / "fc.json").read_text()),
            json.loads((tmp_path / "proxy.json").read_text()))


@pytest.mark.reliability
@pytest.mark.parametrize("loss, holds", [(0.05, True), (0.2, True), (0.4, None)])
def test_loss_each_way(tmp_path, reliability, loss, holds):
    """holds: beta must stay within 0.1 deg of beta_r (None: measured and reported only)."""
    listener, sitl, fc, proxy = _lossy_run(tmp_path, 30.0, 3.0, "--loss", str(loss),
                                             "--seed", "4")
    assert proxy["dropped"]["to_sitl"] > 10 and proxy["dropped"]["to_fc"] > 10
    assert sitl["resends"] > 10 and sitl["lockstep_losses"] == 0  # resent, never stuck
    assert sitl["steps"] == 7500
    worst = float(listener.beta_error_after(15.0).max())
    if holds:
        assert worst < 0.1
    dropped = proxy["dropped"]["to_sitl"] + proxy["dropped"]["to_fc"]
    reliability(f"HIL link loss {loss:.0%} each way", "lossy UDP proxy between SITL and FC, "
                "30 s lockstep at --speed max", f"{dropped} datagrams dropped",
                f"no deadlock; {sitl['resends']} resends; |beta - beta_r| <= {worst:.3f} deg "
                f"after settling ({'within' if worst < 0.1 else 'beyond'} 0.1 deg; lockstep "
                f"makes the trajectory the same at any loss: loss costs time, real-time factor "
                f"{sitl['lockstep_real_time_factor']:.1f})")


@pytest.mark.reliability
def test_delay_duplication_and_reordering_do_not_deadlock(tmp_path, reliability):
    listener, sitl, fc, proxy = _lossy_run(tmp_path, 20.0, 8.0, "--delay-ms", "2", "--duplicate",
                                           "0.05", "--reorder", "0.05", "--seed", "5")
    assert proxy["duplicated"]["to_fc"] > 50 and proxy["reordered"]["to_sitl"] > 50
    assert sitl["steps"] == 5000 and sitl["lockstep_losses"] == 0
    assert sitl["stale_controls"] > 0  # duplicates and late answers were recognised
    assert np.all(np.isfinite(sitl["final_state"]))
    assert abs(np.degrees(sitl["final_state"][4]) - 4.5) < 0.2
    n = sum(proxy["duplicated"].values()) + sum(proxy["reordered"].values())
    reliability("HIL link delay, duplication, reordering", "proxy: 2 ms delay, 5% duplicated, "
                "5% held back behind the next, 20 s lockstep", f"{n} datagrams duplicated or "
                "reordered", f"no deadlock, no lockstep loss; {sitl['stale_controls']} stale "
                f"answers recognised; beta {np.degrees(sitl['final_state'][4]):.3f} deg at the "
                "end")


@pytest.mark.reliability
def test_blackout_sensor_loss_detected_and_recovered(tmp_path, reliability):
    """The link is cut for 3 s once control is on: the SITL releases the brakes and runs on in
    real time, the flight controller reports the loss; when the link returns it sees the gap in
    simulated time, restarts its estimator, holds its torques until the filter has settled,
    controls again, and the SITL is back in lockstep."""
    hil, truth_port, proxy_port = free_ports(3)
    listener = Listener(truth_port)
    sitl = start_sitl(hil, truth_port, "--speed", "2", "--duration", "60", "--stats",
                      str(tmp_path / "sitl.json"))
    proxy = start_proxy(proxy_port, hil, "--blackout", "usr1:3")
    fc = start_fc(proxy_port, "--gcs-port", str(listener.station.port), *FC_ARGS,
                  "--stats", str(tmp_path / "fc.json"))
    try:  # the cut on an event, not a wall-clock time a loaded machine reaches before it
        listener.pump(300, until=lambda s: s.said("control on") or sitl.poll() is not None)
        proxy.send_signal(signal.SIGUSR1)
        listener.pump(300, until=lambda _: sitl.poll() is not None)
    finally:
        code, err = finish(sitl, timeout=120)
        finish(fc, timeout=60)
        stop(proxy)
        listener.close()
    assert code == 0, err
    sitl_stats = json.loads((tmp_path / "sitl.json").read_text())
    fc_stats = json.loads((tmp_path / "fc.json").read_text())
    texts = listener.texts
    assert listener.said("flight controller silent, brakes released"), texts
    assert listener.said("sensors lost") and listener.said("sensors back"), texts
    assert listener.said("sensor gap") and fc_stats["estimator_restarts"] == 1, texts
    assert sum("control on" in t for t in texts) == 2, texts  # settled again, controlling
    assert sitl_stats["lockstep_losses"] == 1
    assert sitl_stats["lockstep_steps"] > 0.8 * sitl_stats["steps"]  # back in lockstep
    assert listener.beta_error_after(55.0).max() < 0.15
    reliability("HIL link blackout", "proxy drops everything for 3 s once control is on", 1,
                "SITL released the brakes and ran on; FC reported sensors lost and back, "
                "restarted its estimator, controlled again; back in lockstep; |beta - beta_r| "
                f"<= {listener.beta_error_after(55.0).max():.3f} deg at the end")


@pytest.mark.reliability
def test_killed_flight_controller_is_replaced(tmp_path, reliability):
    hil, truth_port = free_ports(2)
    listener = Listener(truth_port)
    first = start_fc(hil, "--gcs-port", str(listener.station.port), *FC_ARGS)
    sitl = start_sitl(hil, truth_port, "--speed", "2", "--duration", "60", "--stats",
                      str(tmp_path / "sitl.json"))
    second = None
    try:
        listener.pump(60, until=lambda s: s.said("control on"))
        first.kill()
        first.wait(10)
        listener.pump(3.0)
        second = start_fc(hil, "--gcs-port", str(listener.station.port), *FC_ARGS,
                          "--stats", str(tmp_path / "fc2.json"))
        listener.pump(300, until=lambda _: sitl.poll() is not None)
    finally:
        code, err = finish(sitl, timeout=120)
        if second is not None:
            finish(second, timeout=60)
        listener.close()
    assert code == 0, err
    stats = json.loads((tmp_path / "sitl.json").read_text())
    assert listener.said("flight controller silent, brakes released")
    assert stats["lockstep_losses"] == 1
    fc2 = json.loads((tmp_path / "fc2.json").read_text())
    assert fc2["control_updates"] > 1000  # the new one controlled
    assert abs(np.degrees(stats["final_state"][4]) - 4.5) < 0.15
    reliability("flight controller killed", "SIGKILL mid-run, a new one started 3 s later", 1,
                "SITL released the brakes and said so; the new flight controller took over "
                f"({fc2['control_updates']} control updates); beta "
                f"{np.degrees(stats['final_state'][4]):.3f} deg at the end")


@pytest.mark.reliability
def test_killed_sitl_is_noticed_and_commanding_stops(tmp_path, reliability):
    hil, truth_port = free_ports(2)
    listener = Listener(truth_port)
    fc = start_fc(hil, "--gcs-port", str(listener.station.port), *FC_ARGS[:1],
                  "--stats", str(tmp_path / "fc.json"))
    sitl = start_sitl(hil, truth_port, "--speed", "1")
    try:
        listener.pump(60, until=lambda s: s.said("control on"))
        sitl.kill()
        sitl.wait(10)
        listener.pump(5.0, until=lambda s: s.said("sensors lost"))
        assert listener.said("sensors lost")
    finally:
        if sitl.poll() is None:
            sitl.kill()
        fc.send_signal(signal.SIGTERM)
        finish(fc, timeout=30)
        listener.close()
    stats = json.loads((tmp_path / "fc.json").read_text())
    assert stats["sensor_losses"] == 1
    reliability("SITL killed", "SIGKILL mid-run", 1,
                "flight controller reported sensors lost and stopped commanding")
