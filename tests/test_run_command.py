"""`autogyro run --offline` end to end on the smoke scenario: real process, real files."""

import json

import numpy as np
import pytest

from tests.sitl_harness import ROOT, autogyro

SUMMARY_KEYS = ("beta_error_deg", "chi_peak_deg", "xi_peak_deg", "u_min_nm", "u_max_nm",
                "omega_before_rad_s", "omega_after_rad_s", "y_c_final_m", "z_c_before_m",
                "z_c_after_m", "x_c_before_m", "x_c_after_m", "tension_before_n",
                "tension_after_n", "mu_before", "mu_after", "checks")


def _run(*args):
    return autogyro("run", *args)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("smoke")
    proc = _run("scenarios/smoke.toml", "--offline", "--out", str(out))
    return proc, out


def test_smoke_run_passes_and_writes_everything(smoke):
    proc, out = smoke
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for name in ("timeseries.npz", "summary.json", "attitude_control.png", "rotor_states.png",
                 "scenario.toml"):
        assert (out / name).stat().st_size > 100, name
    assert proc.stdout.count("PASS") == 4 and "FAIL" not in proc.stdout  # every smoke check


def test_summary_has_every_key_and_the_trends(smoke):
    summary = json.loads((smoke[1] / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert key in summary, key
    assert summary["passed"] is True and summary["diverged"] is None
    assert summary["u_min_nm"] >= -1.0 and summary["u_max_nm"] <= 0.0
    assert summary["z_c_after_m"] > summary["z_c_before_m"]  # beta up, altitude up
    assert summary["x_c_after_m"] < summary["x_c_before_m"]
    assert summary["tension_after_n"] > summary["tension_before_n"]


def test_time_series_is_complete(smoke):
    series = np.load(smoke[1] / "timeseries.npz")
    t = series["t_s"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(120.0)
    assert np.allclose(np.diff(t), 0.1)
    assert series["beta_ref_deg"][-1] == 5.0


@pytest.mark.slow
def test_a_failing_check_exits_1(tmp_path):
    text = (ROOT / "scenarios" / "smoke.toml").read_text().replace("max = 0.5", "max = 0.001")
    strict = tmp_path / "strict.toml"
    strict.write_text(text)
    proc = _run(str(strict), "--offline", "--out", str(tmp_path / "out"))
    assert proc.returncode == 1 and "FAIL  roll and yaw stay small" in proc.stdout


def test_a_bad_scenario_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("duration_s = 10\n[initial]\nbeta = 3\n")
    proc = _run(str(bad), "--offline", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"autogyro run: error: {bad}: [initial]: unknown key 'beta'; "
                                   "allowed: beta_ref_deg")
