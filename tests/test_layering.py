"""The layers, enforced: dependencies run one way (docs/architecture.md).

    mavlink_io          <- imports none of the project's packages, nor Numba
    sitl                <- mavlink_io (the model: nothing but mavlink_io.identity)
    flight_controller   <- mavlink_io only: never the simulator, never Numba
    analysis            <- sitl, mavlink_io
    gcs_tools           <- everything below

Checked two ways: what a fresh interpreter has loaded after importing every module of a package
(what a process really pays for at start-up), and every import statement in the sources, read
with `ast` (so a lazy import inside a function cannot hide an upward dependency).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mavlink_io", "sitl", "flight_controller", "analysis", "gcs_tools")
ALLOWED = {
    "mavlink_io": set(),
    "sitl": {"mavlink_io"},
    "flight_controller": {"mavlink_io"},
    "analysis": {"sitl", "mavlink_io"},
    "gcs_tools": {"sitl", "mavlink_io", "flight_controller", "analysis"},
}


def _modules(package: str) -> list[str]:
    names = []
    for path in sorted((ROOT / package).rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__main__":
            continue  # importing it would run the process
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _loaded_after_importing(package: str) -> list[str]:
    code = ("import importlib, json, sys\n"
            f"for name in {_modules(package)!r}:\n"
            "    importlib.import_module(name)\n"
            "print(json.dumps(sorted(sys.modules)))\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def _top(name: str) -> str:
    return name.split(".")[0]


def test_the_flight_controller_loads_neither_numba_nor_the_model():
    loaded = _loaded_after_importing("flight_controller")
    assert "flight_controller.process" in loaded  # the test did import the modules
    assert not [m for m in loaded if _top(m) == "numba"]
    assert not [m for m in loaded if _top(m) in ("sitl", "gcs_tools", "analysis")]


def test_the_protocol_layer_loads_nothing_of_the_project_and_no_numba():
    loaded = _loaded_after_importing("mavlink_io")
    assert "mavlink_io.parameters" in loaded
    assert not [m for m in loaded if _top(m) in ("numba", *PACKAGES[1:])]


def test_the_simulator_loads_no_ground_station_tools():
    loaded = _loaded_after_importing("sitl")
    assert "sitl.process" in loaded
    assert not [m for m in loaded if _top(m) in ("gcs_tools", "flight_controller", "analysis")]


def _imports(path: Path) -> set[str]:
    """Top-level project packages that a source file imports, lazily or not."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(_top(alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(_top(node.module))
    return found & set(PACKAGES)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_statement_points_down(package):
    upward = {}
    for path in sorted((ROOT / package).rglob("*.py")):
        wrong = _imports(path) - ALLOWED[package] - {package}
        if wrong:
            upward[str(path.relative_to(ROOT))] = sorted(wrong)
    assert upward == {}


def test_the_model_imports_only_the_identity_of_the_protocol_layer():
    """The physics is a pure library: from mavlink_io it takes names and numbers only."""
    for path in sorted((ROOT / "sitl" / "model").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and \
                    node.module.startswith("mavlink_io"):
                assert node.module == "mavlink_io.identity", path


def _tracked_files() -> list[Path]:
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip("not a git checkout")
    return [ROOT / line for line in out.stdout.splitlines()]


def test_nothing_in_the_repository_points_outside_it():
    outside = ("../shared", "MODEL.md", "INTERFACES.md", "/work/")
    offenders = []
    for path in _tracked_files():
        if path.suffix not in (".py", ".md", ".toml", ".json", ".txt", ".cfg", "") or \
                not path.is_file() or path.name == "package-lock.json":
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        offenders += [f"{path.relative_to(ROOT)}: {word}" for word in outside if word in text
                      and path != Path(__file__)]
    assert offenders == []
