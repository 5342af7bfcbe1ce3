"""`autogyro batch` with real chain runs: two seeds of tests/scenarios/short.toml (and of a
scenario that must fail) on local workers, then the same seeds on a real Dask scheduler and
workers on loopback; the same outcomes, junit.xml valid against tests/junit-10.xsd."""

from __future__ import annotations

import csv
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from tests.dask_cluster import local_cluster
from tests.test_batch_report import validate_junit

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests" / "scenarios" / "short.toml"
IMPOSSIBLE = '''name = "impossible"
duration_s = 3
[[checks]]
name = "the tether goes slack"
signal = "tension_n"
stat = "min"
max = 1.0
'''


def batch(out: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_tools.cli", "batch", *args, "--seeds",
                           "1:2", "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=3600)


def rows(out: Path) -> list[dict]:
    with open(out / "batch.csv") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("batch_local")
    impossible = out / "impossible.toml"
    impossible.write_text(IMPOSSIBLE)
    return batch(out, str(SHORT), str(impossible), "--workers", "2"), out


def test_every_seed_of_every_scenario_runs_and_a_failure_exits_1(local):
    proc, out = local
    assert proc.returncode == 1, proc.stdout + proc.stderr
    table = rows(out)
    assert [(r["scenario"], r["seed"]) for r in table] == [
        ("short", "1"), ("short", "2"), ("impossible", "1"), ("impossible", "2")]
    assert [r["outcome"] for r in table] == ["controlled"] * 2 + ["degraded"] * 2
    assert float(table[2]["the tether goes slack"]) > 100.0  # the value that failed
    holds = [float(r["beta holds 4.5 deg from trim"]) for r in table[:2]]
    assert holds[0] != holds[1]  # the seed changes the sensor noise, so the flight
    for seed in (1, 2):
        run = out / "short" / f"seed-{seed}"
        assert f"seed = {seed}" in (run / "scenario.toml").read_text()
        for name in ("short.mcap", "short.tlog", "summary.json", "run.log"):
            assert (run / name).stat().st_size > 0, name


def test_junit_is_valid_with_a_suite_per_scenario(local):
    out = local[1]
    validate_junit(out / "junit.xml")
    suites = {s.get("name"): s for s in ET.parse(out / "junit.xml").getroot()}
    assert set(suites) == {"short", "impossible"}
    short, impossible = suites["short"], suites["impossible"]
    assert (short.get("tests"), short.get("failures"), short.get("errors")) == ("8", "0", "0")
    assert (impossible.get("failures"), impossible.get("errors")) == ("2", "0")
    failure = impossible.find(".//testcase[@name='the tether goes slack [seed 2]']/failure")
    assert "min of tension_n" in failure.get("message") and "[-inf, 1]" in failure.get("message")


def test_summary_has_the_statistics_across_seeds(local):
    text = (local[1] / "summary.md").read_text()
    assert "## short" in text and "## impossible" in text
    assert "| beta rises toward 5 deg | [4.7, inf] |" in text and "2/2 |" in text
    assert "| the tether goes slack | [-inf, 1] |" in text and "0/2 |" in text


def test_dask_cluster_gives_the_local_outcomes(local, tmp_path):
    pytest.importorskip("distributed")
    with local_cluster(tmp_path) as address:
        proc = batch(tmp_path / "out", str(SHORT), "--dask", address)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    validate_junit(tmp_path / "out" / "junit.xml")
    remote = {(r["scenario"], r["seed"]): r["outcome"] for r in rows(tmp_path / "out")}
    here = {(r["scenario"], r["seed"]): r["outcome"] for r in rows(local[1])
            if r["scenario"] == "short"}
    assert remote == here
