"""Trims kept on disk: a vehicle's trim at one pitch and step is computed once per machine.

A trim spins the four rotors up to periodic autorotation and balances the brakes: 6-7 s of
CPU here, longer than most short runs' flight. The result is a pure function of its inputs,
so the processes that trim (the SITL, the offline runner) keep it in a file named by a hash
of everything it depends on: the parameters (their repr, exact to the bit), the pitch, the
step, the brake limits, the source of `sitl/model/`, the package's version, the versions of
Python, NumPy and Numba and the CPU (its name and features, as Numba's own cache keys its
machine code). A change to any of them is a new file, never a stale result. Floats are stored as
JSON (the shortest repr, which reads back to the same bits), so a trim read back is the one
computed, bit for bit, and so is every trajectory flown from it.

Where: `$AUTOGYRO_CACHE_DIR/trims/`, else `$XDG_CACHE_HOME/autogyro-sitl/trims/`, else
`~/.cache/autogyro-sitl/trims/`. `AUTOGYRO_TRIM_CACHE=0` turns it off. A file that cannot be
read is computed again and replaced; a folder that cannot be written costs only the time.
Failed trims are not kept (each says why when it fails). A trim is about 1.5 kB; deleting the
folder clears the cache."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import platform
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path

import llvmlite.binding as llvm
import numba
import numpy as np

from . import __version__
from .model import layout
from .model.params import VehicleParams
from .model.trim import Trim, trim

MODEL_SOURCE = Path(__file__).resolve().parent / "model"
FORMAT = 1  # bump when the file's layout changes
#: the length of each array field of a Trim; every other field is one number
ARRAY_LENGTHS = {"x": layout.N_X, "rotor_speed_rad_s": layout.N_ROTORS,
                 "brakes_nm": layout.N_ROTORS, "mean_force_n": 3, "mean_moment_nm": 3}


def cache_folder(environ: Mapping[str, str] = os.environ) -> Path | None:
    """Where trims are kept, or None when the cache is turned off."""
    if environ.get("AUTOGYRO_TRIM_CACHE", "1").strip().lower() in ("0", "off", "no", "false"):
        return None
    if environ.get("AUTOGYRO_CACHE_DIR"):
        return Path(environ["AUTOGYRO_CACHE_DIR"]) / "trims"
    base = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "autogyro-sitl" / "trims"


def model_fingerprint(source: Path = MODEL_SOURCE) -> str:
    """A hash of every Python file of the model (names and contents), in a fixed order."""
    digest = hashlib.sha256()
    for path in sorted(source.rglob("*.py")):
        digest.update(path.relative_to(source).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def trim_key(params: VehicleParams, beta_deg: float, dt: float,
             brake_limits_nm: tuple[float, float], fingerprint: str) -> str:
    """The file name's hash: every input of the trim, and what computes it."""
    cpu = llvm.get_host_cpu_name(), llvm.get_host_cpu_features().flatten()  # as Numba's cache
    text = repr((FORMAT, params, float(beta_deg), float(dt), tuple(map(float, brake_limits_nm)),
                 fingerprint, __version__, sys.version, np.__version__, numba.__version__,
                 platform.machine(), cpu))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def cached_trim(params: VehicleParams, beta_deg: float, *, dt: float = 0.01,
                brake_limits_nm: tuple[float, float] = (-1.0, 0.0),
                environ: Mapping[str, str] = os.environ) -> Trim:
    """trim(params, beta_deg, dt=dt, brake_limits_nm=...), read from the cache if it is there
    and written to it if not. Raises what trim raises."""
    folder = cache_folder(environ)
    if folder is None:
        return trim(params, beta_deg, dt=dt, brake_limits_nm=brake_limits_nm)
    path = folder / f"{trim_key(params, beta_deg, dt, brake_limits_nm, model_fingerprint())}.json"
    kept = read_trim(path)
    if kept is not None:
        return kept
    result = trim(params, beta_deg, dt=dt, brake_limits_nm=brake_limits_nm)
    write_trim(path, result)
    return result


def read_trim(path: Path) -> Trim | None:
    """The trim kept at path; None if there is none or it is not one write_trim wrote (a
    field missing, of the wrong kind or length, or not finite)."""
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        return Trim(**{f.name: _field(f.name, record[f.name]) for f in dataclasses.fields(Trim)})
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _field(name: str, value):
    """A field as write_trim writes it: finite numbers, ARRAY_LENGTHS[name] of them in a list
    for an array field, one for the others. Raises ValueError for anything else."""
    length = ARRAY_LENGTHS.get(name)
    numbers = value if length is not None else [value]
    if not (isinstance(numbers, list) and len(numbers) == (length or 1)
            and all(type(v) in (int, float) and math.isfinite(v) for v in numbers)):
        raise ValueError(f"{name} = {value!r} is not what write_trim writes")
    return np.array(numbers, dtype=float) if length is not None else float(value)


def write_trim(path: Path, result: Trim) -> None:
    """Keeps result at path: written whole to a temporary file, then renamed, so a reader
    (another process trimming the same vehicle) sees the old file or the new, never half."""
    record = {f.name: _plain(getattr(result, f.name)) for f in dataclasses.fields(Trim)}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".part")
    except OSError:
        return  # a cache that cannot be written costs the next run its trim, nothing else
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as out:
            json.dump(record, out)
        os.replace(temporary, path)
    except OSError:
        Path(temporary).unlink(missing_ok=True)


def _plain(value):
    if isinstance(value, np.ndarray):
        return [float(v) for v in value]
    return float(value)
