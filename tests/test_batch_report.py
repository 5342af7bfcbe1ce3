"""`autogyro batch`'s reports from made-up rows (no processes): seeds, the CSV, junit.xml
against the JUnit schema CI servers read (tests/junit-10.xsd), the statistics of summary.md."""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import pytest

from gcs_tools.batch import batch_tasks
from gcs_tools.batch_cli import parse_seeds
from gcs_tools.batch_report import check_statistics, write_csv, write_junit, write_markdown
from gcs_tools.offline import SIGNALS
from gcs_tools.scenario import Check, load_scenario

ROOT = Path(__file__).resolve().parents[1]
SHORT = ROOT / "tests" / "scenarios" / "short.toml"
SCHEMA = ROOT / "tests" / "junit-10.xsd"


def validate_junit(path: Path) -> None:
    """Raises (naming the line) unless the file is valid against tests/junit-10.xsd."""
    etree = pytest.importorskip("lxml.etree")
    schema = etree.XMLSchema(etree.parse(str(SCHEMA)))
    schema.assertValid(etree.parse(str(path)))


def _row(seed: int, values: list, passed: list, outcome: str = "controlled") -> dict:
    scenario = load_scenario(SHORT, SIGNALS)
    checks = [{"name": c.name, "value": v, "passed": p}
              for c, v, p in zip(scenario.checks, values, passed)]
    return {"scenario": "short", "seed": seed, "outcome": outcome,
            "passed": all(passed) and outcome == "controlled", "wall_time_s": 12.5 + seed,
            "run_dir": f"/runs/short/seed-{seed}", "checks": checks}


@pytest.fixture()
def report(tmp_path):
    rows = [_row(1, [0.05, 4.9, 0.2], [True, True, True]),
            _row(2, [0.07, 4.6, 0.3], [True, False, True], "degraded"),
            _row(3, [], [], "crashed: autogyro-sitl exited with code 3 at t = 4.00 s")]
    scenarios = {"short": load_scenario(SHORT, SIGNALS)}
    write_csv(rows, scenarios, tmp_path / "batch.csv")
    write_junit(rows, scenarios, tmp_path / "junit.xml", 40.0)
    write_markdown(rows, scenarios, tmp_path / "summary.md", 40.0)
    return tmp_path


def test_seeds_are_inclusive_ranges_numbers_or_lists():
    assert parse_seeds("1:8") == list(range(1, 9))
    assert parse_seeds("5") == [5]
    assert parse_seeds("1:3,9,2") == [1, 2, 3, 9]
    for bad in ("8:1", "x", "1:", "-1:2", ""):
        with pytest.raises(argparse.ArgumentTypeError, match="--seeds"):
            parse_seeds(bad)


def test_each_task_carries_its_seed_in_the_scenario_text(tmp_path):
    scenario = load_scenario(SHORT, SIGNALS)
    tasks = batch_tasks([scenario], [3, 4], tmp_path)
    assert [(t.seed, Path(t.run_dir).name) for t in tasks] == [(3, "seed-3"), (4, "seed-4")]
    assert "seed = 4" in tasks[1].text and "seed = 1" not in tasks[1].text
    assert batch_tasks([scenario], None, tmp_path)[0].seed == 1  # the scenario's own


def test_csv_has_one_row_per_run_and_a_column_per_check(report):
    with open(report / "batch.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["seed"] for r in rows] == ["1", "2", "3"]
    assert rows[1]["outcome"] == "degraded" and rows[1]["beta rises toward 5 deg"] == "4.6"
    assert rows[2]["beta rises toward 5 deg"] == ""  # not judged: the run crashed
    assert float(rows[0]["wall_time_s"]) == 13.5


def test_junit_is_valid_and_says_what_failed_with_the_value(report):
    validate_junit(report / "junit.xml")
    from xml.etree import ElementTree as ET
    suites = ET.parse(report / "junit.xml").getroot()
    suite = suites.find("testsuite")
    assert suite.get("name") == "short"
    assert suite.get("tests") == str(3 * (1 + 3))  # per seed: the run and each check
    assert (suite.get("failures"), suite.get("errors")) == ("1", "4")  # 1 check; crash + 3
    failure = suite.find(".//testcase[@name='beta rises toward 5 deg [seed 2]']/failure")
    assert "= 4.6" in failure.get("message") and "[4.7, inf]" in failure.get("message")
    crash = suite.find(".//testcase[@name='run completes [seed 3]']/error")
    assert "exited with code 3" in crash.get("message")


def test_the_schema_refuses_what_jenkins_would(tmp_path):
    etree = pytest.importorskip("lxml.etree")
    bad = tmp_path / "bad.xml"
    bad.write_text('<testsuites><testsuite name="x" failures="0" errors="0">'
                   '<testcase name="a"/></testsuite></testsuites>')  # no tests="..."
    with pytest.raises(etree.DocumentInvalid):
        validate_junit(bad)


def test_statistics_look_toward_the_bound():
    at_most = Check("c", "chi_deg", "max_abs", 0, 1, max=1.0)
    stats = check_statistics(at_most, [0.1, 0.2, 0.9, math.nan])
    assert stats["n"] == 3 and stats["worst"] == 0.9 and stats["p95"] > 0.8
    at_least = Check("c", "beta_deg", "mean", 0, 1, min=4.7)
    stats = check_statistics(at_least, [4.9, 5.0, 4.75])
    assert stats["worst"] == 4.75 and stats["p95"] < 4.8
    both = Check("c", "beta_deg", "mean", 0, 1, min=0.0, max=10.0)
    assert check_statistics(both, [1.0, 2.0, 9.5])["worst"] == 9.5
    assert check_statistics(both, [0.5, 5.0, 6.0])["worst"] == 0.5
    assert math.isnan(check_statistics(at_most, [math.nan])["mean"])


def test_markdown_has_every_check_and_the_runs_that_did_not_pass(report):
    text = (report / "summary.md").read_text()
    assert "| beta rises toward 5 deg | [4.7, inf] | 4.75 | 4.6 |" in text
    assert "1/3" in text  # that check passed for seed 1 only
    assert "seed 3: crashed: autogyro-sitl exited with code 3" in text
    assert "1 controlled, 1 degraded, 1 crashed" in text
