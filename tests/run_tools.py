"""Looking at chain runs from outside: their processes, and their .tlog through pymavlink."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def processes_mentioning(text: str) -> list[int]:
    """Live processes whose command line contains `text` (a run directory, say)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            state = (entry / "stat").read_text().split(")")[-1].split()[0]
        except OSError:
            continue
        if text in cmdline and state != "Z":
            pids.append(int(entry.name))
    return pids


def mavlogdump(tlog: Path) -> list[str]:
    """The message lines pymavlink's mavlogdump.py prints for a .tlog."""
    proc = subprocess.run([sys.executable, "-m", "pymavlink.tools.mavlogdump", "--dialect",
                           "common", str(tlog)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return [line for line in proc.stdout.splitlines() if line.strip()]


def flown_offline(path: Path):
    """(scenario, offline run) of a scenario file."""
    from gcs_tools.offline import SIGNALS, run_offline
    from gcs_tools.scenario import load_scenario

    scenario = load_scenario(path, SIGNALS)
    return scenario, run_offline(scenario)


def check_results(scenario, run) -> list[dict]:
    """Each of the scenario's checks judged on an offline run's series."""
    from gcs_tools.verdict import evaluate_check

    return [evaluate_check(c, run.timeseries, scenario.record_interval_s)
            for c in scenario.checks]


def chain_summary(path: Path, out: Path) -> tuple[dict, Path]:
    """`autogyro run PATH --out OUT` through the chain, which must exit 0: (summary, OUT)."""
    import json

    from tests.sitl_harness import autogyro

    done = autogyro("run", str(path), "--out", str(out), timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads((out / "summary.json").read_text()), out
