"""`autogyro run --fc-command`: a flight controller that is not ours (examples/pymavlink_fc.py,
plain pymavlink) flies a scenario through the chain, finding its ports as placeholders and its
trim in the environment; one that dies ends the run with its own last words."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs_tools.cli import main as autogyro
from gcs_tools.flight_log import log_info
from gcs_tools.processes import fc_command_words
from tests.run_tools import mavlogdump

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "pymavlink_fc.py"
OWN_FC = ROOT / "tests" / "scenarios" / "own_fc.toml"


def _run(out: Path, fc_command: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gcs_tools.cli", "run", str(OWN_FC), "--out",
                           str(out), "--quiet", "--fc-command", fc_command], cwd=ROOT,
                          capture_output=True, text=True, timeout=1800)


def test_placeholders_are_filled_and_other_braces_kept():
    words = fc_command_words("my_fc --hil {hil_port} --gcs={gcs_port} '{not ours}' {sitl_host}",
                             {"hil_port": "4560", "gcs_port": "14540", "sitl_host": "127.0.0.1",
                              "trim_file": "/t.json"})
    assert words == ["my_fc", "--hil", "4560", "--gcs=14540", "{not ours}", "127.0.0.1"]


def test_station_ports_are_refused_with_a_command_of_ones_own(capsys):
    code = autogyro(["run", str(OWN_FC), "--fc-command", "my_fc", "--station-port", "14550"])
    assert code == 2 and "--station-port is for autogyro-fc" in capsys.readouterr().err


def test_the_example_controller_flies_the_scenario(tmp_path):
    command = (f"{shlex.quote(sys.executable)} {shlex.quote(str(EXAMPLE))} "
               "--hil-port {hil_port} --gcs-port {gcs_port}")
    proc = _run(tmp_path, command)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "controlled" and summary["failure"] is None
    info = log_info(tmp_path / "own_fc.mcap")
    assert info.duration_s >= 19.5 and info.channels["/truth"]["count"] >= 190
    assert info.metadata["run"]["flight_controller"] == command
    series = np.load(tmp_path / "timeseries.npz")
    assert np.ptp(series["u1_nm"]) > 0.01  # its law moved the brakes
    assert series["beta_deg"][-1] > 4.5  # toward the step to 5 deg it read from the station
    assert not (tmp_path / "fc_stats.json").exists()
    kinds = {line.split()[2] for line in mavlogdump(tmp_path / "own_fc.tlog")}
    assert {"HEARTBEAT", "SET_ATTITUDE_TARGET"} <= kinds  # its heartbeats, our commands


def test_a_controller_that_dies_ends_the_run_with_its_output(tmp_path):
    dying = f"{shlex.quote(sys.executable)} -c \"print('no luck here'); raise SystemExit(3)\""
    proc = _run(tmp_path, dying)
    assert proc.returncode == 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failure"].startswith("--fc-command exited with code 3")
    assert "no luck here" in summary["failure"]
    assert "no luck here" in (tmp_path / "fc_command.log").read_text()
