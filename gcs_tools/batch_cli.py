"""`autogyro batch SCENARIO... [--seeds A:B] [--workers N | --dask ADDRESS] --out DIR`: every
scenario with every seed through the chain, then DIR/batch.csv, DIR/junit.xml and
DIR/summary.md (gcs_tools/batch_report.py). Exits 1 if any run did not pass."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .batch import batch_tasks, run_dask, run_local
from .batch_report import write_csv, write_junit, write_markdown
from .offline import SIGNALS
from .run_cli import parse_speed
from .scenario import ScenarioError, load_scenario

MAX_SEEDS = 100_000


def parse_seeds(text: str) -> list[int]:
    """'1:8' (inclusive), '5', or a comma list of those ('1:4,9'), in the order given."""
    seeds: list[int] = []
    for part in text.split(","):
        try:
            low, colon, high = part.partition(":")
            first, last = int(low), int(high) if colon else int(low)
        except ValueError:
            first, last = -1, -2
        if not 0 <= first <= last or last - first >= MAX_SEEDS:
            raise argparse.ArgumentTypeError(f"--seeds {text!r}: A:B (0 <= A <= B), N, or a "
                                             f"comma list of those")
        seeds += [s for s in range(first, last + 1) if s not in seeds]
    return seeds


def _workers(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"--workers {text!r}: a whole number >= 1")
    return int(text)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenario files (TOML)")
    parser.add_argument("--seeds", type=parse_seeds, metavar="A:B",
                        help="seeds A to B inclusive (also N, or '1:4,9'); each run's sensor "
                             "noise and turbulence. Default: each scenario's own seed")
    engine = parser.add_mutually_exclusive_group()
    engine.add_argument("--workers", type=_workers, default=2, metavar="N",
                        help="runs at once on this machine (default 2; each is 3 processes)")
    engine.add_argument("--dask", metavar="ADDRESS",
                        help="run on the Dask cluster at ADDRESS, e.g. tcp://127.0.0.1:8786 "
                             "(pip install -e '.[cluster]'); the workers write the runs' "
                             "directories under --out")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="where batch.csv, junit.xml, summary.md and the runs go")
    parser.add_argument("--speed", type=parse_speed, default="max", metavar="max|N",
                        help="each run's speed: max = lockstep as fast as it goes (default)")
    parser.add_argument("--fc-command", metavar="CMD",
                        help="your flight controller instead of autogyro-fc (as in "
                             "`autogyro run --fc-command`)")
    parser.add_argument("--quiet", action="store_true", help="no line per finished run")


def main(args: argparse.Namespace) -> int:
    scenarios = {}
    for path in args.scenarios:
        scenario = load_scenario(path, SIGNALS)
        if scenario.name in scenarios:
            raise ScenarioError(f"{path}: a second scenario named {scenario.name!r} (the name "
                                f"names its runs' directories)")
        scenarios[scenario.name] = scenario
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = batch_tasks(list(scenarios.values()), args.seeds, out.resolve(), args.speed,
                        args.fc_command)
    progress = None if args.quiet else _print_progress
    start = time.perf_counter()
    rows = (run_dask(tasks, args.dask, progress) if args.dask else
            run_local(tasks, args.workers, progress))
    wall = time.perf_counter() - start
    write_csv(rows, scenarios, out / "batch.csv")
    write_junit(rows, scenarios, out / "junit.xml", wall)
    write_markdown(rows, scenarios, out / "summary.md", wall)
    passed = sum(r["passed"] for r in rows)
    print(f"{len(rows)} runs, {passed} passed, {len(rows) - passed} did not; {wall:.1f} s wall "
          f"time; {out}/batch.csv, junit.xml, summary.md")
    return 0 if passed == len(rows) else 1


def _print_progress(done: int, total: int, row: dict) -> None:
    print(f"[{done}/{total}] {row['scenario']} seed {row['seed']}: "
          f"{row['outcome'].splitlines()[0]} ({row['wall_time_s']:.0f} s)", file=sys.stderr,
          flush=True)
