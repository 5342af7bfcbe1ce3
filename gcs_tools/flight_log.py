"""The run's MCAP log: one clock (simulation time, ns), crash-safe writing, recovery, a summary.

Channels (docs/interfaces.md, MCAP logs):
    /mavlink/raw/<link>/<rx|tx>   raw MAVLink 2 frames as sent or received (encoding `mavlink`)
    /mavlink/<link>/<rx|tx>/<TYPE>   each decoded message as JSON
    /truth, /estimate, /controller, /reference, /events   flat JSON records (NaN -> null)
    /scene/transforms, /scene/vehicle   foxglove.FrameTransforms and foxglove.SceneUpdate
Crash safety: the log is written to NAME.mcap.part, flushed (a finished, compressed chunk) at
least every wall second and every simulated second, and renamed to NAME.mcap when closed. A
runner killed mid-run leaves the .part file: `autogyro log recover` rewrites its complete
chunks as a valid file.
Rollover (split_bytes, split_s): at a flush once the file has grown past split_bytes or spans
split_s of simulated time, it is finished and the log goes on in a new file. A log that split
is NAME.001.mcap, NAME.002.mcap, ... (one that never did stays NAME.mcap); each part is a
complete MCAP file with the run's metadata and schemas, its channels registered afresh, and
the sequence numbers go on counting across parts, so nothing is lost at a split.
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import orjson
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC, CompressionType, Writer

from . import run_folder
from .mcap_index_spool import spool_chunk_indexes

PROFILE = "autogyro-sitl"
FLUSH_WALL_S = 1.0
FLUSH_SIM_NS = 1_000_000_000


def json_bytes(record: dict) -> bytes:
    """Compact JSON with every non-finite float as null (JavaScript readers reject NaN).

    orjson writes non-finite floats as null itself, at a tenth of the standard library's cost
    (the station encodes every decoded frame), and NumPy's float32 in the shortest form that
    reads back to the same float32; what it cannot take (bytes) goes the slow way."""
    try:
        return orjson.dumps(record, option=orjson.OPT_SERIALIZE_NUMPY)
    except TypeError:
        return json.dumps(json_safe(record), separators=(",", ":")).encode()


@functools.cache
def _float32_fields(message_class) -> tuple[str, ...]:
    return tuple(name for name, kind in zip(message_class.fieldnames, message_class.fieldtypes)
                 if kind == "float")


def wire_record(msg) -> dict:
    """A decoded MAVLink message's fields for its JSON channel, as the wire carried them: its
    float fields as float32, which json_bytes writes in their shortest exact form (up to 9
    significant digits; 7 would change two values in three), the rest as pymavlink decodes."""
    record = msg.to_dict()
    record.pop("mavpackettype", None)
    for name in _float32_fields(type(msg)):
        value = record[name]
        record[name] = (np.array(value, dtype=np.float32) if isinstance(value, list)
                        else np.float32(value))
    return record


def json_safe(value):
    """NaN and infinities become None (JSON readers reject them); bytes become lists, NumPy's
    float32 scalars and arrays their shortest decimal forms (as orjson writes them)."""
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist() if value.dtype != np.float32 else list(value))
    if isinstance(value, np.float32):
        value = float(str(value)) if math.isfinite(value) else math.nan
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    return value


class FlightLog:
    """Writes one run's log; `close()` finishes it (also after an exception in the run)."""

    def __init__(self, path: str | Path, metadata: dict[str, dict[str, str]], *,
                 schemas: dict[str, tuple[str, bytes]] | None = None,
                 split_bytes: int | None = None, split_s: float | None = None):
        self.path = Path(path)
        self._metadata = {name: {k: str(v) for k, v in data.items()}
                          for name, data in metadata.items()}
        self._schema_specs = dict(schemas or {})
        self.split_bytes, self.split_s = split_bytes, split_s
        self.files: list[Path] = []  # the parts finished so far (all of them once closed)
        self.counts: dict[str, int] = {}
        self._last_ns = 0
        self._flushed_ns = 0
        self._flushed_wall = time.monotonic()
        self.closed = False
        self._open(self.path.with_name(self.path.name + ".part"), start_ns=0)

    def _open(self, part: Path, start_ns: int) -> None:
        self.part = part
        self._file = open(part, "wb")
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._index_spool = spool_chunk_indexes(self._writer, part.parent)  # flat memory
        self._writer.start(profile=PROFILE, library="autogyro-sitl flight_log")
        for name, data in self._metadata.items():
            self._writer.add_metadata(name, data)
        if self.files:
            self._writer.add_metadata("part", {"index": str(len(self.files) + 1),
                                               "previous": self.files[-1].name})
        self._schemas = {name: self._writer.register_schema(name, encoding, data)
                         for name, (encoding, data) in self._schema_specs.items()}
        self._channels: dict[str, int] = {}
        self._file_start_ns = start_ns

    def _part_name(self, index: int) -> Path:
        stem = self.path.name.removesuffix(".mcap")
        return self.path.with_name(f"{stem}.{index:03d}.mcap")

    def _channel(self, topic: str, encoding: str, schema: str | None) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            schema_id = self._schemas[schema] if schema else 0
            channel = self._writer.register_channel(topic, encoding, schema_id)
            self._channels[topic] = channel
            self.counts.setdefault(topic, 0)  # sequence numbers go on across parts
        return channel

    def write(self, topic: str, t_ns: int, data: bytes, *, encoding: str = "json",
              schema: str | None = None) -> None:
        """One message at simulation time t_ns (held non-decreasing: one clock)."""
        t_ns = max(int(t_ns), self._last_ns)
        self._last_ns = t_ns
        channel = self._channel(topic, encoding, schema)
        self._writer.add_message(channel, log_time=t_ns, data=data, publish_time=t_ns,
                                 sequence=self.counts[topic])
        self.counts[topic] += 1
        self._maybe_flush()

    def record(self, topic: str, t_ns: int, record: dict, schema: str | None = None) -> None:
        self.write(topic, t_ns, json_bytes(record), schema=schema)

    def _maybe_flush(self) -> None:
        now = time.monotonic()
        if now - self._flushed_wall >= FLUSH_WALL_S or \
                self._last_ns - self._flushed_ns >= FLUSH_SIM_NS:
            self.flush()

    def flush(self) -> None:
        self._writer.flush()
        self._flushed_wall, self._flushed_ns = time.monotonic(), self._last_ns
        if self._due_to_split():
            self._roll_over()

    def _due_to_split(self) -> bool:
        return bool((self.split_bytes and self._file.tell() >= self.split_bytes) or
                    (self.split_s and self._last_ns - self._file_start_ns >= self.split_s * 1e9))

    def _roll_over(self) -> None:
        """Finishes this part as NAME.00k.mcap and goes on in the next (a NAME.mcap an earlier
        run left in the folder goes: this run's log is its parts)."""
        if not self.files:
            self.path.unlink(missing_ok=True)
        self._finish_part(self._part_name(len(self.files) + 1))
        following = self._part_name(len(self.files) + 1)
        self._open(following.with_name(following.name + ".part"), start_ns=self._last_ns)

    def _finish_part(self, name: Path) -> None:
        self._writer.finish()
        self._index_spool.close()
        self._file.close()
        os.replace(self.part, name)
        self.files.append(name)

    def close(self) -> Path:
        """Finishes the file (summary, index) and renames NAME.mcap.part to NAME.mcap (the last
        part NAME.00k.mcap.part to NAME.00k.mcap if the log split); returns the first file."""
        if not self.closed:
            self.closed = True
            self._finish_part(self._part_name(len(self.files) + 1) if self.files else self.path)
        return self.files[0]


