"""Parameter files: defaults from docs/model.md, TOML overrides, and one clear line per mistake."""

from dataclasses import FrozenInstanceError

import pytest

from sitl.model.params import (
    ParameterError,
    VehicleParams,
    describe_params,
    load_params,
    params_from_dict,
    params_to_dict,
)


def test_defaults_are_the_papers_table(params):
    assert params.airframe.frame_mass_kg == 27.2
    assert params.rotor.blade_mass_kg == 2.5418
    assert params.airframe.hub_spacing_m == 11.754
    assert params.tether.axial_stiffness_n == 4.17e6
    assert params.tether.linear_density_kg_per_m == 0.022


def test_every_parameter_documents_unit_range_and_source():
    rows = describe_params()
    assert len(rows) > 25
    for row in rows:
        assert row["unit"] and row["doc"], row["name"]
        assert row["source"] in {"paper", "assumed", "calibrated"}, row["name"]
        if "choices" in row:
            assert row["default"] in row["choices"], row["name"]
        else:
            assert row["min"] <= row["default"] <= row["max"], row["name"]


def test_a_choice_loads_from_toml_and_round_trips(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[environment]\nwind_profile = 'log_law'\nwind_roughness_length_m = 0.1\n")
    params = load_params(path)
    assert params.environment.wind_profile == "log_law"
    assert params_from_dict(params_to_dict(params)) == params


def test_parameters_are_frozen(params):
    with pytest.raises(FrozenInstanceError):
        params.tether.length_m = 5.0


def test_toml_overrides_only_what_it_names(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[tether]\nlength_m = 1500\n[environment]\nwind_speed_m_per_s = 12.5\n")
    params = load_params(path)
    assert params.tether.length_m == 1500.0 and isinstance(params.tether.length_m, float)
    assert params.environment.wind_speed_m_per_s == 12.5
    assert params.airframe == VehicleParams().airframe


def _one_line_error(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_params(path)
    message = str(err.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


@pytest.mark.parametrize("text, expected", [
    ("[tether]\nlenght_m = 10\n", "[tether] unknown key 'lenght_m'; allowed: length_m"),
    ("[tethers]\nlength_m = 10\n", "unknown section [tethers]"),
    ("[tether]\nlength_m = -5\n", "[tether] length_m = -5 m is out of range [1, 100000]"),
    ("[rotor]\nchord_m = 'wide'\n", "[rotor] chord_m = 'wide': expected a number in m"),
    ("[rotor]\nelements_per_blade = 2.5\n", "elements_per_blade = 2.5: expected a whole number"),
    ("[rotor]\nelements_per_blade = true\n", "expected a number"),
    ("[environment]\nwind_speed_m_per_s = nan\n", "wind_speed_m_per_s = nan m/s is out of range"),
    ("tether = 3\n", "[tether] must be a table"),
    ("[tether\n", "not valid TOML"),
    ("[rotor]\ntip_radius_m = 4.5\n", "adjacent rotors overlap"),
    ("[airframe]\nhub_radius_m = 0.9\n[rotor]\ntip_radius_m = 0.5\n", "must exceed"),
])
def test_bad_files_give_one_clear_line(tmp_path, text, expected):
    assert expected in _one_line_error(tmp_path, text)


def test_missing_file(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        load_params(tmp_path / "nope.toml")


def test_dict_overrides_compose():
    base = params_from_dict({"tether": {"length_m": 500.0}})
    both = params_from_dict({"rotor": {"chord_m": 0.12}}, base)
    assert both.tether.length_m == 500.0 and both.rotor.chord_m == 0.12
