"""sitl/trim_cache.py: a trim read back is the one computed, bit for bit; every input of the
trim names its own file; a damaged file is computed again; the cache can be off or unwritable
without a run noticing more than the time."""

from __future__ import annotations

import dataclasses
import json
import shutil
from dataclasses import replace

import numpy as np
import pytest

from sitl import trim_cache
from sitl.model import layout
from sitl.model.params import VehicleParams
from sitl.model.trim import Trim
from tests.sitl_harness import ROOT


def _same_bits(a: Trim, b: Trim) -> bool:
    return all(np.asarray(getattr(a, f.name)).tobytes() == np.asarray(getattr(b, f.name)).tobytes()
               for f in dataclasses.fields(Trim))


def _made_up_trim(rng) -> Trim:
    return Trim(rng.normal(size=layout.N_X), 4.5, 10.0, rng.normal(size=4), rng.normal(size=4),
                rng.normal(size=3), rng.normal(size=3), 123.25, -0.0, 40.0)


@pytest.fixture()
def counted_trims(monkeypatch, rng):
    """trim_cache's trim replaced by one that makes up a result and counts its calls."""
    calls = []

    def fake_trim(params, beta_deg, *, dt, brake_limits_nm):
        calls.append((beta_deg, dt))
        return _made_up_trim(rng)

    monkeypatch.setattr(trim_cache, "trim", fake_trim)
    return calls


def test_a_kept_trim_is_the_computed_one_bit_for_bit(tmp_path, monkeypatch):
    environ = {"AUTOGYRO_CACHE_DIR": str(tmp_path)}
    computed = trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    files = list((tmp_path / "trims").iterdir())
    assert [f.suffix for f in files] == [".json"]  # no temporary file left beside it

    def no_trim(*args, **kwargs):
        raise AssertionError("the kept trim should have been read, not computed")

    monkeypatch.setattr(trim_cache, "trim", no_trim)
    kept = trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    assert _same_bits(kept, computed)
    assert kept.x is not computed.x and kept.x.dtype == np.float64


def test_every_input_names_its_own_file():
    p = VehicleParams()
    base = trim_cache.trim_key(p, 4.5, 0.01, (-1.0, 0.0), "model")
    windier = replace(p, environment=replace(p.environment, wind_speed_m_per_s=10.5))
    longer = replace(p, tether=replace(p.tether, length_m=1000.000001))
    others = [trim_cache.trim_key(windier, 4.5, 0.01, (-1.0, 0.0), "model"),
              trim_cache.trim_key(longer, 4.5, 0.01, (-1.0, 0.0), "model"),
              trim_cache.trim_key(p, 4.5000001, 0.01, (-1.0, 0.0), "model"),
              trim_cache.trim_key(p, 4.5, 0.004, (-1.0, 0.0), "model"),
              trim_cache.trim_key(p, 4.5, 0.01, (-2.0, 0.0), "model"),
              trim_cache.trim_key(p, 4.5, 0.01, (-1.0, 0.0), "model, edited")]
    assert len(set(others)) == len(others) and base not in others
    assert trim_cache.trim_key(VehicleParams(), 4.5, 0.01, (-1, 0), "model") == base


