"""The flight controller's parameter table: names, ranges, consistency, persistence."""

from types import SimpleNamespace

import pytest

from flight_controller.autopilot import Autopilot
from flight_controller.parameters import REFERENCE_LIMITS_DEG, ParameterFileError, ParameterTable


def _fc():
    face = SimpleNamespace(gcs_timeout_s=5.0, reference_limits_deg=dict(REFERENCE_LIMITS_DEG),
                           failure_injection_enabled=True)
    return SimpleNamespace(autopilot=Autopilot(rate_hz=100.0), face=face)


@pytest.fixture()
def table():
    return ParameterTable(_fc())


def test_every_gain_limit_and_rate_is_a_parameter(table):
    assert table.names == ["KP_BETA", "KI_BETA", "KP_XI", "KI_XI", "KP_CHI", "KI_CHI",
                           "U_MIN_NM", "U_MAX_NM", "ALT_KP", "ALT_KI", "ALT_KD",
                           "ALT_BETA_MIN", "ALT_BETA_MAX", "ALT_TENSION_MAX", "ALT_Z_MIN",
                           "ALT_Z_MAX", "POS_KP_Y", "POS_KI_Y", "POS_KD_Y", "POS_XI_MAX",
                           "MAX_WIND_TAU", "MAX_BETA_RATE", "MAX_BETA_MARGIN", "CTRL_RATE_HZ",
                           "GCS_TIMEOUT_S",
                           "REF_BETA_MIN", "REF_BETA_MAX", "REF_XI_MIN", "REF_XI_MAX",
                           "REF_CHI_MIN", "REF_CHI_MAX", "SYS_FAILURE_EN"]
    assert table.get("KP_BETA") == 100.0 and table.get("U_MIN_NM") == -1.0
    assert table.get("CTRL_RATE_HZ") == 100.0 and table.get("REF_BETA_MAX") == 15.0
    assert all(len(name) <= 16 for name in table.names)


def test_failure_injection_switch_takes_zero_or_one(table):
    assert table.get("SYS_FAILURE_EN") == 1.0  # a simulator's default: on (docs/winch.md)
    assert table.set("SYS_FAILURE_EN", 0.0) and not table.fc.face.failure_injection_enabled
    assert not table.set("SYS_FAILURE_EN", 0.5) and table.get("SYS_FAILURE_EN") == 0.0
    assert table.set("SYS_FAILURE_EN", 1.0) and table.fc.face.failure_injection_enabled


def test_rates_and_reference_limits_are_checked(table):
    assert table.set("CTRL_RATE_HZ", 50.0) and table.fc.autopilot.rate_hz == 50.0
    assert not table.set("CTRL_RATE_HZ", 0.0) and not table.set("CTRL_RATE_HZ", 1000.0)
    assert table.set("REF_BETA_MAX", 9.0) and table.fc.face.reference_limits_deg["beta"] == \
        (0.0, 9.0)
    assert not table.set("REF_BETA_MIN", 9.5)  # would not be below the maximum
    assert table.set("GCS_TIMEOUT_S", 2.0) and table.fc.face.gcs_timeout_s == 2.0


def test_out_of_range_nan_unknown_and_inconsistent_are_refused(table):
    assert not table.set("KP_BETA", -1.0)
    assert not table.set("KP_BETA", float("nan"))
    assert not table.set("NOT_A_PARAM", 1.0)
    assert not table.set("U_MIN_NM", 0.0)  # would not be below u_max = 0
    assert table.get("KP_BETA") == 100.0 and table.get("U_MIN_NM") == -1.0
    assert table.set("KI_CHI", 3.5) and table.fc.autopilot.attitude_gains.ki_chi == 3.5


@pytest.mark.parametrize("name", ["params.toml", "params.json"])
def test_save_and_load_round_trip(table, tmp_path, name):
    table.set("KP_XI", 80.0)
    path = tmp_path / name
    table.save(path)
    assert path.read_text().startswith("{" if name.endswith(".json") else "KP_BETA = 100.0\n")
    fresh = ParameterTable(_fc())
    fresh.load(path)
    assert fresh.get("KP_XI") == 80.0


def test_a_toml_file_with_dependent_values_in_any_order(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("U_MAX_NM = -1.5\nU_MIN_NM = -2\nKP_BETA = 90\n")
    table = ParameterTable(_fc())
    table.load(path)
    assert (table.get("U_MIN_NM"), table.get("U_MAX_NM"), table.get("KP_BETA")) == \
        (-2.0, -1.5, 90.0)


@pytest.mark.parametrize("text, message", [
    ("KP_BETA = -5\n", "KP_BETA = -5 is out of range [0, 1e+06]"),
    ("KP_BETA = 'high'\n", "KP_BETA = 'high': expected a number in [0, 1e+06]"),
    ("KP_BETTA = 5\n", "unknown parameter 'KP_BETTA'; known: KP_BETA"),
    ("KP_BETA: 5\n", "not valid TOML"),
    ("U_MIN_NM = 0\n", "U_MIN_NM = 0 refused: U_MIN_NM must stay below U_MAX_NM"),
])
def test_a_bad_file_is_refused_whole_with_one_line(tmp_path, text, message):
    path = tmp_path / "p.toml"
    path.write_text("KP_XI = 50\n" + text)
    table = ParameterTable(_fc())
    with pytest.raises(ParameterFileError) as err:
        table.load(path)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert table.get("KP_XI") == 100.0 or "refused" in message  # read fails before applying
