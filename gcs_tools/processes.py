"""Starting and stopping the SITL and flight-controller processes of one chain run.

Each process is `python -m sitl` / `python -m flight_controller` with every port given
explicitly (chosen free by the runner), told to die with the runner (PR_SET_PDEATHSIG), so a
killed runner leaves no orphan holding ports, and in a process group of its own, so a
terminal's Ctrl-C reaches the runner alone and the runner stops them in order (the SITL first:
a flight controller that died of the same Ctrl-C first was a "crash" instead of an
interrupt). A user's own flight controller (`--fc-command`) is started the same way from its
command line, in a process group of its own (stopping it stops whatever it started), with its
output in a file of the run directory.
"""

from __future__ import annotations

import ctypes
import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

PR_SET_PDEATHSIG = 1


class ProcessError(RuntimeError):
    """A process failed to start or died; the message carries its last words."""


def _die_with_parent() -> None:
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:  # not Linux: the runner's own cleanup still stops the children
        pass


@dataclass
class Child:
    """One running process and the tail of what it said on stderr (or wrote to output_file)."""

    name: str
    popen: subprocess.Popen
    lines: list = field(default_factory=list)
    output_file: Path | None = None  # a user's command writes here instead of a pipe
    group: bool = False  # signals go to its whole process group

    def _pump(self) -> None:
        for line in self.popen.stderr:
            self.lines.append(line.rstrip("\n"))
            del self.lines[:-200]

    def tail(self, n: int = 8) -> str:
        if self.output_file is not None and self.output_file.exists():
            text = self.output_file.read_text(encoding="utf-8", errors="replace")
            return "\n".join(text.splitlines()[-n:])
        return "\n".join(self.lines[-n:])

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def stop(self, timeout: float = 10.0) -> int:
        """SIGTERM (a clean shutdown), then SIGKILL if it does not go."""
        if self.popen.poll() is None:
            self._signal(signal.SIGTERM)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                self._signal(signal.SIGKILL)
                self.popen.wait(5.0)
        if self.group:
            self._signal(signal.SIGKILL)  # whatever it started and left behind
        return self.popen.returncode

    def _signal(self, signum: int) -> None:
        try:
            if self.group:
                os.killpg(self.popen.pid, signum)
            else:
                self.popen.send_signal(signum)
        except ProcessLookupError:
            pass


def start(name: str, module_args: list[str], ready_prefix: str, timeout_s: float,
          log_path: Path | None = None) -> Child:
    """Starts `python -m ...`, waits for its ready line, then keeps reading its stderr."""
    popen = subprocess.Popen([sys.executable, "-m", *module_args], stdin=subprocess.DEVNULL,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_die_with_parent, process_group=0)
    child = Child(name, popen)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = popen.stderr.readline()
        if line:
            child.lines.append(line.rstrip("\n"))
        if line.startswith(ready_prefix):
            threading.Thread(target=child._pump, daemon=True).start()
            return child
        if not line and popen.poll() is not None:
            raise ProcessError(f"{name} exited with code {popen.returncode} before it was "
                               f"ready:\n{child.tail()}")
    child.stop()
    raise ProcessError(f"{name} was not ready after {timeout_s:.0f} s:\n{child.tail()}")


def start_sitl(params_file: Path, faults_file: Path, beta_deg: float, seed: int, speed: str,
               hil_port: int, truth_port: int, trim_file: Path, duration_s: float | None,
               stats_file: Path) -> Child:
    """duration_s None: the SITL flies until it is stopped (SIGTERM)."""
    duration = [] if duration_s is None else ["--duration", repr(float(duration_s))]
    return start("autogyro-sitl",
                 ["sitl", "--params", str(params_file), "--faults", str(faults_file),
                  "--beta", repr(float(beta_deg)), "--seed", str(seed),
                  "--speed", speed, "--hil-port", str(hil_port), "--truth-port",
                  str(truth_port), "--trim-file", str(trim_file), *duration,
                  "--stats", str(stats_file)],
                 "autogyro-sitl: ready", timeout_s=180.0)


def read_trim(trim_file: Path) -> dict:
    return json.loads(trim_file.read_text())


def start_fc(hil_port: int, gcs_ports: list[int], beta_ref_deg: float, rate_hz: float,
             brakes_nm: list[float], param_file: Path, stats_file: Path) -> Child:
    """The runner stops it (SIGTERM) when the SITL has finished; --idle-exit is the backstop."""
    stations = [arg for port in gcs_ports for arg in ("--gcs-port", str(port))]
    return start("autogyro-fc",
                 ["flight_controller", "--sitl-port", str(hil_port), *stations,
                  "--beta", repr(beta_ref_deg), "--rate", repr(rate_hz),
                  f"--initial-brakes={brakes_nm[0]!r},{brakes_nm[2]!r}", "--param-file",
                  str(param_file),
                  "--idle-exit", "30", "--stats", str(stats_file)],
                 "autogyro-fc: ready", timeout_s=120.0)


FC_COMMAND_PLACEHOLDERS = ("hil_port", "gcs_port", "sitl_host", "trim_file")


def fc_command_words(command: str, values: dict[str, str]) -> list[str]:
    """The user's command line, split as a shell would (but run without one), with {hil_port},
    {gcs_port}, {sitl_host} and {trim_file} replaced; other braces are left alone."""
    words = shlex.split(command)
    if not words:
        raise ProcessError("--fc-command is empty")
    for name in FC_COMMAND_PLACEHOLDERS:
        words = [w.replace("{" + name + "}", values[name]) for w in words]
    return words


def start_fc_command(command: str, hil_port: int, gcs_port: int, host: str, trim_file: Path,
                     output_file: Path) -> Child:
    """A user's flight controller: the ports in its environment (AUTOGYRO_HIL_PORT,
    AUTOGYRO_GCS_PORT, AUTOGYRO_SITL_HOST, AUTOGYRO_TRIM_FILE) and as placeholders. It has no
    ready line: the runner knows it is flying when the SITL's clock advances (lockstep)."""
    values = {"hil_port": str(hil_port), "gcs_port": str(gcs_port), "sitl_host": host,
              "trim_file": str(trim_file)}
    env = {**os.environ, **{f"AUTOGYRO_{k.upper()}": v for k, v in values.items()}}
    words = fc_command_words(command, values)
    with open(output_file, "wb") as output:
        try:
            popen = subprocess.Popen(words, stdin=subprocess.DEVNULL, stdout=output,
                                     stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                     preexec_fn=_die_with_parent)
        except OSError as err:
            raise ProcessError(f"--fc-command {command!r} could not start: {err}") from None
    return Child("--fc-command", popen, output_file=output_file, group=True)
