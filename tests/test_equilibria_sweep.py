"""`autogyro equilibria`: value parsing, the CSV, the figures, and local vs Dask engines."""

import time
from pathlib import Path

import pytest

from analysis.equilibria_cli import SweepInputError, parse_values
from analysis.equilibria_sweep import SweepSpec, run_dask, run_local
from analysis.equilibria_table import point_row, read_csv
from gcs_tools.cli import main as autogyro
from tests.dask_cluster import local_cluster

ROOT = Path(__file__).resolve().parents[1]
SMALL = SweepSpec((4.5, 6.0), (10.0,), (1000.0, 1500.0))


def test_ranges_include_the_stop_and_lists_are_sorted():
    assert parse_values("--beta", "3:10:0.5") == tuple(3.0 + 0.5 * k for k in range(15))
    assert parse_values("--wind", "12,8,10") == (8.0, 10.0, 12.0)
    assert parse_values("--tether", "1000") == (1000.0,)
    assert parse_values("--beta", "4.5:5:0.1")[-1] == 5.0


@pytest.mark.parametrize("option, text", [("--beta", "3:x"), ("--beta", "3:10"),
                                          ("--beta", "10:3:0.5"), ("--beta", "3:10:0"),
                                          ("--wind", "0,10"), ("--wind", "8,,10"),
                                          ("--tether", "-5"), ("--beta", "90")])
def test_bad_values_are_refused_naming_the_option(option, text):
    with pytest.raises(SweepInputError, match=f"^{option} .*START:STOP:STEP"):
        parse_values(option, text)


def test_bad_input_is_one_line_and_exit_2(capsys):
    assert autogyro(["equilibria", "--beta", "3:x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--beta '3:x'" in err[0] and "START:STOP:STEP" in err[0]


def test_default_sweep_is_the_three_figures():
    from analysis.equilibria_cli import DEFAULT_BETA, DEFAULT_TETHER, DEFAULT_WIND
    spec = SweepSpec(parse_values("--beta", DEFAULT_BETA), parse_values("--wind", DEFAULT_WIND),
                     parse_values("--tether", DEFAULT_TETHER))
    assert spec.n_points >= 40 and len(spec.tasks(_params())) == 45  # balances


def _params():
    from sitl.model.params import VehicleParams
    return VehicleParams()


@pytest.fixture(scope="module")
def local_points():
    return run_local(SMALL, _params(), workers=1)


@pytest.mark.slow
def test_csv_has_units_and_blanks_for_failures(tmp_path, capsys):
    out = tmp_path / "eq"
    rc = autogyro(["equilibria", "--beta", "4.5,20", "--wind", "10", "--tether", "1000",
                   "--out", str(out), "--quiet", "--workers", "1"])
    assert rc == 0
    header = (out / "equilibria.csv").read_text().splitlines()[0]
    for unit_column in ("beta [deg]", "V_w [m/s]", "l_t [m]", "z_ce [m]", "x_ce [m]",
                        "tension [N]", "mu_A [-]", "Omega_A [rad/s]", "u_1 [Nm]"):
        assert unit_column in header
    rows = read_csv(out / "equilibria.csv")
    good, bad = rows
    assert good["status"] == "converged" and good["z_ce_m"] > 0.0 and good["reason"] == ""
    assert bad["status"] != "converged" and bad["reason"]
    assert all(bad[key] is None for key in ("z_ce_m", "x_ce_m", "tension_n", "mu_A", "u1"))
    for png in ("tether_profiles.png", "equilibria_wind.png", "equilibria_tether.png"):
        assert (out / png).stat().st_size > 10_000
    assert "1 not" in capsys.readouterr().out


@pytest.fixture()
def cluster(tmp_path):
    """A real scheduler and two single-thread workers on loopback, always torn down."""
    pytest.importorskip("distributed")
    with local_cluster(tmp_path) as address:
        yield address


@pytest.mark.slow
def test_dask_cluster_gives_the_local_results(cluster, local_points):
    start = time.perf_counter()
    remote = run_dask(SMALL, _params(), cluster)
    assert time.perf_counter() - start < 120.0
    assert len(remote) == len(local_points) == SMALL.n_points
    for a, b in zip(local_points, remote):
        assert a.converged and b.converged
        assert point_row(a) == point_row(b)  # bit for bit: the same pure task on both engines
        assert (a.steady.profile_z_m == b.steady.profile_z_m).all()
