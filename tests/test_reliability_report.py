"""docs/reliability.md is regenerated from the fault tests (tests/reliability.py), and keeps
the hand-written part below its marker (the soaks): a new table, the same long-run section."""

import subprocess
import sys
from types import SimpleNamespace

import pytest

from tests.reliability import KEPT_BELOW, Recorder, kept_part
from tests.sitl_harness import ROOT


def test_a_regenerated_report_keeps_the_hand_written_part():
    old = ROOT.joinpath("docs", "reliability.md").read_text()
    assert KEPT_BELOW in old and "## Soak" in kept_part(old)
    recorder = Recorder()
    recorder.record(SimpleNamespace(node=SimpleNamespace(nodeid="t.py::test_x")), "a fault",
                    "how", 3, "it held")
    recorder.outcomes["t.py::test_x"] = True
    new = recorder.markdown(kept_part(old))
    assert "| a fault | how | 3 | it held | `test_x` |" in new
    assert kept_part(new) == kept_part(old)
    assert "HIL link blackout" not in new.partition(KEPT_BELOW)[0]  # the table is replaced


KEPT_TEST = "test_a_regenerated_report_keeps_the_hand_written_part"  # a fast one to run


def test_the_report_refuses_workers_as_it_gathers_its_rows_in_one_process(tmp_path):
    report = tmp_path / "reliability.md"
    run = subprocess.run([sys.executable, "-m", "pytest", "-n", "2", "--reliability-report",
                          str(report), f"{__file__}::{KEPT_TEST}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert run.returncode == pytest.ExitCode.USAGE_ERROR, run.stdout + run.stderr
    assert "--reliability-report gathers its rows in one process" in run.stderr
    assert not report.exists()
