"""Many chain runs at once: every scenario with every seed, on local workers or a Dask cluster.

A run is one `autogyro run` process (`python -m gcs_tools.cli run`) in a directory of its own,
DIR/<scenario>/seed-<N>/, with its own free ports, so runs never collide and each leaves what
`autogyro run` leaves (log, .tlog, figures, summary.json, and run.log: what it printed). The
seed (sensor noise and turbulence) is written into the run's scenario.toml, so that file flies
the same run again. Both engines run the same task function and return the rows in task order
(the pattern of analysis/equilibria_sweep.py); a task's row says the outcome, every check's
value and the wall time, read back from the run's summary.json.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

from .scenario import Scenario, with_seed

Progress = Callable[[int, int, dict], None]  # (done, total, the finished row)


@dataclass(frozen=True)
class BatchTask:
    """One run: what a worker needs, and nothing it would have to find on its own disk."""

    scenario: str  # the scenario's name
    seed: int
    text: str  # the scenario's text, with this seed
    run_dir: str
    speed: str = "max"
    fc_command: str | None = None


def batch_tasks(scenarios: list[Scenario], seeds: list[int] | None, out: Path,
                speed: str = "max", fc_command: str | None = None) -> list[BatchTask]:
    """Every scenario with every seed (None: each scenario's own), in that order."""
    return [BatchTask(s.name, seed, with_seed(s, seed).source_text,
                      str(out / s.name / f"seed-{seed}"), speed, fc_command)
            for s in scenarios for seed in (seeds if seeds is not None else [s.seed])]


def run_task(task: BatchTask) -> dict:
    """Flies one run with `autogyro run` and returns its row."""
    run_dir = Path(task.run_dir)
    shutil.rmtree(run_dir, ignore_errors=True)  # an earlier batch's run: no stale summary
    run_dir.mkdir(parents=True)
    scenario_file = run_dir / "scenario.toml"
    scenario_file.write_text(task.text)
    command = [sys.executable, "-m", "gcs_tools.cli", "run", str(scenario_file), "--out",
               str(run_dir), "--quiet", "--speed", task.speed]
    if task.fc_command:
        command += ["--fc-command", task.fc_command]
    start = time.perf_counter()
    with open(run_dir / "run.log", "wb") as output:
        code = subprocess.run(command, stdin=subprocess.DEVNULL, stdout=output,
                              stderr=subprocess.STDOUT).returncode
    return _row(task, run_dir, code, time.perf_counter() - start)


def _row(task: BatchTask, run_dir: Path, code: int, wall_s: float) -> dict:
    row = {"scenario": task.scenario, "seed": task.seed, "wall_time_s": wall_s,
           "run_dir": str(run_dir), "exit_code": code}
    summary_file = run_dir / "summary.json"
    if not summary_file.exists():
        tail = "\n".join((run_dir / "run.log").read_text(errors="replace").splitlines()[-5:])
        return {**row, "outcome": f"crashed: autogyro run exited with code {code}: {tail}",
                "passed": False, "checks": []}
    summary = json.loads(summary_file.read_text())
    return {**row, "outcome": summary["outcome"], "passed": bool(summary["passed"]),
            "checks": summary["checks"]}


def run_local(tasks: list[BatchTask], workers: int = 2,
              progress: Progress | None = None) -> list[dict]:
    """The runs on `workers` at a time (threads here: each waits on its own process)."""
    rows: dict[int, dict] = {}
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futures = {pool.submit(run_task, task): k for k, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), 1):
            rows[futures[future]] = future.result()
            if progress:
                progress(done, len(tasks), rows[futures[future]])
    return [rows[k] for k in range(len(tasks))]


def run_dask(tasks: list[BatchTask], address: str, progress: Progress | None = None,
             timeout_s: float = 30.0) -> list[dict]:
    """The runs on the Dask cluster whose scheduler listens at `address` (as many at once as
    it has worker threads). Run directories are written by the workers: give them an --out
    they share with this machine, or collect the directories from them afterwards."""
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise RuntimeError("--dask needs the 'cluster' extra: pip install "
                           "'autogyro-sitl[cluster]'") from None
    rows: dict[int, dict] = {}
    with Client(address, timeout=timeout_s) as client:
        futures = client.map(run_task, tasks, pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        for done, future in enumerate(dask_completed(futures), 1):
            rows[index[future.key]] = future.result()
            if progress:
                progress(done, len(tasks), rows[index[future.key]])
    return [rows[k] for k in range(len(tasks))]
