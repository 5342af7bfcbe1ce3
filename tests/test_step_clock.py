"""The per-step breakdown: the stage clock every process carries and the chain bench's report."""

import time

from gcs_tools.chain_bench import ChainBench, report_lines
from mavlink_io.step_clock import StepClock


def test_stages_add_up_to_the_loop_and_divide_by_its_steps():
    clock = StepClock()
    start = time.perf_counter()
    for _ in range(4):
        clock.start()
        time.sleep(0.002)
        clock.lap("work")
        clock.lap("nothing")
        clock.step()
    wall = time.perf_counter() - start
    per_step = clock.us_per_step()
    assert list(per_step) == ["work", "nothing"]
    assert 2000 <= per_step["work"] <= wall / 4 * 1e6
    assert per_step["nothing"] < per_step["work"] / 10
    assert sum(clock.seconds.values()) <= wall


def test_time_between_loops_belongs_to_no_stage():
    clock = StepClock()
    time.sleep(0.01)
    clock.start()
    clock.lap("work")
    clock.step()
    assert clock.us_per_step()["work"] < 5000


def test_report_ends_with_the_real_time_factor_and_leaves_waiting_out_of_busy():
    bench = ChainBench(600.0, 30.0, 8.0, 150000,
                       {"SITL": {"wait": 50.0, "physics": 100.0},
                        "flight controller": {"wait": 120.0, "estimator": 30.0}},
                       {"SITL": 27.0, "flight controller": 12.0, "station": 3.0})
    lines = report_lines(bench)
    assert lines[-1] == "chain real-time factor: 20.0"
    sitl = next(line for line in lines if line.startswith("  SITL"))
    assert "busy 100.0" in sitl and "90 % of a core" in sitl
    assert any("all processes: 42.0 CPU s, 140 % of a core" in line for line in lines)


def test_figures_per_another_loops_steps():
    """The station polls at its own pace; its figures are per the SITL's 4 ms steps."""
    clock = StepClock()
    clock.seconds["log"] = 0.003
    clock.steps = 7
    assert clock.us_per_step(steps=1000) == {"log": 3.0}
    assert clock.us_per_step() == {"log": round(0.003 / 7 * 1e6, 2)}
