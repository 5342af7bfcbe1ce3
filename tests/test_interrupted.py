"""Ctrl-C during a run: exit 130, `outcome: interrupted`, the summary and figures of what was
flown, and the checks judged only where their windows were flown to the end: a window not
reached, or reached only in part (0-120 s after 80 s of flight), is `not reached`, neither a
pass nor a failure. (A chain run interrupted the same way: tests/test_readme_commands.py.)"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # real processes or long flights: the whole suite, not the fast tier

ROOT = Path(__file__).resolve().parents[1]


def smoke_offline(out: Path) -> subprocess.Popen:
    """`autogyro run scenarios/smoke.toml --offline` (120 s), its output piped."""
    return subprocess.Popen([sys.executable, "-m", "gcs_tools.cli", "run",
                             str(ROOT / "scenarios" / "smoke.toml"), "--offline", "--out",
                             str(out)], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def read_until_flown(proc: subprocess.Popen, flown_s: int, timeout_s: float = 600) -> list[str]:
    """Reads the run's stderr until a progress line (a tenth of the run apart) shows flown_s
    simulated seconds flown, or timeout_s has passed; returns the lines read."""
    deadline = time.monotonic() + timeout_s
    seen = []
    for line in proc.stderr:
        seen.append(line)
        flown = re.match(r"\s+(\d+)/120 s", line)
        if (flown and int(flown.group(1)) >= flown_s) or time.monotonic() > deadline:
            break
    return seen


def test_ctrl_c_offline(tmp_path):
    proc = smoke_offline(tmp_path)
    read_until_flown(proc, 72)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, out + err
    assert "Traceback" not in err and "outcome: interrupted" in out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and summary["passed"] is False
    checks = {c["name"]: c for c in summary["checks"]}
    assert checks["beta holds 4.5 deg from trim"]["passed"] is True  # 0-60 s: flown
    for name in ("beta reaches 5 deg", "roll and yaw stay small"):  # 100-120 s, 0-120 s
        assert checks[name]["passed"] is None and checks[name]["reached"] is False
        assert 72.0 <= checks[name]["flown_to_s"] < 120.0
    assert out.count("NOT REACHED") == 2 and "FAIL" not in out
    assert (tmp_path / "attitude_control.png").stat().st_size > 1000


def test_sigusr1_prints_the_stacks_and_the_run_goes_on(tmp_path):
    """`kill -USR1 PID` on a run that seems stuck: every thread's stack on stderr, and the run
    flies on to its end as if nothing had happened (the README's words)."""
    proc = smoke_offline(tmp_path)
    seen = read_until_flown(proc, 1)  # flying: a progress line past 0 s
    proc.send_signal(signal.SIGUSR1)
    out, err = proc.communicate(timeout=300)
    err = "".join(seen) + err
    assert proc.returncode == 0, out + err
    assert "(most recent call first)" in err and "gcs_tools/offline.py" in err, err
    assert json.loads((tmp_path / "summary.json").read_text())["passed"] is True


CTRL_C_INSIDE_A_LOG_WRITE = """
import os, signal, sys
from mcap.data_stream import RecordBuilder
from gcs_tools.cli import main

write8, calls = RecordBuilder.write8, [0]
def interrupting_write8(self, value):  # Ctrl-C between a message's fields, once in flight
    calls[0] += 1
    if calls[0] == 20000:
        os.kill(os.getpid(), signal.SIGINT)
    return write8(self, value)
RecordBuilder.write8 = interrupting_write8
sys.exit(main(sys.argv[1:]))
"""


def test_ctrl_c_inside_a_log_write_leaves_a_whole_log(tmp_path):
    """A chain run's Ctrl-C lands wherever the station is; inside the log writer (between a
    message's fields, as here) it once left a chunk with half a record that the run's own
    analysis could not read. The run now takes Ctrl-C between steps: exit 130, every record
    of the log readable, the summary `interrupted`."""
    proc = subprocess.run([sys.executable, "-c", CTRL_C_INSIDE_A_LOG_WRITE, "run",
                           str(ROOT / "scenarios" / "smoke.toml"), "--out", str(tmp_path),
                           "--quiet"], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 130, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    from gcs_tools.flight_log import read_records

    truth = read_records(tmp_path / "smoke.mcap", {"/truth"})["/truth"]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "interrupted"
    assert 1.0 < truth[-1]["t_s"] < 120.0 and len(truth) >= 10 * truth[-1]["t_s"] - 1