@dataclass
class LogInfo:
    """What `autogyro log info` prints."""

    channels: dict[str, dict] = field(default_factory=dict)  # topic -> encoding, schema, count
    start_ns: int = 0
    end_ns: int = 0
    metadata: dict[str, dict] = field(default_factory=dict)
    messages: int = 0

    @property
    def duration_s(self) -> float:
        return (self.end_ns - self.start_ns) * 1e-9


class LogError(ValueError):
    """A log file cannot be read; the message says what to do."""


def check_log_file(path: str | Path) -> Path:
    """path, if it is a file that starts as an MCAP file does; else LogError saying why."""
    path = Path(path)
    if path.is_dir():
        logs = sorted(p.name for p in path.glob("*.mcap"))
        hint = f" (in it: {', '.join(logs[:3])})" if logs else " (a run's log is DIR/NAME.mcap)"
        raise LogError(f"{path} is a directory, not a log file{hint}")
    try:
        with open(path, "rb") as f:
            magic = f.read(len(MCAP0_MAGIC))
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except OSError as err:
        raise LogError(f"{path}: cannot read it ({err.strerror})") from None
    if magic != MCAP0_MAGIC:
        raise LogError(f"{path} is not an MCAP file (an MCAP log starts with the bytes "
                       f"\\x89MCAP0)")
    return path


