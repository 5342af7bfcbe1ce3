"""An MCAP writer's chunk indexes kept on disk instead of in memory.

mcap's Writer keeps one ChunkIndex (a dataclass with a dict of every channel's message-index
offset) per chunk until `finish()` writes them into the summary. The log finishes a chunk every
simulated second for crash safety, so over a long run those objects grew the runner by about
8 MB per simulated hour. The spool stands in for the writer's list: each index is serialized
as the very record the summary will hold, into an unlinked temporary file beside the log, and
streamed back when the writer writes its summary. The file is the same byte for byte.
"""

from __future__ import annotations

import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path

from mcap.data_stream import RecordBuilder
from mcap.records import ChunkIndex
from mcap.writer import Writer

_HEADER = struct.Struct("<BQ")  # an MCAP record: opcode, length of the content
_WRITERS_LIST = "_Writer__chunk_indices"  # the attribute mcap.Writer appends each index to


class _Record:
    """A serialized record that writes itself as it was (what Writer.finish asks of an index)."""

    def __init__(self, raw: bytes):
        self.raw = raw

    def write(self, stream: RecordBuilder) -> None:
        stream.write(self.raw)


class ChunkIndexSpool:
    """Appended to like a list of ChunkIndex, iterated as their serialized records."""

    def __init__(self, folder: Path):
        self._file = tempfile.TemporaryFile(dir=folder, prefix=".chunk-indexes-")
        self._count = 0

    def append(self, index: ChunkIndex) -> None:
        builder = RecordBuilder()
        index.write(builder)
        self._file.write(builder.end())
        self._count += 1

    def __len__(self) -> int:
        return self._count

    def __iter__(self) -> Iterator[_Record]:
        self._file.flush()
        self._file.seek(0)
        for _ in range(self._count):
            header = self._file.read(_HEADER.size)
            _, length = _HEADER.unpack(header)
            yield _Record(header + self._file.read(length))
        self._file.seek(0, 2)

    def close(self) -> None:
        self._file.close()


def spool_chunk_indexes(writer: Writer, folder: Path) -> ChunkIndexSpool:
    """Puts a spool in place of a fresh writer's list of chunk indexes (before its first
    chunk); raises if this version of mcap keeps them elsewhere."""
    if getattr(writer, _WRITERS_LIST, None) != []:
        raise RuntimeError(f"mcap {type(writer).__module__}.Writer has no empty {_WRITERS_LIST}:"
                           " gcs_tools/mcap_index_spool.py needs updating for this mcap")
    spool = ChunkIndexSpool(folder)
    setattr(writer, _WRITERS_LIST, spool)
    return spool
