"""`autogyro`: the one command users type. Each subcommand lives in the module that owns it."""

from __future__ import annotations

import argparse
import faulthandler
import os
import signal
import sys

from gcs_tools.errors import UsageError
from gcs_tools.flight_log import LogError
from gcs_tools.scenario import ScenarioError
from sitl import __version__
from sitl.model.model import DivergenceError
from sitl.model.params import ParameterError
from sitl.model.trim import TrimError

EXIT_READER_GONE = 141  # 128 + SIGPIPE: what a shell reports of a writer whose pipe was closed


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="autogyro",
        description="Software-in-the-loop simulator of a tethered quad-rotor autogyro "
                    "(Noboni & Das, MECC 2026): 26 generalized coordinates, BEMT aerodynamics, "
                    "elastic catenary tether.")
    parser.add_argument("--version", action="version", version=f"autogyro-sitl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    from analysis import bench
    bench_parser = sub.add_parser(
        "bench", help="time the model (or, with --chain, the whole chain): where the time goes",
        description="Times the compiled model on one core and prints its figures; the last line "
                    "reads 'model real-time factor: N at dt = X ms'. With --chain it flies a "
                    "scenario through the real SITL, flight controller and logging station "
                    "instead, prints each process's microseconds per 4 ms step by stage and "
                    "its CPU, and the last line reads 'chain real-time factor: N'.")
    bench.add_arguments(bench_parser)
    from gcs_tools import chain_bench
    bench_parser.set_defaults(run=chain_bench.main)

    from gcs_tools import run_cli
    run_parser = sub.add_parser(
        "run", help="fly a scenario and write its time series, figures and summary.json",
        description="Flies a scenario file (trim at its initial pitch reference, then its "
                    "timeline of actions). By default through the full MAVLink chain: starts "
                    "autogyro-sitl and autogyro-fc on free ports, acts as the ground station, "
                    "logs everything to DIR/NAME.mcap. Writes the paper's figures, "
                    "timeseries.npz and summary.json with every check's result into DIR. Exits "
                    "1 when a check fails, the run diverges or a process dies, 2 on a bad "
                    "scenario file.")
    run_cli.add_arguments(run_parser)
    run_parser.set_defaults(run=run_cli.main)

    from gcs_tools import batch_cli
    batch_parser = sub.add_parser(
        "batch", help="fly scenarios with many seeds at once; batch.csv, junit.xml, summary.md",
        description="Flies every SCENARIO with every seed through the chain (each run its own "
                    "`autogyro run` on its own free ports, in DIR/<scenario>/seed-<N>/), "
                    "--workers N at a time or on a Dask cluster, then writes DIR/batch.csv (one "
                    "row per run: outcome, every check's value, wall time), DIR/junit.xml (one "
                    "testsuite per scenario, a testcase per check and seed) and DIR/summary.md "
                    "(each check's mean, worst and p95 across seeds). Exits 1 if any run did "
                    "not pass, 2 on a bad scenario file.")
    batch_cli.add_arguments(batch_parser)
    batch_parser.set_defaults(run=batch_cli.main)

    from gcs_tools import log_cli
    log_parser = sub.add_parser(
        "log", help="inspect (info) or salvage (recover) a run's MCAP log",
        description="Works on the MCAP logs that `autogyro run` writes.")
    log_cli.add_log_arguments(log_parser)
    log_parser.set_defaults(run=log_cli.log_main)
    plot_parser = sub.add_parser(
        "plot", help="redraw a run's figures from its MCAP log",
        description="Reads the /truth channel of a log and draws the same figures as the run.")
    log_cli.add_plot_arguments(plot_parser)
    plot_parser.set_defaults(run=log_cli.plot_main)

    from sitl import params_cli
    params_parser = sub.add_parser(
        "params", help="list the model parameters, or validate a TOML parameter file",
        description="Prints every parameter with its value, unit, allowed range and provenance "
                    "(paper, assumed or calibrated). With FILE, validates it first.")
    params_cli.add_arguments(params_parser)
    params_parser.set_defaults(run=params_cli.main)

    from analysis import equilibrium_commands  # equilibria, calibrate, validate
    equilibrium_commands.register(sub)
    return parser


def _stacks_on_sigusr1() -> None:
    """`kill -USR1 PID` prints where a run that seems stuck is, on the process's own stderr
    (fd 2: sys.stderr may be a capture without a file descriptor, as in a test)."""
    if hasattr(signal, "SIGUSR1") and sys.__stderr__ is not None:
        try:
            faulthandler.register(signal.SIGUSR1, file=sys.__stderr__, all_threads=True)
        except (OSError, ValueError, RuntimeError):  # no usable descriptor: no dump, no harm
            pass


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    _stacks_on_sigusr1()
    try:
        return args.run(args)
    except (ParameterError, DivergenceError, ScenarioError, TrimError, UsageError,
            LogError) as err:
        print(f"autogyro {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("autogyro: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `autogyro params | head`: the reader left, nothing is wrong
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # for the exit's flush
        return EXIT_READER_GONE


if __name__ == "__main__":
    sys.exit(main())