def log_info(path: str | Path) -> LogInfo:
    path = check_log_file(path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except Exception as err:  # noqa: BLE001 - any damage reads as "not finished"
            raise LogError(f"{path}: not a complete MCAP file ({err}); "
                           f"try `autogyro log recover {path}`") from None
        if summary is None or summary.statistics is None:
            raise LogError(f"{path}: the file has no summary (was it cut short?); "
                           f"try `autogyro log recover {path}`")
        info = LogInfo(start_ns=summary.statistics.message_start_time,
                       end_ns=summary.statistics.message_end_time,
                       messages=summary.statistics.message_count)
        counts = summary.statistics.channel_message_counts
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            info.channels[channel.topic] = {"encoding": channel.message_encoding,
                                            "schema": schema.name if schema else "",
                                            "count": counts.get(cid, 0)}
        for meta in reader.iter_metadata():
            info.metadata[meta.name] = dict(meta.metadata)
    return info


def log_files(where) -> list[Path]:
    """The log files meant by a file, a run folder (its NAME.mcap, or the parts NAME.001.mcap
    ... of a log that split, in order) or a list of files; LogError if there are none."""
    if isinstance(where, (list, tuple)):
        return [check_log_file(p) for p in where]
    where = Path(where)
    if not where.is_dir():
        return [check_log_file(where)]
    files = sorted(p for p in where.glob("*.mcap") if not p.name.endswith(".recovered.mcap"))
    if not files:
        raise LogError(unfinished_log(where) or (
            f"{where}: no .mcap log in this folder (a run's log is DIR/NAME.mcap, or "
            f"DIR/NAME.001.mcap ... if it rolled over)"))
    return [check_log_file(p) for p in files]


def unfinished_log(folder: Path) -> str | None:
    """One line on a folder's unfinished log (NAME.mcap.part, or the part a rolled-over log is
    writing), None if it has none: a run still writing it (the folder's lock is held) or a run
    that did not finish."""
    parts = list(folder.glob("*.mcap.part"))
    if not parts:
        return None
    part = max(parts, key=lambda p: p.stat().st_mtime)  # the newest: one a run is writing, not
    # an older one kept aside (NAME.<when>.mcap.part sorts after NAME.002.mcap.part)
    salvage = f"`autogyro log recover {part}`"
    pid = run_folder.holder(folder)
    if pid is not None:
        return (f"{folder}: {part.name} is still being written by a run in progress (process "
                f"{pid}); {salvage} copies out what it holds so far")
    return (f"{folder}: {part.name} is an unfinished log from a run that did not finish; "
            f"{salvage} salvages its whole chunks")


def iter_records(where, topics) -> Iterator[tuple[str, dict]]:
    """(topic, record) of the JSON messages of the given topics, one at a time in the order
    they were written (FlightLog writes in time order), from a log or a split log's parts (see
    log_files). Read straight through: a seeking reader would first load the index of every
    chunk, which grows with the log."""
    for path in log_files(where):
        with open(path, "rb") as f:
            reader = NonSeekingReader(f)
            read = 0
            try:  # the caller's own errors stay in the caller: they are not raised here
                for _, channel, message in reader.iter_messages(topics=list(topics),
                                                                log_time_order=False):
                    record = orjson.loads(message.data)
                    read += 1
                    yield channel.topic, record
            except Exception as err:  # noqa: BLE001 - damage of any kind, said as such
                raise LogError(f"{path}: damaged after {read} messages of "
                               f"{', '.join(sorted(topics))} ({type(err).__name__}: "
                               f"{err or 'cut short'}); `autogyro log recover {path}` "
                               f"salvages its whole chunks") from None


def read_records(where, topics: set[str]) -> dict[str, list[dict]]:
    """The JSON messages of the given topics, in log order, all at once (iter_records streams
    them)."""
    out: dict[str, list[dict]] = {t: [] for t in topics}
    for topic, record in iter_records(where, topics):
        out[topic].append(record)
    return out


@dataclass(frozen=True)
class Recovery:
    path: Path
    messages: int
    last_ns: int
    clean_end: bool  # False: the input stopped mid-record (the usual case after a crash)


def recover(source: str | Path, target: str | Path | None = None) -> Recovery:
    """Copies every complete record of a damaged or unfinished log into a valid MCAP file."""
    source = check_log_file(source)
    if target is None:
        name = source.name.removesuffix(".part").removesuffix(".mcap")
        target = source.with_name(name + ".recovered.mcap")
    target = Path(target)
    schemas: dict[int, int] = {0: 0}
    channels: dict[int, int] = {}
    count, last_ns, clean = 0, 0, True
    with open(source, "rb") as f, open(target, "wb") as out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(profile=PROFILE, library="autogyro-sitl recover")
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Schema):
                    schemas[record.id] = writer.register_schema(record.name, record.encoding,
                                                                record.data)
                elif isinstance(record, Channel) and record.id not in channels:
                    channels[record.id] = writer.register_channel(
                        record.topic, record.message_encoding, schemas.get(record.schema_id, 0),
                        dict(record.metadata))
                elif isinstance(record, Message) and record.channel_id in channels:
                    writer.add_message(channels[record.channel_id], record.log_time,
                                       record.data, record.publish_time, record.sequence)
                    count += 1
                    last_ns = max(last_ns, record.log_time)
                elif isinstance(record, Metadata):
                    writer.add_metadata(record.name, dict(record.metadata))
        except Exception:  # noqa: BLE001 - a truncated or corrupt tail ends the salvage
            clean = False
        writer.finish()
    return Recovery(target, count, last_ns, clean)
