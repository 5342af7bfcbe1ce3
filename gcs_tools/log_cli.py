"""`autogyro log info|recover FILE` and `autogyro plot LOG`: a run's MCAP log after the fact.

A log that rolled over (NAME.001.mcap, NAME.002.mcap, ...) is read as one: `log info` and
`plot` take its run folder or its files."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import UsageError
from .flight_log import LogError, log_files, log_info, recover, unfinished_log
from .log_series import digest_log
from .run_folder import claim


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="log_command", metavar="ACTION")
    sub.required = True
    info = sub.add_parser("info", help="channels, message counts, duration and metadata",
                          description="Summarises a finished log: every channel with its "
                                      "encoding, schema and message count, the simulated time "
                                      "span and the metadata records; a log split in parts "
                                      "part by part, then in total.")
    info.add_argument("file", nargs="+", help="a .mcap log, its parts, or a run folder")
    info.set_defaults(log_run=_info)
    rec = sub.add_parser("recover", help="salvage a log cut short (e.g. NAME.mcap.part)",
                         description="Copies every complete record of an unfinished or damaged "
                                     "log into a valid file (default NAME.recovered.mcap "
                                     "beside it) and says how much it kept.")
    rec.add_argument("file", help="the damaged log, usually NAME.mcap.part")
    rec.add_argument("--out", metavar="FILE", help="where to write the recovered log")
    rec.set_defaults(log_run=_recover)


def log_main(args: argparse.Namespace) -> int:
    try:
        return args.log_run(args)
    except LogError as err:
        print(f"autogyro log: error: {err}", file=sys.stderr)
        return 2


def _info(args) -> int:
    files = log_files(args.file[0] if len(args.file) == 1 else args.file)
    infos = [log_info(path) for path in files]
    for path, info in zip(files, infos):
        _print_info(path, info)
    if len(files) > 1:
        total = {}
        for info in infos:
            for topic, ch in info.channels.items():
                total[topic] = total.get(topic, 0) + ch["count"]
        print(f"all {len(files)} parts: {sum(i.messages for i in infos)} messages, t = "
              f"{infos[0].start_ns * 1e-9:.3f} .. {infos[-1].end_ns * 1e-9:.3f} s simulated")
        width = max(len(t) for t in total)
        for topic, count in sorted(total.items()):
            print(f"  {topic:<{width}}  {count:>9}")
    if len(args.file) == 1 and Path(args.file[0]).is_dir():
        note = unfinished_log(Path(args.file[0]))  # a rolled-over log's part being written
        if note:
            print(note)
    return 0


def _print_info(path, info) -> None:
    print(f"{path}: {info.messages} messages, t = {info.start_ns * 1e-9:.3f} .. "
          f"{info.end_ns * 1e-9:.3f} s simulated ({info.duration_s:.3f} s)")
    width = max(len(t) for t in info.channels) if info.channels else 10
    for topic, ch in sorted(info.channels.items()):
        schema = f"  [{ch['schema']}]" if ch["schema"] else ""
        print(f"  {topic:<{width}}  {ch['count']:>9}  {ch['encoding']}{schema}")
    for name, data in info.metadata.items():
        shown = {k: (v if len(v) < 60 else v[:57] + "...") for k, v in data.items() if k != "text"}
        print(f"  metadata {name}: {shown}")


def _recover(args) -> int:
    try:
        result = recover(args.file, args.out)
    except OSError as err:  # the output cannot be written
        raise LogError(f"cannot write the recovered log: {err.strerror}: "
                       f"{err.filename}") from None
    ending = "the file ended cleanly" if result.clean_end else "a cut-off tail was dropped"
    print(f"recovered {result.messages} messages up to t = {result.last_ns * 1e-9:.3f} s "
          f"simulated ({ending}) into {result.path}")
    return 0 if result.messages else 1


def add_plot_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", nargs="+", help="a run's .mcap log, its parts, or its folder")
    parser.add_argument("--out", metavar="DIR", help="where to draw (default: beside the log)")


def plot_main(args: argparse.Namespace) -> int:
    from .run_outputs import draw_figures

    try:
        files = log_files(args.log[0] if len(args.log) == 1 else args.log)
        for path in files:
            log_info(path)  # a clear message for a missing or unfinished file
        digest = digest_log(files)  # one streaming pass, in fixed memory
        series, estimate = digest.truth, digest.estimate
        if series["t_s"].size < 2:
            raise LogError(f"{' '.join(args.log)} has no /truth samples to draw")
        out = Path(args.out) if args.out else files[0].parent
        lock = claim(out)  # not while a run writes there
    except (LogError, UsageError) as err:
        print(f"autogyro plot: error: {err}", file=sys.stderr)
        return 2
    with lock:
        name = files[0].name.removesuffix(".mcap").removesuffix(".001")
        draw_figures(series, out, f"{name}: from the log", estimate)
    drawn = "attitude_control.png, rotor_states.png" + (", estimator.png" if estimate["t_s"].size
                                                          > 1 else "")
    print(f"drew {drawn} in {out}/")
    return 0