def test_any_change_to_the_model_source_changes_the_fingerprint(tmp_path):
    copy = tmp_path / "model"
    shutil.copytree(trim_cache.MODEL_SOURCE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    original = trim_cache.model_fingerprint(copy)
    assert original == trim_cache.model_fingerprint()
    tether = copy / "tether.py"
    text = tether.read_text()
    tether.write_text(text.replace("=", "= ", 1))
    edited = trim_cache.model_fingerprint(copy)
    tether.write_text(text)
    assert trim_cache.model_fingerprint(copy) == original
    (copy / "extra.py").write_text("")
    assert len({original, edited, trim_cache.model_fingerprint(copy)}) == 3


@pytest.mark.parametrize("damage", ["", "{not json", '{"x": [1, 2]}', "nan", "truncated"])
def test_a_damaged_file_is_computed_again_and_replaced(tmp_path, counted_trims, damage):
    environ = {"AUTOGYRO_CACHE_DIR": str(tmp_path)}
    first = trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    (path,) = (tmp_path / "trims").iterdir()
    text = path.read_text()
    damaged = {"truncated": text[: len(text) // 2],
               "nan": text.replace(repr(first.tether_horizontal_n), "NaN", 1)}.get(damage, damage)
    path.write_text(damaged)
    again = trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    assert len(counted_trims) == 2 and not _same_bits(again, first)
    assert _same_bits(trim_cache.read_trim(path), again)  # replaced by the new result
    assert _same_bits(trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ), again)
    assert len(counted_trims) == 2


@pytest.mark.parametrize(("name", "value"), [
    ("spin_up_s", "forty"), ("spin_up_s", {}), ("spin_up_s", True), ("beta_deg", [4.5]),
    ("x", [0.0] * 51), ("x", [0.0] * 51 + ["0"]), ("brakes_nm", 0.0), ("mean_force_n", None),
    ("wind_m_s", 1e400)])
def test_a_field_of_the_wrong_kind_is_computed_again(tmp_path, counted_trims, name, value):
    environ = {"AUTOGYRO_CACHE_DIR": str(tmp_path)}
    trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    (path,) = (tmp_path / "trims").iterdir()
    record = json.loads(path.read_text())
    record[name] = value
    path.write_text(json.dumps(record))  # 1e400 is written as Infinity
    assert trim_cache.read_trim(path) is None
    again = trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    assert len(counted_trims) == 2 and _same_bits(trim_cache.read_trim(path), again)


def test_an_unwritable_folder_costs_only_the_time(tmp_path, counted_trims):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    environ = {"AUTOGYRO_CACHE_DIR": str(blocker)}  # trims/ cannot be made under a file
    for _ in range(2):
        assert trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ).x.shape == (52,)
    assert len(counted_trims) == 2 and blocker.read_text() == ""


@pytest.mark.parametrize("off", ["0", "off", "No", "false"])
def test_turned_off_it_neither_reads_nor_writes(tmp_path, counted_trims, off):
    environ = {"AUTOGYRO_CACHE_DIR": str(tmp_path), "AUTOGYRO_TRIM_CACHE": off}
    trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    trim_cache.cached_trim(VehicleParams(), 4.5, environ=environ)
    assert len(counted_trims) == 2 and list(tmp_path.iterdir()) == []


def test_the_folder_follows_the_environment(tmp_path):
    assert trim_cache.cache_folder({"AUTOGYRO_CACHE_DIR": "/a", "XDG_CACHE_HOME": "/b"}) == \
        trim_cache.Path("/a/trims")
    assert trim_cache.cache_folder({"XDG_CACHE_HOME": "/b"}) == \
        trim_cache.Path("/b/autogyro-sitl/trims")
    assert trim_cache.cache_folder({}) == \
        trim_cache.Path.home() / ".cache" / "autogyro-sitl" / "trims"
    assert trim_cache.cache_folder({"AUTOGYRO_TRIM_CACHE": "1", "XDG_CACHE_HOME": "/b"}) == \
        trim_cache.Path("/b/autogyro-sitl/trims")
    assert trim_cache.cache_folder({"AUTOGYRO_TRIM_CACHE": "0", "XDG_CACHE_HOME": "/b"}) is None


def test_an_offline_run_from_a_kept_trim_flies_the_same_bits(tmp_path, monkeypatch):
    """The offline runner trims through the cache: its second run computes no trim and
    flies the first run's trajectory exactly."""
    from gcs_tools.offline import SIGNALS, run_offline
    from gcs_tools.scenario import load_scenario

    monkeypatch.setenv("AUTOGYRO_CACHE_DIR", str(tmp_path))
    computed, real_trim = [], trim_cache.trim

    def counted_trim(*args, **kwargs):
        computed.append(args)
        return real_trim(*args, **kwargs)

    monkeypatch.setattr(trim_cache, "trim", counted_trim)
    scenario = replace(load_scenario(ROOT / "scenarios" / "smoke.toml", SIGNALS), duration_s=2.0)
    first, second = run_offline(scenario), run_offline(scenario)
    assert len(computed) == 1 and _same_bits(first.trim, second.trim)
    assert first.timeseries.keys() == second.timeseries.keys()
    for name, values in first.timeseries.items():
        assert values.tobytes() == second.timeseries[name].tobytes(), name
