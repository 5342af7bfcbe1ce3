"""Every command in README.md, run: each line of its shell blocks (```sh, and the plain ```
Usage block) and each line it tells a person to type at MAVProxy's prompt (```mavproxy) runs
here as a real process on real UDP sockets, and what the README promises of it is checked: the
exit code, the files it writes (there, and readable as what they claim to be) and what it says.

The lines are read from README.md. COMMANDS and MAVPROXY_LINES say how each is run and checked;
a README line missing from them fails, naming it, and so does an entry the README no longer
has. Each code block runs in a workspace of its own under tmp_path (a block's lines build on
each other: the log `autogyro run` writes is the one `autogyro log info` reads), laid out as a
clone's root: scenarios/ and examples/ linked to the repository's, an empty docs/, the README's
own my_vehicle.toml, the venv's scripts first on PATH and this checkout first on PYTHONPATH, so
that `runs/...` lands in tmp_path. A line runs verbatim unless its entry has `runs` (what is
run instead: a long scenario cut short, fewer seeds, a free port for a fixed one, a cluster of
our own for its address) and `why`; cut/ holds the long scenarios cut to CUT_S seconds with a
timeline of their own kind of event (CUT_TIMELINES).

The blocks are independent, so they run in lanes, CPU_LANES at a time, and the real-time
MAVProxy session (which mostly waits) besides; each line's test reports its line's outcome.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
import tomllib
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pytest
from pymavlink import mavutil

from gcs_tools.flight_log import log_info
from mavlink_io.endpoint import free_udp_ports
from sitl.model.params import VehicleParams
from tests.dask_cluster import local_cluster
from tests.sitl_harness import ROOT
from tests.test_compat_mavproxy import MAVPROXY

pytestmark = pytest.mark.slow

README = (ROOT / "README.md").read_text(encoding="utf-8")
VENV_BIN = Path(sys.executable).parent
CPU_LANES = 2  # the machine's cores
COMMAND_TIMEOUT_S = 600.0
CUT_S = 25
A_PERSONS_PAUSE_S = 2.0  # between MAVProxy's last answer and the Ctrl-C in the run's terminal


# --- the README's code blocks -----------------------------------------------------------------
@dataclass(frozen=True)
class Block:
    index: int
    language: str
    lines: tuple[str, ...]  # commands, their comments cut off

    @property
    def real_time(self) -> bool:
        """A block a person watches in real time: it waits, rather than computes."""
        return any("--speed 1 " in f"{line} " for line in self.lines)


def _command(line: str) -> str:
    """A code line without its shell comment ('' for a comment or a blank line)."""
    return re.split(r"(?:^|\s)#\s", line.strip(), maxsplit=1)[0].strip()


def readme_blocks(*languages: str) -> list[Block]:
    fences = re.finditer(r"^```(\w*)\n(.*?)^```", README, flags=re.S | re.M)
    blocks = [Block(i, m.group(1), tuple(c for c in map(_command, m.group(2).splitlines()) if c))
              for i, m in enumerate(fences)]
    return [b for b in blocks if b.language in languages]


def readme_block_text(language: str) -> str:
    return re.search(rf"^```{language}\n(.*?)^```", README, flags=re.S | re.M).group(1)


COMMAND_BLOCKS = readme_blocks("sh", "")  # the plain block is the Usage block
COMMAND_LINES = [line for block in COMMAND_BLOCKS for line in block.lines]
MAVPROXY_PROMPT_LINES = [line for block in readme_blocks("mavproxy") for line in block.lines]
PARAMETERS_RECEIVED = re.search(r"`(Received \d+ parameters)`", README).group(1)


def chain_outputs_listed(name: str) -> set[str]:
    """The files the README's table under "Runs through the chain" says a run writes."""
    section = README[README.index("### Runs through the chain"):]
    table = section[section.index("| file |"):]
    table = table[:table.index("\n\n")]
    first_cells = [row.split("|")[1] for row in table.splitlines()[2:]]
    return {n.replace("NAME", name) for cell in first_cells for n in re.findall(r"`([^`]+)`", cell)}


