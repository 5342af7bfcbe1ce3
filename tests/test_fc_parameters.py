"""The flight controller's parameter table: names, ranges, consistency, persistence."""

from types import SimpleNamespace

import pytest

from flight_controller.attitude import AttitudeGains
from flight_controller.parameters import ParameterTable


@pytest.fixture()
def table():
    return ParameterTable(SimpleNamespace(gains=AttitudeGains()))


def test_every_gain_is_a_parameter(table):
    assert table.names == ["KP_BETA", "KI_BETA", "KP_XI", "KI_XI", "KP_CHI", "KI_CHI",
                           "U_MIN_NM", "U_MAX_NM"]
    assert table.get("KP_BETA") == 100.0 and table.get("U_MIN_NM") == -1.0
    assert all(len(name) <= 16 for name in table.names)


def test_out_of_range_nan_unknown_and_inconsistent_are_refused(table):
    assert not table.set("KP_BETA", -1.0)
    assert not table.set("KP_BETA", float("nan"))
    assert not table.set("NOT_A_PARAM", 1.0)
    assert not table.set("U_MIN_NM", 0.0)  # would not be below u_max = 0
    assert table.get("KP_BETA") == 100.0 and table.get("U_MIN_NM") == -1.0
    assert table.set("KI_CHI", 3.5) and table.fc.gains.ki_chi == 3.5


def test_save_and_load_round_trip(table, tmp_path):
    table.set("KP_XI", 80.0)
    path = tmp_path / "params.json"
    table.save(path)
    fresh = ParameterTable(SimpleNamespace(gains=AttitudeGains()))
    assert fresh.load(path) == [] and fresh.get("KP_XI") == 80.0
