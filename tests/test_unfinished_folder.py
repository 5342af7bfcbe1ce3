"""A run folder without a finished log says why in one line: a run still writing it (the
folder's lock is held: its process id, and that `autogyro log recover` copies out what the log
holds so far), or a run that did not finish (its NAME.mcap.part is left to salvage)."""

from __future__ import annotations

import os

import pytest

from gcs_tools.cli import main
from gcs_tools.flight_log import FlightLog, LogError, log_files, recover
from gcs_tools.run_folder import claim, holder

STEP_NS = 100_000_000


def _log_being_written(folder, seconds: int) -> FlightLog:
    log = FlightLog(folder / "run.mcap", {"run": {"seed": "1"}})
    for k in range(seconds * 10):
        log.record("/truth", k * STEP_NS, {"t_s": k * STEP_NS / 1e9})
    log.flush()
    return log


def _why_no_log(folder) -> str:
    with pytest.raises(LogError) as caught:
        log_files(folder)
    return str(caught.value)


def test_a_run_in_progress_is_named_and_its_log_so_far_can_be_copied_out(tmp_path):
    lock = claim(tmp_path)  # as `autogyro run` holds its folder
    log = _log_being_written(tmp_path, seconds=5)
    assert holder(tmp_path) == str(os.getpid())
    why = _why_no_log(tmp_path)
    part = tmp_path / "run.mcap.part"
    assert f"run.mcap.part is still being written by a run in progress (process {os.getpid()})" \
        in why
    assert f"autogyro log recover {part}" in why and "so far" in why
    copied = recover(part, tmp_path / "so_far.mcap")  # the advice works while it writes
    assert copied.messages >= 40
    log.close()
    lock.close()


def test_a_run_that_did_not_finish_leaves_a_part_to_salvage(tmp_path):
    lock = claim(tmp_path)
    _log_being_written(tmp_path, seconds=2)  # never closed: a run killed outright
    lock.close()
    assert holder(tmp_path) is None
    why = _why_no_log(tmp_path)
    assert "run.mcap.part is an unfinished log from a run that did not finish" in why
    assert f"autogyro log recover {tmp_path / 'run.mcap.part'}" in why
    assert "in progress" not in why


def test_a_folder_with_no_log_at_all_says_where_a_log_would_be(tmp_path):
    assert holder(tmp_path) is None  # no lock file: no run
    assert "no .mcap log in this folder" in _why_no_log(tmp_path)


def test_log_info_of_a_rolled_over_run_in_progress_names_the_part_being_written(tmp_path,
                                                                                capsys):
    lock = claim(tmp_path)
    log = FlightLog(tmp_path / "run.mcap", {"run": {"seed": "1"}}, split_s=2.0)
    for k in range(25):  # 2.5 s: the first part finished, the second being written
        log.record("/truth", k * STEP_NS, {"t_s": k * STEP_NS / 1e9})
        log.flush()
    assert main(["log", "info", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "run.001.mcap:" in out
    assert "run.002.mcap.part is still being written by a run in progress" in out
    log.close()
    lock.close()


def test_the_part_being_written_is_named_not_an_older_one_kept_aside(tmp_path, capsys):
    kept = tmp_path / "run.20200101-000000.mcap.part"  # a killed run's, moved aside
    kept.write_bytes(b"")
    os.utime(kept, (1e9, 1e9))
    lock = claim(tmp_path)
    log = FlightLog(tmp_path / "run.mcap", {"run": {"seed": "1"}}, split_s=2.0)
    for k in range(25):  # run.001.mcap finished, run.002.mcap.part being written
        log.record("/truth", k * STEP_NS, {"t_s": k * STEP_NS / 1e9})
        log.flush()
    assert main(["log", "info", str(tmp_path)]) == 0
    assert "run.002.mcap.part is still being written" in capsys.readouterr().out
    log.close()
    lock.close()
