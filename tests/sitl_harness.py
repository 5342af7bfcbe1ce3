"""Starting the real processes for the tests: the SITL, the flight controller, the minimal FC,
the lossy proxy and the `autogyro` command, on free loopback ports.

Every long-running process is `python -m MODULE` from the repository root, started and waited
for until it prints its ready line (`start`), its stderr read by a thread from then on (so a
chatty process never blocks on a full pipe), told to die with the test process
(PR_SET_PDEATHSIG), and remembered: `finish` waits for one and returns (exit code, stderr),
`stop` ends those still running (SIGTERM, then SIGKILL), `stop_all` ends any a test left.

    hil, truth = free_ports(2)
    fc = start_fc(hil, "--gcs-port", str(station.port), "--stats", str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "max", "--duration", "30")
    code, err = finish(sitl)
"""

from __future__ import annotations

import ctypes
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from mavlink_io.endpoint import free_udp_ports

ROOT = Path(__file__).resolve().parents[1]
PR_SET_PDEATHSIG = 1
_RUNNING: list[subprocess.Popen] = []


def free_ports(n: int) -> list[int]:
    return free_udp_ports(n)


try:  # resolved here, so that the forked child only makes the call
    _PRCTL = ctypes.CDLL("libc.so.6", use_errno=True).prctl
except (OSError, AttributeError):  # not Linux: stop_all still ends them
    _PRCTL = None


def _die_with_parent() -> None:
    if _PRCTL is not None:
        _PRCTL(PR_SET_PDEATHSIG, signal.SIGTERM)


def _pump(proc: subprocess.Popen) -> None:
    for line in proc.stderr:
        proc.lines.append(line)


def start(module_args: list[str], ready_prefix: str | None, timeout: float = 60.0):
    """Starts `python -m MODULE_ARGS` in the repository root; with a ready_prefix, waits until
    a stderr line starts with it (kept as proc.ready_line). Returns the Popen."""
    proc = subprocess.Popen([sys.executable, "-m", *module_args], cwd=ROOT,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=_die_with_parent)  # noqa: PLW1509 (no lock is taken)
    proc.lines = []
    _RUNNING.append(proc)
    if ready_prefix is not None:
        deadline = time.monotonic() + timeout
        while True:
            line = proc.stderr.readline()
            if line.startswith(ready_prefix):
                proc.ready_line = line  # which ports it bound, for tests that aim at them
                break
            proc.lines.append(line)
            if not line and proc.poll() is not None:
                raise RuntimeError(f"{module_args[0]} exited {proc.returncode}: "
                                   f"{''.join(proc.lines)}")
            if time.monotonic() > deadline:
                stop(proc)
                raise RuntimeError(f"{module_args[0]} did not become ready within {timeout} s")
    proc.pump = threading.Thread(target=_pump, args=(proc,), daemon=True)
    proc.pump.start()
    return proc


def start_sitl(hil_port: int, truth_port: int, *args: str, ready_timeout: float = 120.0):
    """`python -m sitl` on these ports, once it is ready (a cold start compiles the model)."""
    return start(["sitl", "--hil-port", str(hil_port), "--truth-port", str(truth_port), *args],
                 "autogyro-sitl: ready", ready_timeout)


def start_fc(hil_port: int, *args: str, ready_timeout: float = 60.0):
    """`python -m flight_controller` aimed at the SITL's HIL port, once it is ready."""
    return start(["flight_controller", "--sitl-port", str(hil_port), *args],
                 "autogyro-fc: ready", ready_timeout)


def start_minimal_fc(hil_port: int, *args: str):
    """`python -m sitl.minimal_fc` (it has no ready line: it heartbeats until answered)."""
    return start(["sitl.minimal_fc", "--sitl-port", str(hil_port), *args], None)


def start_proxy(listen_port: int, sitl_port: int, *args: str):
    """The lossy UDP proxy (tests/faults/lossy_proxy.py) between a flight controller sending
    to listen_port and the SITL's HIL port, once it is ready."""
    return start(["tests.faults.lossy_proxy", "--listen", str(listen_port), "--sitl-port",
                  str(sitl_port), *args], "lossy_proxy: ready", 30.0)


def finish(proc, timeout: float = 120.0) -> tuple[int, str]:
    """Waits for proc to end by itself; returns (exit code, everything it said on stderr)."""
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        stop(proc)
        raise
    proc.pump.join(10.0)
    if proc in _RUNNING:
        _RUNNING.remove(proc)
    return proc.returncode, "".join(proc.lines)


def stop(*procs, timeout: float = 10.0) -> None:
    """Ends each of procs still running: SIGTERM (a clean exit, stats written), then SIGKILL."""
    for proc in procs:
        if proc is not None and proc.poll() is None:
            proc.terminate()
    for proc in procs:
        if proc is None:
            continue
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout)
        if proc in _RUNNING:
            _RUNNING.remove(proc)


def stop_all() -> None:
    """Ends every process the harness started that still runs (conftest calls it at the end of
    each module and of the session)."""
    stop(*list(_RUNNING))


def run_pair(tmp_path: Path, name: str, sitl_args=(), fc_args=()) -> dict:
    """The SITL (with sitl_args) against the minimal FC; returns the SITL's stats."""
    hil, truth = free_ports(2)
    stats = tmp_path / f"{name}.json"
    fc = start_minimal_fc(hil, *fc_args)
    try:
        sitl = start_sitl(hil, truth, "--stats", str(stats), *sitl_args)
        code, err = finish(sitl)
        finish(fc)
    finally:
        stop(fc)
    assert code == 0, err
    return json.loads(stats.read_text())


def autogyro(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess:
    """`autogyro ARGS` (python -m gcs_tools.cli) to the end, output captured."""
    return subprocess.run([sys.executable, "-m", "gcs_tools.cli", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, check=False)


def start_autogyro(*args: str) -> subprocess.Popen:
    """`autogyro ARGS` running, its stdout and stderr pipes for the test to read."""
    proc = subprocess.Popen([sys.executable, "-m", "gcs_tools.cli", *args], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc
