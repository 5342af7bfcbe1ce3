"""Shared fixtures: models are built once per session (the kernels compile once, then cache)."""

import os
import shutil
import signal
import tempfile

import numpy as np
import pytest

from sitl.model.model import Model
from sitl.model.params import VehicleParams
from sitl.model.states import representative_state

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    # A suite a script started in the background inherits SIGINT ignored (bash ignores it for
    # its background jobs) and exec would pass that on to every process the tests start, so a
    # test's Ctrl-C to a run would go unheard. A handler is reset to the default on exec, so
    # the runs start as in a terminal.
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def params():
    return VehicleParams()


@pytest.fixture(scope="session")
def model(params):
    return Model(params)


@pytest.fixture(scope="session")
def free_model(params):
    """Mechanics alone: no aerodynamics, no tether (brakes still act)."""
    return Model(params, aero=False, tether=False)


@pytest.fixture(autouse=True, scope="module")
def _no_process_outlives_its_module():
    """Whatever a module's tests started through tests/sitl_harness.py ends with the module."""
    yield
    from tests.sitl_harness import stop_all

    stop_all()


@pytest.fixture()
def rng():
    return np.random.default_rng(20261214)


# --- the reliability table (tests/reliability.py) -------------------------------------------
from tests.reliability import Recorder  # noqa: E402

_RECORDER = Recorder()


def pytest_addoption(parser):
    parser.addoption("--reliability-report", metavar="FILE",
                     help="write the reliability table of the fault tests to FILE")


def _distributed(config) -> bool:
    """Whether this run hands its tests to pytest-xdist workers (`-n N`, N > 0). False in the
    workers themselves: xdist clears their -n."""
    return bool(getattr(config.option, "numprocesses", None))


def pytest_configure(config):
    if config.getoption("--reliability-report") and _distributed(config):
        raise pytest.UsageError("--reliability-report gathers its rows in one process: "
                                "run it without -n (or with -n 0)")
    if not hasattr(config, "workerinput"):  # the workers and every process they start inherit it
        os.environ["AUTOGYRO_CACHE_DIR"] = tempfile.mkdtemp(prefix="autogyro-test-cache-")


def pytest_unconfigure(config):
    """The suite's trim cache (sitl/trim_cache.py) starts empty and goes with the session: each
    trim the suite needs is computed in it once, and nothing of a user's cache is read."""
    if not hasattr(config, "workerinput"):
        shutil.rmtree(os.environ.pop("AUTOGYRO_CACHE_DIR", ""), ignore_errors=True)


# The modules that take minutes (--durations), first: with workers, a file is one unit of work
# (--dist loadfile keeps a module's fixtures in one process), dealt in collection order, so a
# long one dealt last would run on alone at the end.
LONG_MODULES_FIRST = ("test_soak.py", "test_readme_commands.py", "test_link_faults.py",
                      "test_sitl_process.py", "test_batch.py", "test_compat_mavsdk.py")


def pytest_collection_modifyitems(config, items):
    if hasattr(config, "workerinput"):  # the workers collect; their order is the one dealt
        rank = {name: i for i, name in enumerate(LONG_MODULES_FIRST)}
        items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


def pytest_sessionstart(session):
    """With workers, compile the model once before they start (xdist starts them after this
    hook): otherwise they all compile at once, and a SITL started meanwhile compiles again,
    which on two cores can outlast its ready timeout. Alone, the first test compiles it."""
    if _distributed(session.config):
        model = Model(VehicleParams())
        model.advance(representative_state(), 0.0, 0.01, 1, np.zeros(4), model.default_wind)


@pytest.fixture()
def reliability(request):
    """record(fault, injection, count, held): one row of docs/reliability.md."""
    return lambda *args: _RECORDER.record(request, *args)


def pytest_runtest_logreport(report):
    if report.when == "call" or (report.when == "setup" and report.failed):
        previous = _RECORDER.outcomes.get(report.nodeid, True)
        _RECORDER.outcomes[report.nodeid] = previous and report.passed


def pytest_sessionfinish(session):
    path = session.config.getoption("--reliability-report")
    if path and _RECORDER.rows:
        from pathlib import Path

        from tests.reliability import kept_part

        old = Path(path).read_text() if Path(path).exists() else ""
        Path(path).write_text(_RECORDER.markdown(kept_part(old)))
