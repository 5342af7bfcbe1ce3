"""`autogyro bench --chain`: a scenario through the real chain (SITL, flight controller and the
logging station, as `autogyro run` flies it), and where each process spends a step.

Each process times its loop stage by stage (mavlink_io/step_clock.py) and reports the mean per
simulated 4 ms step; the CPU each used comes from the kernel (/proc). "wait" is time spent
blocked or spinning for the other side (and "pacing" asleep for the wall clock), so a
process's stages sum to its wall time, not its CPU; "busy" leaves both out. The last line
reads `chain real-time factor: N` (simulated seconds per wall second of flight, start-up
excluded).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from analysis import bench

from .chain import Chain, ChainOptions
from .offline import SIGNALS
from .scenario import load_scenario

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


@dataclass(frozen=True)
class ChainBench:
    sim_time_s: float
    flight_wall_s: float
    startup_wall_s: float
    steps: int
    stages_us: dict  # process -> {stage: us per simulated step}
    cpu_s: dict  # process -> CPU seconds during the flight

    @property
    def real_time_factor(self) -> float:
        return self.sim_time_s / self.flight_wall_s if self.flight_wall_s else 0.0


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a live process (Linux /proc; 0 where there is none)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def run_chain_bench(scenario_path: Path, speed: str = "max") -> ChainBench:
    scenario = load_scenario(scenario_path, SIGNALS)
    with tempfile.TemporaryDirectory() as tmp:
        begin = time.perf_counter()
        chain = Chain(scenario, Path(tmp), ChainOptions(speed=speed))
        try:
            chain.start()
            started = time.perf_counter()
            pids = {"SITL": chain.sitl.popen.pid, "flight controller": chain.fc.popen.pid}
            cpu0 = {name: _cpu_s(pid) for name, pid in pids.items()}
            station_cpu0 = time.process_time()
            chain.station.clock.seconds.clear()
            chain.fly()
            flight_wall = time.perf_counter() - started
            cpu = {name: _cpu_s(pid) - cpu0[name] for name, pid in pids.items()}
            cpu["station"] = time.process_time() - station_cpu0
        finally:
            result = chain.stop()
        if result.failure:
            raise SystemExit(f"autogyro bench: the chain run failed: {result.failure}")
        steps = int(result.sitl_stats.get("steps", 0))
        stages = {"SITL": result.sitl_stats.get("us_per_step", {}),
                  "flight controller": result.fc_stats.get("us_per_step", {}),
                  "station": chain.station.clock.us_per_step(steps)}
    return ChainBench(result.sim_time_s, flight_wall, started - begin, steps, stages, cpu)


def report_lines(bench: ChainBench) -> list[str]:
    lines = [f"chain: {bench.sim_time_s:.0f} s simulated ({bench.steps} steps of 4 ms) in "
             f"{bench.flight_wall_s:.1f} s of flight, after {bench.startup_wall_s:.1f} s of "
             f"start-up (trim, compile or cache load)"]
    for process, stages in bench.stages_us.items():
        busy = sum(us for stage, us in stages.items() if stage not in ("wait", "pacing"))
        parts = ", ".join(f"{stage} {us:.1f}" for stage, us in stages.items())
        cpu = bench.cpu_s.get(process, 0.0)
        lines.append(f"  {process}, us per step: {parts}; busy {busy:.1f}; CPU "
                     f"{cpu:.1f} s = {100 * cpu / bench.flight_wall_s:.0f} % of a core")
    total = sum(bench.cpu_s.values())
    lines.append(f"  all processes: {total:.1f} CPU s, "
                 f"{100 * total / bench.flight_wall_s:.0f} % of a core")
    lines.append(f"chain real-time factor: {bench.real_time_factor:.1f}")
    return lines


def main(args: argparse.Namespace) -> int:
    """`autogyro bench`: the chain with --chain, else the model's figures (analysis/bench.py)."""
    if not args.chain:
        return bench.main(args)
    print("\n".join(report_lines(run_chain_bench(Path(args.chain), args.speed))))
    return 0
