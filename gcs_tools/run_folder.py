"""Output folders that two runs cannot share.

A run (and `autogyro plot`) holds an exclusive lock on its folder while it writes there: an
flock on DIR/.autogyro.lock, which the system releases when the process ends however it ends,
so a crashed run never leaves the folder locked. A second run into the same folder is refused
at once with one line naming the holder's process id; it writes nothing there. The default
folder stays runs/<scenario name> (stable names for scripts and habits; a later run replaces
an earlier one's files, never a running one's).

An unfinished log (NAME.mcap.part) left by a run that was killed outright is moved aside to
NAME.<when>.mcap.part before the next run writes, so `autogyro log recover` can still salvage it.
"""

from __future__ import annotations

import fcntl
import os
import time
from pathlib import Path

from .errors import UsageError

LOCK_NAME = ".autogyro.lock"


class FolderError(UsageError):
    """The output folder cannot be used; one line says why."""


def _create(out: Path, option: str) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise FolderError(f"{option} {out}: exists and is not a directory") from None
    except NotADirectoryError:
        raise FolderError(f"{option} {out}: cannot be created (a part of the path is a "
                          f"file)") from None
    except OSError as err:
        raise FolderError(f"{option} {out}: cannot be created ({err.strerror})") from None


def claim(out: Path, option: str = "--out"):
    """Creates `out` if needed and locks it for this process; returns the lock (keep it
    referenced while writing; it is released when closed or when the process ends)."""
    _create(out, option)
    try:
        lock = open(out / LOCK_NAME, "a+")
    except OSError as err:
        raise FolderError(f"{option} {out}: cannot write there ({err.strerror})") from None
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        pid = _recorded_pid(lock)
        lock.close()
        raise FolderError(f"{out} is in use by another run (process {pid}); wait for it "
                          f"to finish or give another {option}") from None
    lock.seek(0)
    lock.truncate()
    lock.write(f"{os.getpid()}\n")
    lock.flush()
    return lock


def _recorded_pid(lock) -> str:
    """The process id the holder wrote into the lock file."""
    lock.seek(0)
    return lock.read().strip() or "unknown"


def holder(out: Path) -> str | None:
    """The process id of the run writing in `out` now, or None when no run holds it. An flock
    can only be tested by taking it: a shared one is held for an instant, and a run claiming
    the folder in that instant is refused (once; it may simply be started again)."""
    try:
        lock = open(out / LOCK_NAME)
    except OSError:
        return None
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _recorded_pid(lock)
        fcntl.flock(lock, fcntl.LOCK_UN)
        return None


def keep_unfinished_log(out: Path, name: str) -> Path | None:
    """Moves an earlier run's unfinished log (NAME.mcap.part, or the part NAME.00k.mcap.part a
    rolled-over log was writing) aside; returns where it went (None: none). The finished parts
    of an earlier rolled-over log (NAME.00k.mcap) are removed: this run's log replaces that
    run's, as its NAME.mcap would be."""
    for old in out.glob(f"{name}.[0-9][0-9][0-9].mcap"):
        old.unlink()
    parts = sorted(out.glob(f"{name}.mcap.part")) + sorted(
        out.glob(f"{name}.[0-9][0-9][0-9].mcap.part"))
    if not parts:
        return None
    part = parts[0]
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(part.stat().st_mtime))
    kept = out / f"{name}.{stamp}.mcap.part"
    part.rename(kept)
    return kept
