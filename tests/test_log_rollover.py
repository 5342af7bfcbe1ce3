"""Logs that roll over (gcs_tools/flight_log.py): a log split by size or by simulated time is
NAME.001.mcap, NAME.002.mcap, ..., each a complete MCAP file (ours and @mcap/core read each),
with every message of every channel exactly once across them, in order, and the sequence
numbers going on; `autogyro log info` and `autogyro plot` take the run folder."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader

from gcs_tools.flight_log import FlightLog, log_files, log_info, read_records
from tests.sitl_harness import ROOT, autogyro

JS = ROOT / "tests" / "mcap_js"
STEP_S = 0.1


def _fly_log(path, seconds: float, **split) -> FlightLog:
    """A log like a run's: /truth at 10 Hz and a raw channel, over `seconds` simulated."""
    log = FlightLog(path, {"run": {"seed": "1"}}, **split)
    rng = np.random.default_rng(3)
    for k in range(round(seconds / STEP_S)):
        t_ns = int(round(k * STEP_S * 1e9))
        log.record("/truth", t_ns, {"t_s": k * STEP_S, "beta_deg": 4.5 + 1e-3 * k,
                                    "z_c_m": 900.0, "noise": float(rng.normal())})
        log.write("/mavlink/raw/gcs/rx", t_ns, rng.bytes(40), encoding="mavlink")
    log.close()
    return log


def test_a_log_split_by_size_keeps_every_message_once_and_in_order(tmp_path):
    log = _fly_log(tmp_path / "run.mcap", 300.0, split_bytes=8_000)
    names = [p.name for p in log.files]
    assert len(names) >= 4 and names == [f"run.{i:03d}.mcap" for i in range(1, len(names) + 1)]
    assert not (tmp_path / "run.mcap").exists() and not list(tmp_path.glob("*.part"))
    infos = [log_info(p) for p in log.files]  # each part complete, with the run's metadata
    assert all(i.metadata["run"] == {"seed": "1"} for i in infos)
    assert infos[1].metadata["part"] == {"index": "2", "previous": "run.001.mcap"}
    assert sum(i.channels["/truth"]["count"] for i in infos) == 3000
    truth = read_records(tmp_path, {"/truth"})["/truth"]  # the folder reads as one log
    assert [r["t_s"] for r in truth] == pytest.approx([k * STEP_S for k in range(3000)])
    sequences = []
    for path in log.files:
        with open(path, "rb") as f:
            sequences += [m.sequence for _, ch, m in make_reader(f).iter_messages()
                          if ch.topic == "/truth"]
    assert sequences == list(range(3000))


def test_a_log_split_by_simulated_time_and_one_that_never_splits(tmp_path):
    (tmp_path / "a").mkdir()
    timed = _fly_log(tmp_path / "a" / "run.mcap", 200.0, split_s=60.0)
    spans = [log_info(p).duration_s for p in timed.files]
    assert len(spans) == 4 and all(s <= 61.0 for s in spans)  # a flush every simulated second
    (tmp_path / "b").mkdir()
    whole = _fly_log(tmp_path / "b" / "run.mcap", 200.0, split_bytes=10**9)
    assert [p.name for p in whole.files] == ["run.mcap"]
    assert log_files(tmp_path / "b") == [tmp_path / "b" / "run.mcap"]


def test_each_part_reads_with_the_independent_reader(tmp_path):
    node = shutil.which("node")
    if node is None or not (JS / "node_modules" / "@mcap" / "core").exists():
        pytest.skip("Node.js and `npm ci --prefix tests/mcap_js` are needed")
    log = _fly_log(tmp_path / "run.mcap", 120.0, split_bytes=8_000)
    for path in log.files:
        proc = subprocess.run([node, str(JS / "read_mcap.mjs"), str(path)], capture_output=True,
                              text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["channels"] == log_info(path).channels


@pytest.mark.slow
def test_log_info_takes_the_run_folder(tmp_path):
    _fly_log(tmp_path / "run.mcap", 100.0, split_bytes=8_000)
    done = autogyro("log", "info", str(tmp_path), timeout=120)
    assert done.returncode == 0, done.stderr
    assert "run.001.mcap:" in done.stdout and "all " in done.stdout
    total = [line for line in done.stdout.splitlines() if line.strip().startswith("/truth")]
    assert total[-1].split()[1] == "1000"  # the total over the parts


@pytest.mark.slow
def test_a_chain_run_whose_log_rolls_over_is_judged_from_all_its_parts(tmp_path):
    done = autogyro("run", str(ROOT / "tests" / "scenarios" / "short.toml"), "--out",
                    str(tmp_path), "--log-split-s", "10", timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    parts = [tmp_path / name for name in map(lambda p: p.split("/")[-1], summary["log_files"])]
    assert len(parts) >= 3 and all(p.exists() for p in parts)
    truth = read_records(parts, {"/truth"})["/truth"]
    series = np.load(tmp_path / "timeseries.npz")
    assert len(truth) == series["t_s"].size  # every record of every part, judged
    assert series["t_s"][-1] >= summary["duration_s"] - 0.2
