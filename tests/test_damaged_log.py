"""A log damaged inside a chunk (half a message record, as an exception between a message's
fields once left): reading it is a LogError that names the file, says how far it read and
points to `autogyro log recover`, never a traceback from inside the MCAP reader; recover keeps
every whole chunk before the damage."""

from __future__ import annotations

import pytest
from mcap.data_stream import RecordBuilder

from gcs_tools.flight_log import FlightLog, LogError, read_records, recover

STEP_NS = 100_000_000  # /truth at 10 Hz: a flush (a whole chunk) every simulated second


def _log_cut_inside_a_message(path, monkeypatch, cut_at_s: float) -> None:
    log = FlightLog(path, {"run": {"seed": "1"}})
    write8 = RecordBuilder.write8

    def dying_write8(self, value):  # its channel and sequence written, its times not
        if value == round(cut_at_s * 1e9):
            raise KeyboardInterrupt
        return write8(self, value)

    monkeypatch.setattr(RecordBuilder, "write8", dying_write8)
    with pytest.raises(KeyboardInterrupt):
        for k in range(1000):
            log.record("/truth", k * STEP_NS, {"t_s": k * STEP_NS / 1e9})
    monkeypatch.setattr(RecordBuilder, "write8", write8)
    log.close()


def test_a_half_record_reads_as_a_log_error_that_says_what_to_do(tmp_path, monkeypatch):
    path = tmp_path / "run.mcap"
    _log_cut_inside_a_message(path, monkeypatch, cut_at_s=5.5)
    with pytest.raises(LogError) as caught:
        read_records(path, {"/truth"})
    message = str(caught.value)
    assert str(path) in message and "damaged after 5" in message  # the chunks of 0-5 s read
    assert f"autogyro log recover {path}" in message
    salvaged = recover(path)
    assert not salvaged.clean_end
    truth = read_records(salvaged.path, {"/truth"})["/truth"]
    assert len(truth) >= 50 and truth[-1]["t_s"] < 5.5
    assert [r["t_s"] for r in truth] == pytest.approx([k / 10 for k in range(len(truth))])
