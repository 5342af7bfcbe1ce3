"""`autogyro params [FILE]`: show every parameter, or validate a file and show the result."""

from __future__ import annotations

import argparse
from dataclasses import fields

from .model.params import SECTIONS, VehicleParams, describe_params, load_params


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", help="a TOML parameter file to validate "
                                                "(default: show the built-in defaults)")


def format_table(params: VehicleParams) -> str:
    rows = ["section      parameter                         value        unit      range"
            "                source"]
    meta = {(r["section"], r["name"]): r for r in describe_params()}
    for section in SECTIONS:
        part = getattr(params, section)
        for f in fields(part):
            m = meta[(section, f.name)]
            value = getattr(part, f.name)
            if "choices" in m:
                rng, text = "|".join(m["choices"]), f"{value:<12}"
            else:
                rng, text = f"[{m['min']:g}, {m['max']:g}]", f"{value:<12g}"
            rows.append(f"{section:<12} {f.name:<33} {text} "
                        f"{m['unit']:<9} {rng:<20} {m['source']}")
    return "\n".join(rows)


def main(args: argparse.Namespace) -> int:
    params = load_params(args.file) if args.file else VehicleParams()
    print(format_table(params))
    if args.file:
        print(f"{args.file}: valid")
    return 0
