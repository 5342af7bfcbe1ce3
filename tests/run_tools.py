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
