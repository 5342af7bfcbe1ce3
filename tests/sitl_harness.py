"""Starting real SITL and flight-controller processes on free loopback ports, for the tests."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time
from pathlib import Path

from mavlink_io.endpoint import free_udp_ports

ROOT = Path(__file__).resolve().parents[1]


def free_ports(n: int) -> list[int]:
    return free_udp_ports(n)


def _start_and_wait(args: list[str], ready_prefix: str, timeout: float):
    """Starts `python -m ARGS` and waits for the line that says it is ready."""
    proc = subprocess.Popen([sys.executable, "-m", *args], cwd=ROOT, stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if line.startswith(ready_prefix):
            proc.ready_line = line  # which ports it bound, for tests that aim at them
            return proc
        seen.append(line)
        if not line and proc.poll() is not None:
            raise RuntimeError(f"{args[0]} exited {proc.returncode}: {''.join(seen)}")
    proc.kill()
    raise RuntimeError(f"{args[0]} did not become ready")


def start_sitl(hil_port: int, truth_port: int, *args: str, ready_timeout: float = 120.0):
    """Starts `python -m sitl` and waits for its ready line; returns the Popen."""
    return _start_and_wait(["sitl", "--hil-port", str(hil_port), "--truth-port",
                            str(truth_port), *args], "autogyro-sitl: ready", ready_timeout)


def start_minimal_fc(hil_port: int, *args: str):
    return subprocess.Popen([sys.executable, "-m", "sitl.minimal_fc", "--sitl-port",
                             str(hil_port), *args], cwd=ROOT, stderr=subprocess.PIPE, text=True)


def finish(proc, timeout: float = 120.0) -> tuple[int, str]:
    _, err = proc.communicate(timeout=timeout)
    return proc.returncode, err


def run_pair(tmp_path: Path, name: str, sitl_args=(), fc_args=()) -> dict:
    """SITL (--speed max unless given) with the minimal FC; returns the SITL's stats."""
    hil, truth = free_ports(2)
    stats = tmp_path / f"{name}.json"
    fc = start_minimal_fc(hil, *fc_args)
    sitl = start_sitl(hil, truth, "--stats", str(stats), *sitl_args)
    code, err = finish(sitl)
    finish(fc)
    assert code == 0, err
    return json.loads(stats.read_text())


def start_fc(hil_port: int, *args: str, ready_timeout: float = 60.0):
    """Starts `python -m flight_controller` and waits for its ready line."""
    return _start_and_wait(["flight_controller", "--sitl-port", str(hil_port), *args],
                           "autogyro-fc: ready", ready_timeout)


def free_instance() -> int:
    """An --instance whose ground-station ports (14550 + 10 N, 14540 + 10 N) are free."""
    for n in range(37, 100, 7):
        if all(_free(14550 + 10 * n + d) for d in (0, -10)):
            return n
    raise RuntimeError("no free instance")


def _free(port: int) -> bool:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.bind(("127.0.0.1", port))
        return True
    except OSError:
        return False
    finally:
        s.close()
