"""The chunk-index spool of the run log (gcs_tools/mcap_index_spool.py): a writer with it
writes the same file, byte for byte, as mcap's own; readers find every chunk; and its memory
stays flat however many chunks the file has, where mcap's own writer's grows."""

from __future__ import annotations

import io
import tracemalloc

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from gcs_tools.mcap_index_spool import spool_chunk_indexes

CHANNELS = 12  # about as many as a run log's busiest second


def write_log(stream, chunks: int, folder=None, between=None) -> Writer:
    """`chunks` chunks, each one message on every channel; `between(k)` after chunk k."""
    writer = Writer(stream, compression=CompressionType.ZSTD)
    if folder is not None:
        spool_chunk_indexes(writer, folder)
    writer.start(profile="test", library="test")
    schema = writer.register_schema("s", "jsonschema", b"{}")
    channels = [writer.register_channel(f"/c{i}", "json", schema) for i in range(CHANNELS)]
    for k in range(chunks):
        for i, channel in enumerate(channels):
            t_ns = k * 1_000_000_000 + i
            writer.add_message(channel, log_time=t_ns, publish_time=t_ns, sequence=k,
                               data=b'{"k": %d}' % k)
        writer.flush()
        if between is not None:
            between(k)
    writer.finish()
    return writer


def test_the_file_is_the_same_byte_for_byte(tmp_path):
    plain, spooled = io.BytesIO(), io.BytesIO()
    write_log(plain, 300)
    write_log(spooled, 300, folder=tmp_path)
    assert spooled.getvalue() == plain.getvalue()


def test_a_seeking_reader_finds_every_chunk_and_message(tmp_path):
    stream = io.BytesIO()
    write_log(stream, 200, folder=tmp_path)
    stream.seek(0)
    reader = make_reader(stream)
    summary = reader.get_summary()
    assert len(summary.chunk_indexes) == 200
    assert all(len(index.message_index_offsets) == CHANNELS for index in summary.chunk_indexes)
    on_c5 = [m.sequence for _, ch, m in reader.iter_messages(topics=["/c5"])]
    assert on_c5 == list(range(200))


def test_nothing_is_left_in_the_folder(tmp_path):
    write_log(io.BytesIO(), 50, folder=tmp_path)
    assert list(tmp_path.iterdir()) == []  # the spool's file is unlinked from the start


def traced_growth_kb(chunks: int, path, folder) -> float:
    """Python memory held after the last chunk less that after the first tenth of them (the
    log going to a file at path, not to memory)."""
    marks = {}

    def mark(k):
        if k in (chunks // 10, chunks - 1):
            marks[k] = tracemalloc.get_traced_memory()[0]

    tracemalloc.start()
    try:
        with open(path, "wb") as stream:
            write_log(stream, chunks, folder=folder, between=mark)
    finally:
        tracemalloc.stop()
    return (marks[chunks - 1] - marks[chunks // 10]) / 1024


def test_memory_is_flat_in_the_number_of_chunks(tmp_path):
    (tmp_path / "spool").mkdir()
    plain_kb = traced_growth_kb(3000, tmp_path / "plain.mcap", None)
    spooled_kb = traced_growth_kb(3000, tmp_path / "spooled.mcap", tmp_path / "spool")
    assert plain_kb > 1000  # mcap's own list: ~0.5 kB per chunk of a dozen channels
    assert spooled_kb < 0.02 * plain_kb, (spooled_kb, plain_kb)


def test_a_writer_that_keeps_its_indexes_elsewhere_is_refused(tmp_path):
    writer = Writer(io.BytesIO())
    writer.start()
    writer.add_message(writer.register_channel("/c", "json", 0), log_time=0, data=b"{}",
                       publish_time=0)
    writer.flush()  # its list is no longer empty: too late to swap
    with pytest.raises(RuntimeError, match="mcap_index_spool.py needs updating"):
        spool_chunk_indexes(writer, tmp_path)
