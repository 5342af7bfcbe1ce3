"""`autogyro run` through the full MAVLink chain on the smoke scenario: real processes, real UDP
sockets, a real MCAP log read back by this package and by an independent reader (@mcap/core)."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from gcs_tools.flight_log import LogError, log_info, read_records, recover
from mavlink_io.endpoint import mavlink
from tests.sitl_harness import ROOT, autogyro, start_autogyro

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

JS = ROOT / "tests" / "mcap_js"
REQUIRED_TOPICS = ("/truth", "/estimate", "/controller", "/events", "/scene/transforms",
                   "/scene/vehicle", "/mavlink/raw/gcs/rx", "/mavlink/raw/gcs/tx",
                   "/mavlink/raw/truth/rx", "/mavlink/raw/truth/tx",
                   "/mavlink/truth/rx/ATTITUDE", "/mavlink/gcs/rx/ATTITUDE",
                   "/mavlink/gcs/tx/SET_ATTITUDE_TARGET", "/mavlink/gcs/rx/ATTITUDE_TARGET")


def _runner(*args: str) -> subprocess.Popen:
    return start_autogyro("run", *args)


@pytest.fixture(scope="module")
def chain_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("chain_smoke")
    proc = _runner("scenarios/smoke.toml", "--out", str(out))
    stdout, stderr = proc.communicate(timeout=600)
    return proc.returncode, stdout, stderr, out


def test_smoke_through_the_chain_passes_and_writes_everything(chain_run):
    code, stdout, stderr, out = chain_run
    assert code == 0, stdout + stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mode"] == "chain" and summary["passed"] and summary["failure"] is None
    for name in ("smoke.mcap", "attitude_control.png", "rotor_states.png", "estimator.png",
                 "timeseries.npz"):
        assert (out / name).stat().st_size > 1000, name
    assert not (out / "smoke.mcap.part").exists()
    chain = summary["chain"]
    assert chain["lockstep_losses"] == 0 and chain["stale_controls"] == 0
    for axis in ("xi_deg", "beta_deg", "chi_deg"):  # the EKF's error against the truth stream
        assert chain["estimator_error_deg"][axis]["rms"] < 0.1, axis
    assert chain["estimator_error_deg"]["samples"] > 500


def test_log_is_complete(chain_run):
    out = chain_run[3]
    info = log_info(out / "smoke.mcap")
    for topic in REQUIRED_TOPICS:
        assert info.channels.get(topic, {}).get("count", 0) > 0, topic
    assert info.channels["/scene/transforms"]["schema"] == "foxglove.FrameTransforms"
    assert info.channels["/scene/vehicle"]["schema"] == "foxglove.SceneUpdate"
    assert info.channels["/mavlink/raw/truth/rx"]["encoding"] == "mavlink"
    assert 119.5 <= info.duration_s <= 120.5
    # /truth at the scenario's record interval (0.1 s) over 120 s
    assert abs(info.channels["/truth"]["count"] - 1200) <= 3
    assert {"scenario", "run", "versions"} <= set(info.metadata)
    assert "beta_ref_deg = 5.0" in info.metadata["scenario"]["text"]
    assert len(info.metadata["run"]["git_revision"]) in (40, len("unknown"))


def test_every_raw_frame_is_one_whole_frame_and_has_its_decoded_record(chain_run):
    """Received and sent alike: the station logs the bytes each message came or went in, and
    each of them once more decoded, on its type's channel."""
    log = chain_run[3] / "smoke.mcap"
    links = [(link, direction) for link in ("gcs", "truth") for direction in ("rx", "tx")]
    parser = mavlink.MAVLink(None)
    kinds: dict[str, set[str]] = {}
    with open(log, "rb") as f:
        raw_topics = [f"/mavlink/raw/{link}/{direction}" for link, direction in links]
        for _, channel, message in make_reader(f).iter_messages(topics=raw_topics):
            frames = parser.parse_buffer(message.data) or []
            assert len(frames) == 1, (channel.topic, message.data)
            assert bytes(frames[0].get_msgbuf()) == message.data, channel.topic
            kinds.setdefault(channel.topic, set()).add(frames[0].get_type())
    info = log_info(log)
    for link, direction in links:
        raw = f"/mavlink/raw/{link}/{direction}"
        decoded = {topic.rsplit("/", 1)[1]: c["count"] for topic, c in info.channels.items()
                   if topic.startswith(f"/mavlink/{link}/{direction}/")}
        assert sum(decoded.values()) == info.channels[raw]["count"], raw
        assert set(decoded) == kinds[raw], raw


def test_action_sent_on_time_and_echoed(chain_run):
    records = read_records(chain_run[3] / "smoke.mcap", {"/events", "/controller"})
    actions = [e for e in records["/events"] if e.get("changes", {}).get("beta_ref_deg")]
    assert len(actions) == 1 and 60.0 <= actions[0]["t_s"] < 60.1
    echoes = [c for c in records["/controller"] if "beta_ref_deg" in c]
    assert abs(echoes[-1]["beta_ref_deg"] - 5.0) < 1e-4
    assert all(abs(c["beta_ref_deg"] - 4.5) < 1e-4 for c in echoes if c["t_s"] < 59.9)


