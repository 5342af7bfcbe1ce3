"""Careless input, as a newcomer types it: every bad path and file the commands take, and options
that do not go together, give one line on stderr and exit 2, never a traceback. Each case is
the command line as typed ({tmp} is a scratch folder with the files below)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = {"autogyro": "gcs_tools.cli", "autogyro-sitl": "sitl", "autogyro-fc":
            "flight_controller"}
SMOKE = str(ROOT / "scenarios" / "smoke.toml")

CASES = [  # (command line, what the one line must say)
    (f"autogyro run {ROOT / 'scenarios'}", "is a directory, not a scenario file; in it: "),
    ("autogyro run {tmp}/empty.toml --offline", "duration_s is missing"),
    ("autogyro run {tmp}/binary.toml --offline", "cannot read it"),
    (f"autogyro run {SMOKE} --offline --out {{tmp}}/afile/run", "cannot be created"),
    (f"autogyro run {SMOKE} --offline --out {{tmp}}/afile", "exists and is not a directory"),
    (f"autogyro run {SMOKE} --offline --speed 4", "--speed is for runs through the chain"),
    (f"autogyro run {SMOKE} --offline --station-port 14550",
     "--station-port is for runs through the chain"),
    ("autogyro log info {tmp}", "no .mcap log in this folder (a run's log is"),
    ("autogyro log info {tmp}/afile", "is not an MCAP file"),
    ("autogyro log recover {tmp}/afile", "is not an MCAP file"),
    ("autogyro plot {tmp}", "no .mcap log in this folder (a run's log is"),
    ("autogyro plot {tmp}/afile", "is not an MCAP file"),
    ("autogyro params {tmp}", "is a directory"),
    ("autogyro-sitl --params {tmp}", "is a directory"),
    ("autogyro-sitl --faults {tmp}", "cannot read it (Is a directory)"),
    ("autogyro-fc --param-file {tmp}/bad.toml", "KP_BETA = -5 is out of range [0, 1e+06]"),
    ("autogyro-fc --param-file {tmp}/bad.json", "not valid JSON"),
    ("autogyro-fc --param-file {tmp}", "is a directory, not a parameter file"),
    ("autogyro-fc --param-file {tmp}/nowhere/p.toml", "its directory does not exist"),
    ("autogyro-fc --signing-key {tmp}", "cannot read it (Is a directory)"),
    ("autogyro-fc --rate 0", "--rate 0.0: must be in [1, 250] Hz"),
]


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("careless")
    (tmp / "empty.toml").write_text("")
    (tmp / "binary.toml").write_bytes(b"\xff\xfe\x00duration_s")
    (tmp / "afile").write_text("# not a log, not a folder\n")
    (tmp / "bad.toml").write_text("KP_BETA = -5\n")
    (tmp / "bad.json").write_text("{KP_BETA: 5\n")
    return tmp


def _run(line: str, tmp: Path) -> subprocess.CompletedProcess:
    program, *words = line.replace("{tmp}", str(tmp)).split()
    env = {**os.environ, "PYTHONPATH": str(ROOT)}  # this checkout, from another folder
    return subprocess.run([sys.executable, "-m", PROGRAMS[program], *words], cwd=tmp, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("line, message", CASES, ids=[c[0].split(" --")[0][:40] for c in CASES])
def test_one_line_and_exit_2(tmp, line, message):
    proc = _run(line, tmp)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0, proc.stderr
    assert message in proc.stderr, proc.stderr
    assert proc.stderr.startswith(f"{line.split()[0]}"), proc.stderr


def test_nothing_was_written_by_the_refused_runs(tmp):
    assert not (tmp / "runs").exists()
    assert not any(tmp.glob("*.recovered.mcap"))


@pytest.mark.parametrize("program", ["autogyro-sitl", "autogyro-fc"])
def test_version_and_help_name_their_values(tmp, program):
    version = _run(f"{program} --version", tmp)
    assert version.returncode == 0 and version.stdout.strip() == f"{program} 0.1.0"
    help_text = _run(f"{program} --help", tmp).stdout
    assert "--instance N" in help_text and "--sysid ID" in help_text
    assert "INSTANCE" not in help_text and "SITL_PORT" not in help_text