# --- where and how a line runs ----------------------------------------------------------------
CUT_CHECK_BEFORE_STEP = """
[[checks]]
name = "beta holds 4.5 deg before the step"
signal = "beta_error_deg"
stat = "max_abs"
to_s = 12
max = 0.15
"""
CUT_TIMELINES = {  # scenario -> what its cut version flies in CUT_S s (control starts near 9 s)
    "paper_pitch_step": """
[[actions]]
t_s = 12
beta_ref_deg = 5.0
""" + CUT_CHECK_BEFORE_STEP + """
[[checks]]
name = "beta rises toward 5 deg"
signal = "beta_deg"
stat = "mean"
from_s = 20
min = 4.7
""",
    "wind_step": """
[[actions]]
t_s = 12
wind_speed_m_per_s = 12.0
""" + CUT_CHECK_BEFORE_STEP + """
[[checks]]
name = "the wind is 12 m/s after the step"
signal = "wind_speed_m_per_s"
stat = "final"
min = 11.99
max = 12.01

[[checks]]
name = "tether tension rises with the wind"
signal = "tension_n"
stat = "mean"
from_s = 20
min = 450
""",
    "turbulence": """
[[checks]]
name = "roll stays within 3 deg in turbulence"
signal = "xi_deg"
stat = "max_abs"
max = 3.0

[[checks]]
name = "yaw stays within 5 deg in turbulence"
signal = "chi_deg"
stat = "max_abs"
max = 5.0
""",
    "winch_reel_out": """
[[actions]]
t_s = 5
winch_reel_m = 10
winch_speed_m_s = 1.0

[[checks]]
name = "the line is paid out by 10 m"
signal = "winch_length_m"
stat = "final"
min = 1009.99
max = 1010.01
""",
}
CUT_TIMELINES["smoke"] = CUT_TIMELINES["paper_pitch_step"]


def write_cut_scenario(name: str, folder: Path) -> None:
    """The shipped scenario's settings (all before its first [[table]]), CUT_S s long, with the
    timeline of CUT_TIMELINES."""
    text = (ROOT / "scenarios" / f"{name}.toml").read_text(encoding="utf-8")
    settings = text[:re.search(r"^\[\[", text, flags=re.M).start()]
    settings = re.sub(r"^duration_s = .*$", f"duration_s = {CUT_S}", settings, flags=re.M)
    settings = re.sub(r"^description = .*$", f'description = "{name}, cut to {CUT_S} s"',
                      settings, flags=re.M)
    (folder / f"{name}.toml").write_text(settings + CUT_TIMELINES[name])


@dataclass
class Ran:
    """What a command did, and where."""

    command: str
    code: int
    stdout: str
    stderr: str
    root: Path

    @property
    def output(self) -> str:
        return self.stdout + self.stderr

    def path(self, relative: str) -> Path:
        return self.root / relative


def lay_out(root: Path) -> None:
    """A clone's root as the README's lines expect it, with cut/ besides."""
    for name in ("scenarios", "examples", "tests/scenarios"):
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).symlink_to(ROOT / name)
    mcap_js = root / "tests" / "mcap_js"  # npm ci installs here, not into the checkout
    mcap_js.mkdir()
    for name in ("package.json", "package-lock.json"):
        (mcap_js / name).write_bytes((ROOT / "tests" / "mcap_js" / name).read_bytes())
    (root / "docs").mkdir()
    (root / "cut").mkdir()
    for name in CUT_TIMELINES:
        write_cut_scenario(name, root / "cut")
    (root / "my_vehicle.toml").write_text(readme_block_text("toml"))


@dataclass
class Started:
    """A README line running in the background (`CMD &`), its output going to two files."""

    line: str
    proc: subprocess.Popen
    outputs: tuple  # (stdout, stderr) files
    at: float = field(default_factory=time.monotonic)

    def ran(self, root: Path) -> Ran:
        texts = []
        for stream in self.outputs:
            stream.seek(0)
            texts.append(stream.read())
            stream.close()
        return Ran(self.proc.args[-1], self.proc.returncode, *texts, root)


class Workspace:
    """A folder laid out as a clone's root, where one README block's lines run."""

    def __init__(self, root: Path):
        self.root = root
        lay_out(root)
        self.ports = dict(zip(("hil", "truth", "gcs", "station"), free_udp_ports(4)))
        python_path = [str(ROOT), os.environ.get("PYTHONPATH", "")]
        self.env = {**os.environ, "PATH": f"{VENV_BIN}{os.pathsep}{os.environ['PATH']}",
                    "PYTHONPATH": os.pathsep.join(p for p in python_path if p)}
        self.background: list[Started] = []

    def expand(self, command: str) -> str:
        """The command with the workspace's ports and paths ({dask} is its driver's)."""
        return command.format_map({**self.ports, "venv": VENV_BIN, "root": ROOT,
                                   "dask": "{dask}"})

    def popen(self, command: str, env: dict | None = None, **options) -> subprocess.Popen:
        """`bash -c COMMAND` here, in a session of its own (a terminal's process group)."""
        return subprocess.Popen(["bash", "-c", command], cwd=self.root, env=env or self.env,
                                text=True, start_new_session=True, **options)

    def output_files(self) -> tuple:
        number = len(self.background) + len(list(self.root.glob("background-*.out")))
        return tuple(open(self.root / f"background-{number}.{kind}", "w+")
                     for kind in ("out", "err"))

    def reap(self, timeout_s: float = 150.0) -> list[tuple[Started, Ran]]:
        """Waits for the background processes to end (each README one ends by itself once
        the block's next foreground line is done, or was stopped as a person would). The bound
        is generous: an interrupted run stops its processes (up to 15 s each), then reads its
        log and draws its figures, on a machine the other lanes load (CI once took over 60 s)."""
        reaped = []
        for started in self.background:
            try:
                started.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(started.proc.pid, signal.SIGUSR1)  # autogyro prints its stacks
                time.sleep(3.0)
                os.killpg(started.proc.pid, signal.SIGKILL)
                started.proc.wait()
                started.outputs[1].seek(0, os.SEEK_END)
                started.outputs[1].write(f"\n[the test: still running {timeout_s:g} s after the "
                                         "block's next line; its stacks above; SIGKILL]\n")
            reaped.append((started, started.ran(self.root)))
        self.background = []
        return reaped

    def interrupt_background(self) -> None:
        """Ctrl-C in each background process's terminal."""
        for started in self.background:
            if started.proc.poll() is None:
                os.killpg(started.proc.pid, signal.SIGINT)