def test_truth_in_the_log_matches_the_npz(chain_run):
    out = chain_run[3]
    truth = read_records(out / "smoke.mcap", {"/truth"})["/truth"]
    series = np.load(out / "timeseries.npz")
    assert series["t_s"].size == len(truth)
    assert np.allclose(series["beta_deg"], [r["beta_deg"] for r in truth])
    assert np.all(np.isfinite(series["tension_n"])) and np.all(series["tension_n"] > 100)


def test_independent_reader_sees_every_channel_and_count(chain_run):
    node = shutil.which("node")
    assert node, "Node.js is needed for the independent MCAP check (see README)"
    assert (JS / "node_modules" / "@mcap" / "core").exists(), \
        "run `npm ci --prefix tests/mcap_js` (the README's test command does)"
    log = chain_run[3] / "smoke.mcap"
    proc = subprocess.run([node, str(JS / "read_mcap.mjs"), str(log)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    seen = json.loads(proc.stdout)
    info = log_info(log)
    assert seen["channels"] == info.channels
    assert seen["jsonFailed"] == 0 and seen["jsonParsed"] > 10000
    assert int(seen["startNs"]) == info.start_ns and int(seen["endNs"]) == info.end_ns
    assert set(seen["metadata"]) == set(info.metadata)


def test_plot_redraws_the_figures_from_the_log(chain_run, tmp_path):
    proc = autogyro("plot", str(chain_run[3] / "smoke.mcap"), "--out", str(tmp_path),
                    timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "attitude_control.png").stat().st_size > 1000
    assert (tmp_path / "rotor_states.png").stat().st_size > 1000
    assert (tmp_path / "estimator.png").stat().st_size > 1000


def test_log_info_command_and_a_missing_file(chain_run, tmp_path):
    ok = autogyro("log", "info", str(chain_run[3] / "smoke.mcap"), timeout=60)
    assert ok.returncode == 0 and "/scene/vehicle" in ok.stdout
    missing = autogyro("log", "info", str(tmp_path / "nope.mcap"), timeout=60)
    assert missing.returncode == 2 and "no such file" in missing.stderr
    assert "Traceback" not in missing.stderr


@pytest.mark.reliability
def test_sigkill_of_the_runner_leaves_a_recoverable_log(tmp_path, reliability):
    proc = _runner("scenarios/smoke.toml", "--out", str(tmp_path))
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:  # non-tty progress: a line every tenth of the run
        line = proc.stderr.readline()
        words = line.split()
        if words and words[0].endswith("/120") and float(words[0].split("/")[0]) >= 36:
            break
        assert line or proc.poll() is None, "the runner ended before it could be killed"
    killed_at = float(words[0].split("/")[0])
    proc.send_signal(signal.SIGKILL)  # the runner only: its children must follow by themselves
    proc.wait(10)
    _wait_for_children_to_go(tmp_path)
    part = tmp_path / "smoke.mcap.part"
    assert part.exists() and not (tmp_path / "smoke.mcap").exists()
    with pytest.raises(LogError):
        log_info(part)  # unfinished: no summary
    result = recover(part)
    info = log_info(result.path)
    assert result.messages == info.messages > 1000
    assert info.channels["/truth"]["count"] >= 300
    sitl_end = json.loads((tmp_path / "sitl_stats.json").read_text())["sim_time_s"]
    assert sitl_end >= killed_at - 0.5  # the progress line rounds to whole seconds
    log_end = info.end_ns * 1e-9
    # The log's promise, on the station's own clock: at most its last simulated second lost.
    # The station had seen killed_at (less the progress line's rounding) before the kill.
    assert log_end >= killed_at - 0.5 - 1.0
    # Against the SITL's clock the link's lag comes on top: the station reads what the SITL
    # sent a moment later (one CI run: 1.09 s behind at the kill, 36.0 against 37.09 s).
    assert log_end >= sitl_end - 2.0
    reliability("scenario runner killed", "SIGKILL of `autogyro run` mid-run", 1,
                f"children followed it; `autogyro log recover` kept {result.messages} messages "
                f"up to t = {log_end:.2f} s of {sitl_end:.2f} s simulated")


def _wait_for_children_to_go(out: Path, timeout_s: float = 15.0) -> None:
    """The SITL and the flight controller die with the runner (PR_SET_PDEATHSIG)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        alive = subprocess.run(["pgrep", "-f", str(out)], capture_output=True, text=True)
        if not alive.stdout.strip():
            return
        time.sleep(0.2)
    raise AssertionError(f"processes of the killed run still alive: {alive.stdout}")
