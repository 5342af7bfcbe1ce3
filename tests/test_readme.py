"""The README's commands stay true: CI runs its test command verbatim, and every `autogyro`
command line it shows parses with today's options (a renamed option fails here, not for a
reader)."""

from __future__ import annotations

import fnmatch
import re
import shlex
from pathlib import Path

import pytest

from gcs_tools.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def _code_lines() -> list[str]:
    blocks = re.findall(r"^```(\w*)\n(.*?)^```", README, flags=re.S | re.M)
    return [line.strip() for language, block in blocks if language in ("", "sh")
            for line in block.splitlines() if line.strip()]


TEST_COMMAND_END = re.compile(r"-m pytest( -n \d+)?$")  # the whole suite, on workers or not


def test_ci_runs_the_readmes_test_command_verbatim():
    test_command = next(line for line in _code_lines() if TEST_COMMAND_END.search(line))
    assert test_command in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_the_readmes_two_setup_commands_install_then_run():
    lines = _code_lines()
    flagship = next(line for line in lines if line.startswith("python3 -m venv") and
                    "autogyro run" in line)
    assert "scenarios/paper_pitch_step.toml" in flagship
    assert any(line.startswith("python3 -m venv") and TEST_COMMAND_END.search(line)
               for line in lines)


AUTOGYRO_LINES = sorted({line.split("#")[0].strip() for line in _code_lines()
                         if line.startswith("autogyro ")})


@pytest.mark.parametrize("line", AUTOGYRO_LINES)
def test_every_autogyro_line_in_the_readme_parses(line):
    words = shlex.split(line)[1:]
    if "--help" in words or "--version" in words:
        return  # argparse would exit; these always parse
    args = build_parser().parse_args(words)
    assert callable(args.run)


LAYOUT_FOLDERS = ("mavlink_io", "sitl", "sitl/model", "flight_controller", "analysis",
                  "gcs_tools")


def test_the_layout_names_every_module():
    """The Layout block lists each module of the packages (by name, or by a pattern such as
    `equilibria_*.py`), so that a new one is not left out of it."""
    layout = re.search(r"^```text\n(mavlink_io/.*?)^```", README, flags=re.S | re.M).group(1)
    named = re.findall(r"[\w*]+\.py", layout)
    modules = [p for folder in LAYOUT_FOLDERS for p in sorted((ROOT / folder).glob("*.py"))
               if not p.name.startswith("__")]
    unnamed = [str(p.relative_to(ROOT)) for p in modules
               if not any(fnmatch.fnmatch(p.name, name) for name in named)]
    assert unnamed == [], f"README's Layout does not name {unnamed}"
