"""The pytest plugin (entry point `pytest11: autogyro`): the `autogyro_flight` fixture.

    def test_pitch_up(autogyro_flight):
        autogyro_flight.set_attitude(beta_deg=5.5)
        autogyro_flight.wait(60)
        assert abs(autogyro_flight.state().beta_deg - 5.5) < 0.1

Each test gets its own flight (gcs_tools.flight.Flight, started; function scope): from trim
with the default vehicle, or the scenario named by `@pytest.mark.autogyro_scenario("PATH")`
(relative to the test file) or by `--autogyro-scenario PATH` (relative to the current
directory). Its run directory is DIR/<test name>/ with `--autogyro-runs DIR`, else a fresh
folder under pytest's temporary directory. A test that fails keeps its directory, and the
failure report names it (section "autogyro"; also the junit property `autogyro_run_dir`);
a test that passes has it deleted unless `--autogyro-keep all`. The flight is stopped after
the test whatever happened (no processes outlive it); its checks are not asserted for you:
`autogyro_flight.stop().passed` does that.

Loaded by every pytest run in an environment with autogyro-sitl installed, so this module
imports nothing but pytest until a test asks for the fixture (`-p no:autogyro` disables it).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

RUN_DIR = pytest.StashKey[Path]()
REPORTS = pytest.StashKey[dict]()


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("autogyro", "autogyro-sitl flights (the autogyro_flight fixture)")
    group.addoption("--autogyro-scenario", metavar="PATH",
                    help="scenario file the autogyro_flight fixture flies when a test has no "
                         "autogyro_scenario marker (default: from trim, default vehicle)")
    group.addoption("--autogyro-speed", default="max", metavar="max|N",
                    help="max = lockstep as fast as it goes (default), N = N x real time")
    group.addoption("--autogyro-fc-command", metavar="CMD",
                    help="your flight controller instead of autogyro-fc (see `autogyro run "
                         "--help`: ports in AUTOGYRO_HIL_PORT, AUTOGYRO_GCS_PORT)")
    group.addoption("--autogyro-runs", metavar="DIR",
                    help="put each test's run directory in DIR/<test name>/ (default: under "
                         "pytest's temporary directory)")
    group.addoption("--autogyro-keep", choices=("failed", "all"), default="failed",
                    help="which run directories to keep: those of failed tests (default) or all")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "autogyro_scenario(path): the scenario file the autogyro_flight fixture "
                   "flies (relative to the test file)")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call):
    """Remembers each phase's report; a failed one names the kept run directory."""
    outcome = yield
    report = outcome.get_result()
    item.stash.setdefault(REPORTS, {})[report.when] = report
    run_dir = item.stash.get(RUN_DIR, None)
    if run_dir is not None and report.failed:
        report.sections.append(("autogyro", f"autogyro run directory (kept): {run_dir}"))


@pytest.fixture
def autogyro_flight(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory):
    """A started gcs_tools.flight.Flight for this test; stopped after it."""
    from gcs_tools.flight import Flight

    config = request.config
    run_dir = _run_dir(request, tmp_path_factory)
    request.node.stash[RUN_DIR] = run_dir
    request.node.user_properties.append(("autogyro_run_dir", str(run_dir)))
    options = {"speed": config.getoption("--autogyro-speed"),
               "fc_command": config.getoption("--autogyro-fc-command")}
    scenario = _scenario_path(request)
    flight = (Flight.from_scenario(scenario, run_dir, **options) if scenario else
              Flight.from_trim(run_dir, name="flight", **options))
    try:
        yield flight.start()
    finally:
        flight.stop()
    if _passed(request.node) and config.getoption("--autogyro-keep") != "all":
        shutil.rmtree(run_dir, ignore_errors=True)


def _scenario_path(request: pytest.FixtureRequest) -> Path | None:
    marker = request.node.get_closest_marker("autogyro_scenario")
    if marker is not None:
        if len(marker.args) != 1:
            raise pytest.UsageError("@pytest.mark.autogyro_scenario takes one path")
        return Path(request.node.path).parent / marker.args[0]
    option = request.config.getoption("--autogyro-scenario")
    return Path(option) if option else None


def _run_dir(request: pytest.FixtureRequest, factory: pytest.TempPathFactory) -> Path:
    name = re.sub(r"[^A-Za-z0-9_.-]+", "_", request.node.name)[:100]
    root = request.config.getoption("--autogyro-runs")
    if root is None:
        return factory.mktemp(f"autogyro-{name}", numbered=True)
    run_dir = Path(root) / name
    shutil.rmtree(run_dir, ignore_errors=True)  # an earlier session's run of this test
    run_dir.mkdir(parents=True)
    return run_dir


def _passed(item: pytest.Item) -> bool:
    reports = item.stash.get(REPORTS, {})
    return bool(reports) and all(r.passed for r in reports.values())
