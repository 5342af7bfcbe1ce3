"""The suite's soak: scenarios/soak.toml cut to a quarter of a simulated hour (the pitch
reference stepping every five minutes instead of every hour), flown through the whole chain at
--speed max in lockstep. Every process's memory, sampled each simulated minute, must stay flat
after the warm-up (a quarter of the run), and the post-run analysis must stay small. This is a
leak detector with a coarse bound: the six-hour soak documented in docs/reliability.md
measures the growth itself. A quarter hour resolves it: the RSS moves in 4 kB pages, 0.02 MB
per hour over the 675 s fitted; the station's growth after the warm-up measured 0.86 MB per
hour here (its buffers still settling), 0.52 over half an hour and 0.19 over six, the SITL's
and the flight controller's 0.00, against the 4 MB bound; a leak of a record per step (about
100 bytes at 250 Hz, 90 MB per hour) shows within a simulated minute."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest

from tests.sitl_harness import ROOT, autogyro

pytestmark = pytest.mark.slow  # 1.6 min of wall time alone, 4 to 7 beside another worker
SOAK_S = 900
STEP_EVERY_S = 300
LEAK_MB_PER_H = 4.0  # measured 0.86 (station), 0.0 (SITL, FC); 8 with the log's old index
ANALYSIS_MB = 150.0  # measured 79 in 30 min (log pass, figures); the old full load: ~300/h
PROCESSES = ("station", "sitl", "fc")


def cut_soak(path) -> None:
    """soak.toml flown for SOAK_S with a step every STEP_EVERY_S and its checks cut to fit."""
    text = (ROOT / "scenarios" / "soak.toml").read_text()
    head = text[:text.index("[[actions]]")]
    head = re.sub(r"^duration_s = .*$", f"duration_s = {SOAK_S}", head, flags=re.M)
    actions = "".join(f"[[actions]]\nt_s = {t}\nbeta_ref_deg = {5.0 if i % 2 == 0 else 4.5}\n\n"
                      for i, t in enumerate(range(STEP_EVERY_S, SOAK_S, STEP_EVERY_S)))
    checks = (f'[[checks]]\nname = "beta holds the reference at the end"\n'
              f'signal = "beta_error_deg"\nstat = "mean_abs"\nfrom_s = {SOAK_S - 100}\n'
              f'to_s = {SOAK_S}\nmax = 0.05\n\n'
              f'[[checks]]\nname = "roll stays small"\nsignal = "xi_deg"\nstat = "max_abs"\n'
              f'from_s = 200\nto_s = {SOAK_S}\nmax = 0.5\n')
    path.write_text(head + actions + checks)


@pytest.fixture(scope="module")
def soak(tmp_path_factory):
    folder = tmp_path_factory.mktemp("soak")
    cut_soak(folder / "soak_cut.toml")
    done = autogyro("run", str(folder / "soak_cut.toml"), "--out", str(folder / "run"),
                    timeout=1800)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads((folder / "run" / "summary.json").read_text()), folder / "run", done.stdout


def test_the_soak_flies_and_passes(soak):
    summary, _, _ = soak
    assert summary["passed"] and summary["failure"] is None, summary["checks"]
    assert summary["duration_s"] == pytest.approx(SOAK_S, abs=1.0)


def test_memory_is_sampled_every_simulated_minute(soak):
    _, out, _ = soak
    rows = list(csv.DictReader((out / "memory.csv").open()))
    times = np.array([float(r["t_s"]) for r in rows])
    assert abs(len(rows) - (SOAK_S / 60 + 1)) <= 2
    assert np.all(np.diff(times) > 0) and times[-1] >= SOAK_S - 1.0
    for name in PROCESSES:
        rss = np.array([float(r[f"{name}_rss_mb"]) for r in rows])
        assert np.all(np.isfinite(rss)) and np.all(rss > 20.0), name


def test_no_process_grows_after_the_warm_up(soak):
    memory = soak[0]["chain"]["memory"]
    assert memory["samples"] >= SOAK_S / 60
    assert memory["warm_up_s"] == pytest.approx(SOAK_S / 4, abs=1.0)
    for name in PROCESSES:
        figures = memory["processes"][name]
        growth = figures["growth_mb_per_h"]
        assert growth is not None and math.isfinite(growth), name
        assert growth < LEAK_MB_PER_H, (name, figures)
    told = f"memory growth per simulated hour after {SOAK_S // 4} s"
    assert told in soak[2]  # told, not only filed


def test_the_analysis_stays_small(soak):
    analysis = soak[0]["analysis_memory_mb"]
    assert 0.0 <= analysis["peak_above_before_mb"] < ANALYSIS_MB, analysis
