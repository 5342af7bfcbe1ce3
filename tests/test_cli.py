"""The `autogyro` command as a user types it: real subprocesses, real files."""

import re
import subprocess
import sys

from tests.sitl_harness import ROOT, autogyro


def _autogyro(*args, check=True):
    proc = autogyro(*args)
    if check and proc.returncode != 0:
        raise AssertionError(proc.stderr)
    return proc


def test_help_lists_every_command():
    out = _autogyro("--help").stdout
    for command in ("bench", "params"):
        assert command in out


def test_bench_prints_the_figures():
    out = _autogyro("bench", "--seconds", "1", "--repeats", "1").stdout
    lines = out.strip().splitlines()
    assert re.fullmatch(r"model real-time factor: \d+ at dt = 10 ms", lines[-1]), lines[-1]
    us = float(re.search(r"state derivative: ([\d.]+) us", out).group(1))
    assert 0.1 < us < 1e4


def test_params_lists_provenance():
    out = _autogyro("params").stdout
    assert re.search(r"rotor\s+chord_m\s+0.13\s+m\s+\[0.01, 1\]\s+calibrated", out)
    assert re.search(r"airframe\s+frame_mass_kg\s+27.2\s+kg", out)


def test_bad_parameter_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[tether]\nlength_m = 0\n")
    proc = _autogyro("params", str(bad), check=False)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "[tether] length_m = 0 m is out of range [1, 100000]" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_arguments_are_refused():
    proc = _autogyro("bench", "--dt", "-1", check=False)
    assert proc.returncode != 0 and "must be > 0" in proc.stderr


def test_readme_test_command_is_what_ci_runs():
    readme = (ROOT / "README.md").read_text()
    commands = re.findall(r"```sh\n(.+?)\n```", readme)
    assert len(commands) >= 2
    ci = (ROOT / ".ci" / "run").read_text()
    assert commands[1] in ci


def test_a_reader_that_leaves_early_costs_no_traceback():
    """`autogyro params | head -1`: the pipe closes under the writer."""
    proc = subprocess.Popen([sys.executable, "-m", "gcs_tools.cli", "params"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()  # before the command has imported, let alone printed
    _, stderr = proc.communicate(timeout=120)
    assert (proc.returncode, stderr) == (141, "")
