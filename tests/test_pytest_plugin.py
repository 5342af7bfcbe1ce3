"""The pytest plugin as a user's repository meets it: the package built and installed by pip
(not this checkout on sys.path), found by pytest through its `pytest11` entry point, and a
test folder outside the repository holding the README's example and a deliberately failing
copy of it (which also names a scenario by the marker, relative to its file, and waits less).

The installed copy gets this checkout's compiled-kernel cache, with the sources' modification
times (what Numba compares), so the SITL does not spend minutes compiling; without it the
test is only slower."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("mavlink_io", "sitl", "flight_controller", "analysis", "gcs_tools")
FAILING_COPY = '''import pytest


@pytest.mark.autogyro_scenario("scenarios/short.toml")
def test_pitch_up_to_the_wrong_angle(autogyro_flight):
    autogyro_flight.set_attitude(beta_deg=5.5)
    autogyro_flight.wait(10)
    assert abs(autogyro_flight.state().beta_deg - 7.5) < 0.1  # deliberately wrong
'''


def readme_example() -> str:
    """The README's fixture example, verbatim."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"^```python\n(.*?)^```", readme, flags=re.S | re.M)
    return next(b for b in blocks if "def test_pitch_up(autogyro_flight)" in b)


def install_package(where: Path) -> Path:
    """pip's install of this checkout (its tracked and new files) into where/site."""
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "--cached", "--others",
                            "--exclude-standard"], capture_output=True, text=True, check=True)
    source = where / "source"
    for name in files.stdout.splitlines():
        if name.split("/")[0] in (*PACKAGES, "pyproject.toml", "README.md"):
            (source / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, source / name)
    site = where / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                           "--no-build-isolation", "--target", str(site), str(source)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _copy_kernel_cache(site)
    return site


def _copy_kernel_cache(site: Path) -> None:
    for package in PACKAGES:
        for cache in (ROOT / package).rglob("__pycache__/*.nb[ic]"):
            target = site / cache.relative_to(ROOT)
            if target.parent.parent.is_dir():
                target.parent.mkdir(exist_ok=True)
                shutil.copy2(cache, target)
        for source in (ROOT / package).rglob("*.py"):
            installed = site / source.relative_to(ROOT)
            if installed.exists():
                stat = source.stat()
                os.utime(installed, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def run_dirs(junit: Path) -> dict[str, Path]:
    """Test name -> its autogyro run directory (the junit property the plugin adds)."""
    cases = ET.parse(junit).getroot().iter("testcase")
    return {c.get("name"): Path(p.get("value")) for c in cases
            for p in c.iter("property") if p.get("name") == "autogyro_run_dir"}


@pytest.mark.slow
def test_readme_example_passes_from_outside_and_a_failing_copy_names_its_run(tmp_path):
    site = install_package(tmp_path / "install")
    user = tmp_path / "user_repository"
    (user / "scenarios").mkdir(parents=True)
    shutil.copy(ROOT / "tests" / "scenarios" / "short.toml", user / "scenarios")
    (user / "test_example.py").write_text(readme_example())
    (user / "test_failing_copy.py").write_text(FAILING_COPY)
    env = {**os.environ, "PYTHONPATH": str(site)}
    where = subprocess.run([sys.executable, "-c", "import gcs_tools; print(gcs_tools.__file__)"],
                           cwd=user, env=env, capture_output=True, text=True, timeout=60)
    assert Path(where.stdout.strip()).is_relative_to(site), where.stdout + where.stderr
    proc = subprocess.run([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-rA",
                           "--junitxml", "report.xml", "--basetemp", str(tmp_path / "user_tmp")],
                          cwd=user, env=env, capture_output=True, text=True, timeout=3600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out
    assert "autogyro-sitl-0.1.0" in out  # pytest lists the plugin: found by its entry point
    assert "PASSED test_example.py::test_pitch_up" in out
    assert "FAILED test_failing_copy.py::test_pitch_up_to_the_wrong_angle" in out
    named = re.search(r"autogyro run directory \(kept\): (\S+)", out)
    assert named, out
    kept = Path(named[1])
    assert (kept / "summary.json").exists() and (kept / "short.mcap").exists()
    assert 'name = "short"' in (kept / "scenario.toml").read_text()  # the marker's scenario
    dirs = run_dirs(user / "report.xml")
    assert dirs["test_pitch_up_to_the_wrong_angle"] == kept
    assert not dirs["test_pitch_up"].exists()  # a passing test's directory is cleaned
