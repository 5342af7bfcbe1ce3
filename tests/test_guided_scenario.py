"""Altitude hold as a scenario (the action table's `mode` and `altitude_m`): the same file
flown offline and through the chain (`autogyro run`: the scripted station sends DO_SET_MODE and
a z-only SET_POSITION_TARGET_LOCAL_NED, confirmed by HEARTBEAT and POSITION_TARGET_LOCAL_NED)
passes its checks both ways, and the two agree."""

from __future__ import annotations

import numpy as np
import pytest

from tests.run_tools import chain_summary as run_chain
from tests.run_tools import check_results, flown_offline
from tests.sitl_harness import ROOT

pytestmark = pytest.mark.slow  # the chain run: ~1 min of wall time
SCENARIO = ROOT / "tests" / "scenarios" / "altitude_short.toml"


@pytest.fixture(scope="module")
def chain_summary(tmp_path_factory):
    return run_chain(SCENARIO, tmp_path_factory.mktemp("altitude_chain"))


def test_offline_passes():
    results = check_results(*flown_offline(SCENARIO))
    assert all(r["passed"] for r in results), results


def test_through_the_chain_passes_and_flies_altitude_hold(chain_summary):
    summary, out = chain_summary
    assert summary["passed"] and summary["failure"] is None, summary["checks"]
    series = np.load(out / "timeseries.npz")
    target = series["z_target_m"]
    assert np.nanmax(target) == pytest.approx(896.5, abs=1e-3)
    assert any("mode ALTITUDE" in t for t in summary["chain"]["statustexts"])
    assert not [e for e in summary["station_events"] if e["what"].startswith("mode")]  # ours


POSITION = ROOT / "tests" / "scenarios" / "position_short.toml"


@pytest.fixture(scope="module")
def position_chain(tmp_path_factory):
    return run_chain(POSITION, tmp_path_factory.mktemp("position_chain"))


def test_station_keeping_offline_passes():
    results = check_results(*flown_offline(POSITION))
    assert all(r["passed"] for r in results), results


def test_station_keeping_through_the_chain_passes(position_chain):
    """The scripted station selects position hold (DO_SET_MODE) and sends the y-only target;
    the flight controller flies it on its EKF's GPS-aided position."""
    summary, out = position_chain
    assert summary["passed"] and summary["failure"] is None, summary["checks"]
    assert any("mode POSITION" in t for t in summary["chain"]["statustexts"])
    y = np.load(out / "timeseries.npz")["y_c_m"]
    assert np.nanmax(y) < 20.0  # no overshoot past the target by more than a third