# --- drivers: how a line is run ---------------------------------------------------------------
def to_the_end(ws: Workspace, command: str) -> Ran:
    proc = ws.popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                    stdin=subprocess.DEVNULL)
    try:
        stdout, stderr = proc.communicate(timeout=COMMAND_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        stdout, stderr = proc.communicate()
        raise AssertionError(f"{command!r} did not end within {COMMAND_TIMEOUT_S:g} s:\n"
                             f"{stdout}{stderr}") from None
    return Ran(command, proc.returncode, stdout, stderr, ws.root)


def in_the_background(ws: Workspace, command: str, line: str) -> None:
    """`CMD &`: started, checked when the block's next foreground line is done (reap)."""
    out, err = ws.output_files()
    proc = ws.popen("exec " + command.removesuffix("&").strip(), stdout=out, stderr=err,
                    stdin=subprocess.DEVNULL)
    ws.background.append(Started(line, proc, (out, err)))


def on_a_dask_cluster(ws: Workspace, command: str) -> Ran:
    (ws.root / "dask").mkdir()
    with local_cluster(ws.root / "dask", workers=1) as address:
        return to_the_end(ws, command.replace("{dask}", address))


def after_a_crash_cut(ws: Workspace, command: str) -> Ran:
    """The log a crash leaves: the first half of the finished one (the log is appended in
    order, and a finished one is the .part renamed once its summary section is written)."""
    log = ws.root / "runs" / "smoke" / "smoke.mcap"
    data = log.read_bytes()
    log.with_suffix(".mcap.part").write_bytes(data[:len(data) // 2])
    return to_the_end(ws, command)


class Prompt:
    """MAVProxy's prompt, typed at; what it prints is read by a thread, awaited by pattern."""

    def __init__(self, proc: subprocess.Popen):
        self.proc, self.text, self.seen = proc, "", 0
        self.changed = threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self.changed:
                self.text += line
                self.changed.notify_all()

    def type(self, line: str) -> None:
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> None:
        """Waits for pattern in what came since the last match."""
        end = time.monotonic() + timeout_s
        with self.changed:
            while not (match := re.compile(pattern).search(self.text, self.seen)):
                remaining = end - time.monotonic()
                if remaining <= 0.0:
                    raise AssertionError(f"MAVProxy did not say {pattern!r} within "
                                         f"{timeout_s:g} s:\n{self.text[self.seen:]}")
                self.changed.wait(remaining)
            self.seen = match.end()


def at_mavproxys_prompt(ws: Workspace, command: str) -> Ran:
    """MAVProxy started as the README says, the README's prompt lines typed once it has the
    parameters, each awaited (MAVPROXY_LINES); then Ctrl-C for the run it watched."""
    if MAVPROXY is None:
        pytest.skip("MAVProxy is not installed (the README's test command installs it)")
    proc = ws.popen("exec " + command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT, env={**ws.env, "HOME": str(ws.root)})
    prompt = Prompt(proc)
    try:
        prompt.expect(re.escape(PARAMETERS_RECEIVED), 180)
        prompt.expect(r"FC: estimator settled at t = [\d.]+ s, control on", 120)  # it flies
        for line in MAVPROXY_PROMPT_LINES:
            prompt.type(line)
            if MAVPROXY_LINES[line]:
                prompt.expect(MAVPROXY_LINES[line], 30)
        prompt.type("status HEARTBEAT")  # the README's words on QGroundControl
        prompt.expect(r"HEARTBEAT \{type : 17, autopilot : 0,", 10)  # KITE, GENERIC
        prompt.type("exit")
        proc.stdin.close()  # MAVProxy ends with its input
        proc.wait(30)
        time.sleep(A_PERSONS_PAUSE_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        ws.interrupt_background()
    return Ran(command, proc.wait(), prompt.text, "", ws.root)


# --- checks: what the README promises ---------------------------------------------------------
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _readable_tlog(path: Path) -> None:
    assert mavutil.mavlink_connection(str(path)).recv_match() is not None, path


READERS: dict[str, Callable[[Path], object]] = {
    ".png": lambda p: p.read_bytes().startswith(PNG_MAGIC) or pytest.fail(f"{p}: not a PNG"),
    ".json": lambda p: json.loads(p.read_text()),
    ".toml": lambda p: tomllib.loads(p.read_text()),
    ".npz": lambda p: np.load(p).files or pytest.fail(f"{p}: no arrays"),
    ".mcap": lambda p: log_info(p).messages or pytest.fail(f"{p}: no messages"),
    ".tlog": _readable_tlog,
    ".csv": lambda p: len(read_csv(p)) or pytest.fail(f"{p}: no rows"),
    ".md": lambda p: p.read_text().strip() or pytest.fail(f"{p}: empty"),
    ".xml": ElementTree.parse,
    ".log": lambda p: p.read_text(),
}


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def assert_written(folder: Path, *names: str) -> None:
    """Each file is there and reads as what its suffix says."""
    for name in names:
        path = folder / name
        assert path.is_file(), f"{path} was not written; the folder has " \
                               f"{sorted(p.name for p in folder.iterdir())}"
        READERS[path.suffix](path)


def says(*patterns: str, code: int = 0, never: str | None = None) -> Callable[[Ran], None]:
    """It exits with code, its output matches every pattern, and `never` not at all."""
    def check(ran: Ran) -> None:
        assert ran.code == code, f"{ran.command!r} exited {ran.code}:\n{ran.output}"
        for pattern in patterns:
            assert re.search(pattern, ran.output, flags=re.M), \
                f"{ran.command!r} did not say {pattern!r}:\n{ran.output}"
        assert never is None or not re.search(never, ran.output, flags=re.M), ran.output
    return check


def writes(folder: str, *names: str, then: Callable[[Ran], None] = says()):
    def check(ran: Ran) -> None:
        then(ran)
        assert_written(ran.path(folder), *names)
    return check


def summary(ran: Ran, folder: str) -> dict:
    return json.loads(ran.path(folder).joinpath("summary.json").read_text())


def chain_run(folder: str, name: str, fc_command: bool = False) -> Callable[[Ran], None]:
    """A chain run that passed: it wrote what the README's table lists (and nothing it does
    not), each file readable, and no station but its own spoke."""
    def check(ran: Ran) -> None:
        says(r"^outcome: controlled$")(ran)
        out = ran.path(folder)
        written = {p.name for p in out.iterdir()} - {".autogyro.lock"}
        listed = chain_outputs_listed(name) - ({"estimator.png", "fc_stats.json"} if fc_command
                                               else {"fc_command.log"})  # "autogyro-fc's"
        assert written == listed, f"written, not listed: {sorted(written - listed)}; " \
                                  f"listed, not written: {sorted(listed - written)}"
        assert_written(out, *sorted(written))
        result = summary(ran, folder)
        assert result["mode"] == "chain" and result["passed"] is True
        assert result["station_events"] == [], "no other station spoke in this run"
        assert "another station" not in ran.output
    return check


def offline_run(folder: str) -> Callable[[Ran], None]:
    def check(ran: Ran) -> None:
        says(r"^outcome: controlled$", r"simulated in .* real time\)")(ran)
        assert_written(ran.path(folder), "timeseries.npz", "attitude_control.png",
                       "rotor_states.png", "summary.json", "scenario.toml")
        assert summary(ran, folder)["mode"] == "offline"
    return check


def winch_reel_out(ran: Ran) -> None:
    """The README's winch run: controlled, the winch's figure, the energy in the summary."""
    offline_run("runs/winch_reel_out")(ran)
    assert_written(ran.path("runs/winch_reel_out"), "winch.png")
    winch = summary(ran, "runs/winch_reel_out")["winch"]
    assert winch["paid_out_m"] == pytest.approx(10.0) and winch["energy_j"] > 1e3, winch


def interrupted_by_ctrl_c_after_a_station_spoke(ran: Ran) -> None:
    """The README: Ctrl-C ends the run (exit 130, summary and figures of what was flown, the
    rest `not reached`); the station's gain and pitch acted and were reported."""
    folder = "runs/paper_pitch_step"
    assert ran.code == 130, ran.output
    result = summary(ran, folder)
    assert result["outcome"] == "interrupted"
    assert all(c["passed"] is None and not c["reached"] for c in result["checks"])
    events = [e["what"] for e in result["station_events"]]
    assert "KP_BETA = 90 set by another station (was 100)" in events, events
    assert "reference set by another station: beta_r 5.00 deg" in events, events
    assert len(events) == 2, events
    fc = json.loads(ran.path(folder).joinpath("fc_stats.json").read_text())
    assert fc["parameters"]["KP_BETA"] == 90.0
    assert_written(ran.path(folder), "attitude_control.png", "estimator.png",
                   "paper_pitch_step.mcap")


def sweep(folder: str, points: int) -> Callable[[Ran], None]:
    def check(ran: Ran) -> None:
        assert_written(ran.path(folder), "equilibria.csv", "tether_profiles.csv",
                       "tether_profiles.png", "equilibria_wind.png", "equilibria_tether.png")
        rows = read_csv(ran.path(folder) / "equilibria.csv")
        assert len(rows) == points, rows
    return writes(folder, then=check)


def calibrated_as_the_defaults(ran: Ran) -> None:
    says(r"admissible over beta 4\.5-9 deg: yes")(ran)
    assert_written(ran.path("runs/calibration"), "candidates.csv", "tradeoff.png",
                   "calibration.json")
    result = json.loads(ran.path("runs/calibration/calibration.json").read_text())
    rotor = VehicleParams().rotor
    assert (result["chord_m"], result["collective_pitch_deg"]) == \
        (rotor.chord_m, rotor.collective_pitch_deg), "the defaults are what calibrate finds"


def validation_report(ran: Ran) -> None:
    passed, trends = map(int, re.search(r"^(\d+)/(\d+) pass", ran.stdout, flags=re.M).groups())
    assert ran.code == (0 if passed == trends else 1), ran.output
    rows = [r for r in ran.path("docs/validation.md").read_text().splitlines()
            if re.search(r"\| \**(PASS|FAIL)", r)]
    assert len(rows) == trends, rows


def batch_of_seeds(seeds: int) -> Callable[[Ran], None]:
    def check(ran: Ran) -> None:
        says()(ran)
        out = ran.path("runs/batch")
        assert_written(out, "batch.csv", "junit.xml", "summary.md")
        assert len(read_csv(out / "batch.csv")) == seeds
        suites = ElementTree.parse(out / "junit.xml").getroot().iter("testsuite")
        assert [s.get("name") for s in suites] == ["smoke"]
        for seed in range(1, seeds + 1):
            assert_written(out / "smoke" / f"seed-{seed}", "smoke.mcap", "summary.json")
    return check


def installed_then(then: Callable[[Ran], None]) -> Callable[[Ran], None]:
    """The dry-run install found every requirement already there, and the rest passed."""
    def check(ran: Ran) -> None:
        assert "Would install autogyro-sitl-0.1.0" in ran.output, ran.output
        then(ran)
    return check


# --- the table: each README line, how it runs, and what it must do ----------------------------
@dataclass(frozen=True)
class Way:
    check: Callable[[Ran], None]
    runs: str | None = None  # the command run instead of the README's line, placeholders
    why: str = ""  #           {hil} {truth} {gcs} {station} {venv} {root} filled in
    drive: Callable = to_the_end

    @property
    def in_background(self) -> bool:
        return self.drive is in_the_background


NO_NEW_VENV = ("`python3 -m venv .venv && .venv/bin/pip install -e .` is made in the workspace "
               "without pip and stood in for by this test's own venv (CI's .ci/run has just "
               "made it; a fresh install downloads for minutes): pip's dry run of the install, "
               "with no index, finds every requirement already installed")
INSTALL_CHECK = ("python3 -m venv --without-pip .venv && {venv}/pip install --dry-run "
                 "--no-index --no-build-isolation -e {root}")
CUT = f"cut to {CUT_S} s with the same kind of event (CUT_TIMELINES)"
COMMANDS: dict[str, Way] = {
    # Quick start
    "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/autogyro run "
    "scenarios/paper_pitch_step.toml": Way(
        installed_then(chain_run("runs/paper_pitch_step", "paper_pitch_step")),
        runs=INSTALL_CHECK + " && {venv}/autogyro run cut/paper_pitch_step.toml",
        why=f"{NO_NEW_VENV}. The 4000-s scenario (10 minutes) is {CUT}."),
    "python3 -m venv .venv && .venv/bin/pip install -q -e \".[test]\" && .venv/bin/pip install "
    "-q --no-deps mavproxy && npm ci --prefix tests/mcap_js --silent && .venv/bin/ruff check . "
    "&& .venv/bin/python -m pytest -n 3": Way(
        installed_then(says(r"^All checks passed!$", r"^\d{3,} tests collected",
                            r"tests/test_readme_commands\.py::")),
        runs=INSTALL_CHECK + "'[test]' && {venv}/pip install --dry-run --no-index -q --no-deps "
             "mavproxy && npm ci --prefix tests/mcap_js --silent --prefer-offline && cd {root} "
             "&& {venv}/ruff check --no-cache . && {venv}/python -m pytest --collect-only -q "
             "-p no:cacheprovider",
        why=f"{NO_NEW_VENV}, MAVProxy's too. npm installs the workspace's copy of "
            "tests/mcap_js from its cache if it can. ruff without its cache and pytest only "
            "collecting the suite, in the checkout: they write nothing there, and running the "
            "suite would run this test again (CI's .ci/run runs the line verbatim)."),
    # Usage
    "autogyro --help": Way(says(*(rf"^    {c}\b" for c in (
        "bench", "run", "batch", "log", "plot", "params", "equilibria", "calibrate", "validate",
        "linearize")))),
    "autogyro run scenarios/smoke.toml --out runs/smoke": Way(
        chain_run("runs/smoke", "smoke"), runs="autogyro run cut/smoke.toml --out runs/smoke",
        why=f"{CUT}: tests/test_chain_run.py flies the whole 120 s"),
    "autogyro run scenarios/smoke.toml --offline": Way(offline_run("runs/smoke")),
    "autogyro run scenarios/altitude_step.toml --offline": Way(offline_run("runs/altitude_step")),
    "autogyro run scenarios/station_keeping.toml --offline": Way(
        offline_run("runs/station_keeping")),
    "autogyro run scenarios/max_altitude_ramp.toml --offline": Way(
        offline_run("runs/max_altitude_ramp")),
    "autogyro run scenarios/winch_reel_out.toml --offline": Way(
        winch_reel_out, runs="autogyro run cut/winch_reel_out.toml --offline",
        why=f"3600 s offline take 1.5 minutes; {CUT}: tests/test_winch_scenario.py flies "
            "the winch offline and through the chain"),
    "autogyro run scenarios/wind_step.toml": Way(
        chain_run("runs/wind_step", "wind_step"), runs="autogyro run cut/wind_step.toml",
        why=f"600 s through the chain; {CUT}"),
    "autogyro run scenarios/turbulence.toml": Way(
        chain_run("runs/turbulence", "turbulence"), runs="autogyro run cut/turbulence.toml",
        why=f"600 s through the chain; {CUT}"),
    "autogyro log info runs/smoke": Way(says(
        r"^runs/smoke/smoke\.mcap: \d+ messages, t = 0\.000 \.\. 2\d\.\d+ s simulated",
        r"^  /truth +\d+  json$")),
    "autogyro log info runs/smoke/smoke.mcap": Way(says(
        r"^runs/smoke/smoke\.mcap: \d+ messages, t = 0\.000 \.\. 2\d\.\d+ s simulated",
        r"^  /truth +\d+  json$", r"^  /scene/vehicle .*\[foxglove\.SceneUpdate\]$",
        r"^  metadata scenario: \{'name': 'smoke'\}$")),
    "autogyro log recover runs/smoke/smoke.mcap.part": Way(
        writes("runs/smoke", "smoke.recovered.mcap", then=says(
            r"^recovered \d+ messages up to t = \d+\.\d+ s simulated .* into "
            r"runs/smoke/smoke\.recovered\.mcap$")),
        drive=after_a_crash_cut,
        why="no run crashed: the .part is made first as a crash leaves it (after_a_crash_cut)"),
    "autogyro plot runs/smoke/smoke.mcap": Way(writes(
        "runs/smoke", "attitude_control.png", "rotor_states.png", "estimator.png",
        then=says(r"^drew attitude_control\.png, rotor_states\.png, estimator\.png in "
                  r"runs/smoke/$"))),
    "autogyro bench": Way(says(r"^model real-time factor: \d+ at dt = 10 ms$")),
    "autogyro bench --dt 5 --step-study": Way(says(
        r"^\| 5 \| [\d.e+-]+ \| [\d.e+-]+ \|", r"^model real-time factor: \d+ at dt = 5 ms$")),
    "autogyro bench --chain": Way(
        says(r"^  SITL, us per step: .*physics [\d.]+", r"^  flight controller, us per step: .*"
             r"estimator [\d.]+", r"^  station, us per step: ", r"^chain real-time factor: "
             r"[\d.]+$"),
        runs="autogyro bench --chain cut/wind_step.toml", why=f"the 600-s scenario is {CUT}"),
    "autogyro params": Way(says(r"^rotor +chord_m +0\.13 +m .* calibrated$")),
    "autogyro params my_vehicle.toml": Way(says(r"^rotor +chord_m +0\.14 +m ",
                                                r"^tether +length_m +1500 +m ")),
    # Watching a run with MAVProxy
    "autogyro run scenarios/paper_pitch_step.toml --speed 1 --station-port 14550": Way(
        interrupted_by_ctrl_c_after_a_station_spoke, drive=in_the_background,
        runs="autogyro run scenarios/paper_pitch_step.toml --speed 1 --station-port {station}",
        why="a free port for 14550 (a real station may hold it); the 4000 s at real time end "
            "with Ctrl-C once the MAVProxy session is done"),
    "mavproxy.py --master udpin:127.0.0.1:14550 --load-module gcs_tools.mavproxy_autogyro": Way(
        says(code=1), drive=at_mavproxys_prompt,  # MAVProxy exits 1 when its input ends
        runs="mavproxy.py --master udpin:127.0.0.1:{station} --load-module "
             "gcs_tools.mavproxy_autogyro",
        why="the run's free port for 14550; its prompt lines are MAVPROXY_LINES"),
    # Flights from Python and from your CI
    "autogyro batch scenarios/smoke.toml --seeds 1:8 --workers 2 --out runs/batch": Way(
        batch_of_seeds(2),
        runs="autogyro batch cut/smoke.toml --seeds 1:2 --workers 2 --out runs/batch",
        why=f"eight 120-s runs take minutes: two seeds (still two workers at once), {CUT}"),
    "autogyro run tests/scenarios/own_fc.toml --fc-command "
    "\"python examples/pymavlink_fc.py\"": Way(chain_run("runs/own_fc", "own_fc", fc_command=True)),
    # Equilibria, calibration, validation
    "autogyro equilibria --out runs/equilibria": Way(
        sweep("runs/equilibria", 2 * 3),
        runs="autogyro equilibria --out runs/equilibria --beta 4:5:1 --wind 10",
        why="the paper's grid is 45 rotor balances (minutes): two betas at one wind speed, "
            "the default tether lengths"),
    "autogyro equilibria --beta 4:8:1 --wind 10 --tether 1000,2000 --workers 2 --out DIR": Way(
        sweep("DIR", 2 * 2),
        runs="autogyro equilibria --beta 4:5:1 --wind 10 --tether 1000,2000 --workers 2 "
             "--out DIR", why="two betas of the five"),
    "autogyro equilibria --dask tcp://127.0.0.1:8786": Way(
        sweep("runs/equilibria", 3), drive=on_a_dask_cluster,
        runs="autogyro equilibria --dask {dask} --beta 5 --wind 10",
        why="a Dask scheduler and a worker of our own on a free port; one beta at one wind"),
    "autogyro calibrate --out runs/calibration": Way(
        calibrated_as_the_defaults,
        runs="autogyro calibrate --out runs/calibration --grid-from "
             "{root}/docs/calibration/candidates.csv --chords 0.13",
        why="20 minutes in full: the shipped coarse grid, and the frontier at the calibrated "
            "chord only (its pitch search and the verification over beta 4.5-9 deg run whole)"),
    "autogyro validate --out docs/validation.md": Way(
        validation_report,
        runs="autogyro validate --out docs/validation.md --csv runs/equilibria/equilibria.csv",
        why="the default sweep it runs takes minutes: the block's own small sweep instead, so "
            "some trends lack the points to pass (the exit code must say so)"),
    "autogyro linearize --beta 5 --wind 10 --tether 1000 --out runs/linear": Way(writes(
        "runs/linear", "linear_model.npz", "modes.csv", "closed_loop_modes.csv", "floquet.csv",
        then=says(r"^linear vs nonlinear: max error [\d.]+ % of peak"))),
    # The SITL process
    "python -m sitl.minimal_fc &": Way(
        says(r"^minimal_fc: answered \d+ HIL_SENSOR messages$"), drive=in_the_background,
        runs="python -m sitl.minimal_fc --sitl-port {hil} &", why="free ports for 4560"),
    "autogyro-sitl --speed max --duration 20": Way(
        says(r"^autogyro-sitl: 8\.00 s simulated in .*, 0 lockstep losses"),
        runs="autogyro-sitl --speed max --duration 8 --hil-port {hil} --truth-port {truth}",
        why="free ports for 4560 and 14560; 8 s of the 20"),
    "autogyro-fc --idle-exit 3 &": Way(
        says(r"^autogyro-fc: stopped at t = 12\.00 s", never="warning"),  # the trim learnt
        drive=in_the_background,
        runs="autogyro-fc --idle-exit 3 --sitl-port {hil} --gcs-port {gcs} &",
        why="free ports for 4560 and the station's 14550 and 14540"),
    "autogyro-sitl --speed 4 --duration 60": Way(
        says(r"^autogyro-sitl: 12\.00 s simulated in .*, 0 lockstep losses"),
        runs="autogyro-sitl --speed 4 --duration 12 --hil-port {hil} --truth-port {truth}",
        why="free ports for 4560 and 14560; 12 s of the 60 (3 s at 4x)"),
}
MAVPROXY_LINES = {  # a line typed at MAVProxy's prompt -> what it must then say (None: nothing)
    "param show KP_BETA": r"KP_BETA +100\.0",
    "param set KP_BETA 90": None,  # the run reports it (interrupted_by_ctrl_c_...)
    "mode": r"Available modes: (?=.*\bATTITUDE\b)(?=.*\bALTITUDE\b)",
    "pitch 5": r"autogyro: pitch reference 5\.00 deg active",
}


# --- running the blocks -----------------------------------------------------------------------
@dataclass
class Outcome:
    error: BaseException | None = None
    seconds: float = 0.0


def attempt(action: Callable[[], object], start: float | None = None) -> Outcome:
    """The action's outcome and wall time (from `start`: a background line's own start)."""
    start = time.monotonic() if start is None else start
    try:
        action()
    except (Exception, pytest.skip.Exception) as err:  # reported by the line's own test
        return Outcome(err, time.monotonic() - start)
    return Outcome(None, time.monotonic() - start)


def run_line(ws: Workspace, line: str) -> None:
    way = COMMANDS[line]
    command = ws.expand(way.runs or line)
    if way.in_background:
        way.drive(ws, command, line)
    else:
        way.check(way.drive(ws, command))


def fly_block(block: Block, ws: Workspace, cpu: threading.Semaphore) -> dict[str, Outcome]:
    """The block's lines in order; a background line's outcome is its check once reaped."""
    outcomes: dict[str, Outcome] = {}
    with contextlib.nullcontext() if block.real_time else cpu:
        for line in block.lines:
            if line not in COMMANDS:
                continue  # test_every_readme_line_has_a_way_to_run_it names it
            outcomes[line] = attempt(lambda line=line: run_line(ws, line))
            if not COMMANDS[line].in_background:
                for started, ran in ws.reap():
                    outcomes[started.line] = attempt(
                        lambda s=started, r=ran: COMMANDS[s.line].check(r), started.at)
        for started, _ in ws.reap(5.0):
            outcomes[started.line] = Outcome(AssertionError("the block ended before its "
                                                            "background line was checked"))
    return outcomes


def _selected_blocks(request) -> list[Block]:
    lines = {item.callspec.params["line"] for item in request.session.items
             if item.module is sys.modules[__name__] and hasattr(item, "callspec")}
    chosen = [b for b in COMMAND_BLOCKS if lines & set(b.lines)]
    return sorted(chosen, key=lambda b: (not b.real_time, -len(b.lines)))


@pytest.fixture(scope="module")
def flown(request, tmp_path_factory):
    """Each selected block flown in its own workspace, the blocks in lanes; line -> future."""
    cpu = threading.Semaphore(CPU_LANES)
    blocks = _selected_blocks(request)
    with ThreadPoolExecutor(max_workers=CPU_LANES + 1) as pool:
        futures = {}
        for block in blocks:
            ws = Workspace(tmp_path_factory.mktemp(f"readme_block{block.index}_"))
            future = pool.submit(fly_block, block, ws, cpu)
            futures.update({line: future for line in block.lines})
        yield futures


def test_every_readme_line_has_a_way_to_run_it():
    missing = [line for line in COMMAND_LINES if line not in COMMANDS]
    missing += [line for line in MAVPROXY_PROMPT_LINES if line not in MAVPROXY_LINES]
    gone = [line for line in (*COMMANDS, *MAVPROXY_LINES)
            if line not in COMMAND_LINES + MAVPROXY_PROMPT_LINES]
    assert not missing, f"README lines with no entry in COMMANDS / MAVPROXY_LINES: {missing}"
    assert not gone, f"entries for lines the README no longer has: {gone}"


def test_every_change_to_a_readme_line_says_why():
    changed = [line for line, way in COMMANDS.items()
               if way.runs or way.drive not in (to_the_end, in_the_background)]
    assert [line for line in changed if not COMMANDS[line].why] == []


@pytest.mark.parametrize("line", COMMAND_LINES)
def test_readme_line(line, flown):
    if line not in COMMANDS:
        pytest.fail(f"README line {line!r} has no entry in COMMANDS: say how it runs")
    outcome = flown[line].result(timeout=3 * COMMAND_TIMEOUT_S)[line]
    print(f"{line}\n  ran: {COMMANDS[line].runs or 'verbatim'}\n  why: {COMMANDS[line].why}\n"
          f"  {outcome.seconds:.1f} s")
    if outcome.error is not None:
        raise outcome.error


def test_the_readmes_model_example_runs(tmp_path):
    """The first Python block (the model's pure functions), with the README's parameter file."""
    example = next(b for b in re.findall(r"^```python\n(.*?)^```", README, flags=re.S | re.M)
                   if "from sitl.model.model import Model" in b)
    (tmp_path / "example.py").write_text(example)
    (tmp_path / "my_vehicle.toml").write_text(readme_block_text("toml"))
    proc = subprocess.run([sys.executable, "example.py"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert "['x_c', 'y_c', 'z_c', 'xi', 'beta', 'chi', 'psi_1']" in proc.stdout
