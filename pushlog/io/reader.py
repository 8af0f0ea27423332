"""One reader API for every log a robot lab has.

* ``.mcap``: ROS 2 (``ros2msg`` + CDR), ROS 1 (``ros1msg``), Foxglove protobuf and JSON
  channels; chunk CRCs are validated (the ``mcap`` reader drops a corrupted chunk silently
  otherwise).
* ROS 1 ``.bag`` files, compressed chunks included.
* ROS 2 bag directories with ``sqlite3`` or ``mcap`` storage.

:func:`open_log` sniffs the format from the bytes, not the name, and turns every failure of
the underlying readers into a :class:`~pushlog.errors.LogFormatError` that names the file and
the way out. :meth:`LogReader.samples` streams the decoded samples of the chosen topics in
log-time order with memory flat in the log's length.
"""

from __future__ import annotations

import io
import json
import struct
import zlib
from abc import ABC, abstractmethod
from collections import Counter
from collections.abc import Callable, Collection, Iterable, Iterator
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Self

import lz4.frame  # type: ignore[import-untyped]
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, McapRecord, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory as ProtobufDecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from pushlog.errors import ConfigError, LogFormatError, SchemaError
from pushlog.io.decode import (
    RawDecoder,
    Sample,
    fast_decoder,
    normalize_msgtype,
    samples_from_object,
)
from pushlog.io.typestores import ros1_typestore, ros2_typestore
from pushlog.limits import BAG_HEADER_BYTES, CHUNK_BYTES, load_yaml, special_kind

MCAP_MAGIC = b"\x89MCAP0\r\n"
BAG_MAGIC = b"#ROSBAG V2.0\n"
SQLITE_MAGIC = b"SQLite format 3\x00"

SALVAGE_HINT = "pass --salvage to recover its complete chunks"


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """A topic of a log: its message type, message count and encoding."""

    topic: str
    msgtype: str
    count: int
    encoding: str


@dataclass(frozen=True, slots=True)
class SalvageReport:
    """What ``--salvage`` recovered from a damaged MCAP."""

    recovered_messages: int
    lost_messages: int | None  # None when the summary (with the total) was lost too
    complete_chunks: int
    bad_chunks: int
    truncated: bool
    stopped_at_byte: int | None

    def describe(self) -> str:
        """Return one sentence for the terminal."""
        lost = "an unknown number" if self.lost_messages is None else str(self.lost_messages)
        where = (
            f"; reading stopped at byte {self.stopped_at_byte}"
            if self.stopped_at_byte is not None
            else ""
        )
        return (
            f"salvaged {self.recovered_messages} messages from {self.complete_chunks} complete "
            f"chunks; {self.bad_chunks} corrupted chunks skipped; {lost} messages lost{where}"
        )


@dataclass
class LogSummary:
    """Counts and span of a log, filled by each backend."""

    topics: dict[str, TopicInfo] = field(default_factory=dict)
    start_ns: int = 0
    end_ns: int = 0
    message_count: int = 0
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)


class LogReader(ABC):
    """A pushing log opened for reading (use :func:`open_log`)."""

    format: str

    def __init__(self, path: Path) -> None:
        """Remember the path; backends open in :meth:`open`."""
        self.path = path
        self.summary = LogSummary()
        self.salvage: SalvageReport | None = None

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Return the topics with their types and counts."""
        return self.summary.topics

    @property
    def start_ns(self) -> int:
        """Return the log time of the first message."""
        return self.summary.start_ns

    @property
    def end_ns(self) -> int:
        """Return the log time of the last message."""
        return self.summary.end_ns

    @property
    def message_count(self) -> int:
        """Return the number of messages."""
        return self.summary.message_count

    @property
    def metadata(self) -> dict[str, dict[str, str]]:
        """Return the named metadata records (MCAP metadata, rosbag2 custom data …)."""
        return self.summary.metadata

    @abstractmethod
    def open(self) -> None:
        """Open the log and fill :attr:`summary`."""

    @abstractmethod
    def close(self) -> None:
        """Release the log."""

    @abstractmethod
    def samples(self, topics: Collection[str]) -> Iterator[tuple[str, list[Sample]]]:
        """Yield ``(topic, samples)`` per message of the given topics in log-time order."""

    def require_topic(self, topic: str) -> TopicInfo:
        """Return a topic's info or fail naming the topics that exist.

        Raises:
            SchemaError: if the log has no such topic.
        """
        info = self.topics.get(topic)
        if info is None:
            raise SchemaError(
                self.path,
                f"topic {topic!r} not in the log; it has {sorted(self.topics)!r}",
                "fix the topic map (pipelines/*.yaml) or pick a log that records it",
            )
        return info

    def __enter__(self) -> Self:
        """Return self (already open)."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Close the log."""
        self.close()


def detect_format(path: Path) -> str:
    """Return ``mcap``, ``ros1`` or ``ros2`` for a log path, sniffing the bytes.

    Raises:
        LogFormatError: for a missing, empty or unrecognised path.
    """
    if not path.exists():
        raise LogFormatError(path, "no such file or directory", "check the path")
    if path.is_dir():
        if (path / "metadata.yaml").is_file():
            return "ros2"
        raise LogFormatError(
            path,
            "directory is not a ROS 2 bag (no metadata.yaml)",
            "pass a .mcap file, a .bag file or a ROS 2 bag directory",
        )
    kind = special_kind(path.stat().st_mode)
    if kind is not None:  # /dev/zero, a FIFO: no log, and reading one would not end
        raise LogFormatError(path, f"is {kind}, not a log file", "pass the log file itself")
    size = path.stat().st_size
    if size == 0:
        raise LogFormatError(path, "file is empty (0 bytes)", "re-record it or pick another log")
    with path.open("rb") as f:
        head = f.read(16)
    if head.startswith(MCAP_MAGIC):
        return "mcap"
    if head.startswith(BAG_MAGIC):
        return "ros1"
    if head.startswith(SQLITE_MAGIC):
        if (path.parent / "metadata.yaml").is_file():
            raise LogFormatError(
                path,
                "is the storage file of a ROS 2 bag",
                f"pass the bag directory {str(path.parent)!r} instead",
            )
        return "ros2"
    raise LogFormatError(
        path,
        f"not a log: starts with {head[:8]!r}, which is neither MCAP nor a ROS 1 bag",
        "pass a .mcap file, a .bag file or a ROS 2 bag directory",
    )


def open_log(path: Path | str, *, salvage: bool = False) -> LogReader:
    """Open a log of any supported format; use as a context manager.

    Args:
        path: a ``.mcap`` file, a ROS 1 ``.bag`` or a ROS 2 bag directory.
        salvage: on a truncated or corrupted MCAP, recover every complete chunk instead of
            failing (see :attr:`LogReader.salvage` for what was lost).

    Raises:
        LogFormatError: the log cannot be read.
        SchemaError: the log has no messages.
    """
    p = Path(path)
    fmt = detect_format(p)
    reader: LogReader = McapLog(p, salvage=salvage) if fmt == "mcap" else BagLog(p, fmt)
    reader.open()
    if reader.message_count == 0:
        reader.close()
        raise SchemaError(p, "log has no messages", "record some data or pick another log")
    return reader


# ----------------------------------------------------------------------------------------
# Layout checks for the struct fast paths


def _fields(types: dict[str, Any], name: str) -> Any:  # noqa: ANN401
    return [(n, str(node)) for n, node in types[name][1]]


def _same_layout(log_types: dict[str, Any], std: Typestore, msgtype: str, depth: int = 0) -> bool:
    """Return whether ``msgtype`` has the same fields in the log as in the standard store."""
    if depth > 8 or msgtype not in log_types or msgtype not in std.fielddefs:
        return False
    if _fields(log_types, msgtype) != _fields(std.fielddefs, msgtype):
        return False
    for _, node in log_types[msgtype][1]:
        kind, arg = int(node[0]), node[1]
        nested: str | None = None
        if kind == 2:
            nested = arg
        elif kind in {3, 4} and int(arg[0][0]) == 2:
            nested = arg[0][1]
        if nested is not None and not _same_layout(log_types, std, nested, depth + 1):
            return False
    return True


# ----------------------------------------------------------------------------------------
# MCAP


class _JsonDecoderFactory(McapDecoderFactory):
    """Decode ``json`` channels (the mcap package has no JSON decoder)."""

    def decoder_for(
        self, message_encoding: str, schema: Schema | None
    ) -> Callable[[bytes], Any] | None:
        del schema
        if message_encoding != "json":
            return None
        return lambda data: json.loads(bytes(data))


# What the mcap package raises on damaged bytes: its own errors, struct/zstd/lz4 failures
# (lz4 raises RuntimeError) and lookups of ids that a damaged record points to.
_MCAP_ERRORS = (
    McapError,
    ValueError,
    struct.error,
    EOFError,
    KeyError,
    IndexError,
    UnicodeDecodeError,
    zstandard.ZstdError,
    RuntimeError,
)


def chunk_records(path: Path, chunk: Chunk) -> list[McapRecord]:
    """Return a chunk's records, decompressed within :data:`~pushlog.limits.CHUNK_BYTES`.

    Hand-written around mcap's ``breakup_chunk``, which inflates a chunk to whatever size it
    claims (zstd) or holds (lz4): the claim is checked against the limit first and the
    decompression stops at the claim, so that a crafted 100 kB file cannot take gigabytes.

    Raises:
        ConfigError: if the chunk claims more than the limit.
        McapError, ValueError: if it is damaged (its CRC, its compressed data, its records).
    """
    CHUNK_BYTES.check(path, chunk.uncompressed_size, "a chunk's decompressed size")
    claimed = chunk.uncompressed_size
    if chunk.compression == "zstd":
        reader = zstandard.ZstdDecompressor().stream_reader(chunk.data)
        parts, got = [], 0
        while got <= claimed:  # stops one byte past the claim: a bigger chunk lies
            part = reader.read(claimed + 1 - got)
            if not part:
                break
            parts.append(part)
            got += len(part)
        data = b"".join(parts)
    elif chunk.compression == "lz4":
        data = lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=claimed + 1)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise McapError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != claimed:
        raise McapError(f"a chunk holds {len(data)} bytes where it claims {claimed}")
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise McapError(f"a chunk fails its CRC ({zlib.crc32(data):#010x})")
    # mcap's breakup_chunk, with one check more: opcode 0x00 is reserved (invalid) in MCAP;
    # mcap skips it as an unknown record, so 30 MB of zeros were 3 million empty records
    stream = ReadDataStream(io.BytesIO(data))
    records: list[McapRecord] = []
    while stream.count < len(data):
        opcode = stream.read1()
        length = stream.read8()
        if opcode == Opcode.CHANNEL:
            records.append(Channel.read(stream))
        elif opcode == Opcode.MESSAGE:
            records.append(Message.read(stream, length))
        elif opcode == Opcode.SCHEMA:
            records.append(Schema.read(stream))
        elif opcode == 0:
            raise McapError(f"a chunk holds a record of the reserved opcode 0x00 at {stream.count}")
        else:
            stream.read(length)
    return records


def _mcap_error(path: Path, err: BaseException) -> LogFormatError:
    text = str(err) or type(err).__name__
    if "crc" in text.lower():
        return LogFormatError(path, f"corrupted chunk ({text})", SALVAGE_HINT)
    return LogFormatError(
        path, f"corrupted or truncated MCAP ({type(err).__name__}: {text})", SALVAGE_HINT
    )


class McapLog(LogReader):
    """An MCAP file: seeking reader with CRC validation, or a streaming salvage pass."""

    format = "mcap"

    def __init__(self, path: Path, *, salvage: bool = False) -> None:
        """Prepare; :meth:`open` reads the summary."""
        super().__init__(path)
        self._salvage = salvage
        self._file: IO[bytes] | None = None
        self._reader: SeekingReader | None = None
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._decoders: dict[int, Callable[[bytes, int, str], list[Sample]]] = {}
        self._store: Typestore | None = None
        self._parsed: dict[str, Any] = {}

    # -- opening --------------------------------------------------------------------------

    def open(self) -> None:
        """Read the summary; on damage fail, or with ``salvage`` stream what is complete."""
        size = self.path.stat().st_size
        with self.path.open("rb") as f:
            f.seek(max(0, size - len(MCAP_MAGIC)))
            tail = f.read()
        intact = size > 2 * len(MCAP_MAGIC) and tail == MCAP_MAGIC
        if self._salvage:
            self._open_salvage(size)
            return
        if not intact:
            raise LogFormatError(
                self.path, f"truncated MCAP ({size} bytes, no closing magic)", SALVAGE_HINT
            )
        self._file = self.path.open("rb")
        try:
            self._reader = SeekingReader(
                self._file, validate_crcs=True, record_size_limit=max(size, 1 << 20)
            )
            summary = self._reader.get_summary()
            if summary is None or summary.statistics is None:
                # No summary section (a streaming writer): count with one streaming pass
                # (mcap's own fallback would inflate every chunk without a limit).
                self.close()
                self._open_salvage(size, strict=True)
                return
            metadata = {m.name: dict(m.metadata) for m in self._reader.iter_metadata()}
        except _MCAP_ERRORS as err:
            self.close()
            raise _mcap_error(self.path, err) from err
        self._schemas = dict(summary.schemas)
        self._channels = dict(summary.channels)
        stats = summary.statistics
        counts = stats.channel_message_counts
        self.summary = LogSummary(
            topics=self._topic_infos({cid: counts.get(cid, 0) for cid in self._channels}),
            start_ns=stats.message_start_time,
            end_ns=stats.message_end_time,
            message_count=stats.message_count,
            metadata=metadata,
        )

    def _topic_infos(self, counts: dict[int, int]) -> dict[str, TopicInfo]:
        per_topic: dict[str, TopicInfo] = {}
        for cid, channel in sorted(self._channels.items()):
            schema = self._schemas.get(channel.schema_id)
            msgtype = normalize_msgtype(schema.name) if schema else "(no schema)"
            old = per_topic.get(channel.topic)
            n = counts.get(cid, 0) + (old.count if old else 0)
            per_topic[channel.topic] = TopicInfo(
                channel.topic, msgtype, n, channel.message_encoding
            )
        return per_topic

    def _records(self, *, strict: bool) -> Iterator[Schema | Channel | Message]:
        """Stream the file's records; skip corrupted chunks, stop at truncation.

        With ``strict`` any damage raises instead. Updates :attr:`_damage`.
        """
        size = self.path.stat().st_size
        with self.path.open("rb") as f:
            reader = StreamReader(
                f, emit_chunks=True, validate_crcs=False, record_size_limit=max(size, 1 << 20)
            )
            records = reader.records
            while True:
                pos = f.tell()
                try:
                    record = next(records)
                except StopIteration:
                    return
                except (*_MCAP_ERRORS, MemoryError, OverflowError) as err:
                    if strict:
                        raise _mcap_error(self.path, err) from err
                    self._damage["truncated"] = True
                    self._damage["stopped_at"] = pos
                    return
                if isinstance(record, Chunk):
                    try:
                        inner = chunk_records(self.path, record)
                    except (*_MCAP_ERRORS, MemoryError, OverflowError) as err:
                        if strict:
                            raise _mcap_error(self.path, err) from err
                        self._damage["bad_chunks"] += 1
                        continue
                    self._damage["chunks"] += 1
                    yield from (r for r in inner if isinstance(r, Schema | Channel | Message))
                elif isinstance(record, Schema | Channel | Message):
                    yield record

    def _open_salvage(self, size: int, *, strict: bool = False) -> None:
        self._damage: dict[str, Any] = {
            "truncated": False,
            "stopped_at": None,
            "bad_chunks": 0,
            "chunks": 0,
        }
        counts: Counter[int] = Counter()
        start, end, n = 2**63 - 1, 0, 0
        for record in self._records(strict=strict):
            if isinstance(record, Schema):
                self._schemas[record.id] = record
            elif isinstance(record, Channel):
                self._channels[record.id] = record
            else:
                counts[record.channel_id] += 1
                n += 1
                start = min(start, record.log_time)
                end = max(end, record.log_time)
        self.summary = LogSummary(
            topics=self._topic_infos(dict(counts)),
            start_ns=start if n else 0,
            end_ns=end,
            message_count=n,
            metadata=self._salvage_metadata(size),
        )
        if not strict:
            self.salvage = SalvageReport(
                recovered_messages=n,
                lost_messages=self._lost(n),
                complete_chunks=int(self._damage["chunks"]),
                bad_chunks=int(self._damage["bad_chunks"]),
                truncated=bool(self._damage["truncated"]),
                stopped_at_byte=self._damage["stopped_at"],
            )

    def _lost(self, recovered: int) -> int | None:
        try:
            with self.path.open("rb") as f:
                summary = SeekingReader(f).get_summary()
        except (*_MCAP_ERRORS, MemoryError, OverflowError):
            return None
        if summary is None or summary.statistics is None:
            return None
        return max(0, int(summary.statistics.message_count) - recovered)

    def _salvage_metadata(self, size: int) -> dict[str, dict[str, str]]:
        del size
        try:
            with self.path.open("rb") as f:
                return {m.name: dict(m.metadata) for m in SeekingReader(f).iter_metadata()}
        except (*_MCAP_ERRORS, MemoryError, OverflowError):
            return {}

    def close(self) -> None:
        """Close the file."""
        if self._file is not None:
            self._file.close()
            self._file = None
        self._reader = None

    # -- decoding -------------------------------------------------------------------------

    def _typestore(self) -> Typestore:
        if self._store is None:
            self._store = get_typestore(Stores.EMPTY)
        return self._store

    def _decoder(self, channel: Channel) -> Callable[[bytes, int, str], list[Sample]]:
        cached = self._decoders.get(channel.id)
        if cached is not None:
            return cached
        schema = self._schemas.get(channel.schema_id)
        if schema is None:
            raise SchemaError(
                self.path,
                f"topic {channel.topic!r} has no schema",
                "record it with a schema (ros2msg, ros1msg, protobuf or jsonschema)",
            )
        decoder = self._build_decoder(channel, schema)
        self._decoders[channel.id] = decoder
        return decoder

    def _build_decoder(
        self, channel: Channel, schema: Schema
    ) -> Callable[[bytes, int, str], list[Sample]]:
        enc = channel.message_encoding
        msgtype = normalize_msgtype(schema.name)
        if schema.encoding in {"ros2msg", "ros1msg"} and enc in {"cdr", "ros1"}:
            store = self._typestore()
            try:
                types = get_types_from_msg(schema.data.decode(), msgtype)
            except Exception as err:  # rosbags' parser raises several types on bad text
                raise SchemaError(
                    self.path,
                    f"cannot parse the {schema.encoding} schema of {msgtype!r}: {err}",
                    "re-record with a valid message definition",
                ) from err
            self._parsed.update(types)
            store.register(types)
            std = ros2_typestore() if enc == "cdr" else ros1_typestore()
            fast: RawDecoder | None = fast_decoder(
                msgtype, enc, _same_layout(self._parsed, std, msgtype)
            )
            if enc == "cdr":

                def generic(data: bytes, log_time: int, topic: str) -> list[Sample]:
                    return samples_from_object(
                        msgtype, store.deserialize_cdr(data, msgtype), log_time, topic
                    )
            else:

                def generic(data: bytes, log_time: int, topic: str) -> list[Sample]:
                    return samples_from_object(
                        msgtype, store.deserialize_ros1(data, msgtype), log_time, topic
                    )

            return generic if fast is None else _with_fallback(fast, generic)
        for factory in (ProtobufDecoderFactory(), _JsonDecoderFactory()):
            decode = factory.decoder_for(enc, schema)
            if decode is not None:
                return _object_decoder(msgtype, decode)
        raise SchemaError(
            self.path,
            f"topic {channel.topic!r} uses message encoding {enc!r} with schema encoding "
            f"{schema.encoding!r}, which pushlog cannot decode",
            "use ros2msg/cdr, ros1msg/ros1, protobuf or json channels",
        )

    def samples(self, topics: Collection[str]) -> Iterator[tuple[str, list[Sample]]]:
        """Yield ``(topic, samples)`` per message of ``topics`` in log-time order.

        When salvaging, messages come in file order (the order of the complete chunks).
        """
        wanted = set(topics)
        for t in wanted:
            self.require_topic(t)
        channels = {cid: ch for cid, ch in self._channels.items() if ch.topic in wanted}
        if self.salvage is not None or self._reader is None:
            for record in self._records(strict=self.salvage is None):
                if isinstance(record, Message) and record.channel_id in channels:
                    channel = channels[record.channel_id]
                    yield channel.topic, self._decode(channel, record)
            return
        try:
            for channel, message in self._ordered_messages(channels):
                yield channel.topic, self._decode(channel, message)
        except _MCAP_ERRORS as err:
            if isinstance(err, SchemaError):
                raise
            raise _mcap_error(self.path, err) from err

    def _check_chunk_claims(self, index: Iterable[Any]) -> None:
        """Check what each chunk record claims decompressed (its own header, not the index)."""
        assert self._file is not None
        for chunk_index in index:
            CHUNK_BYTES.check(self.path, chunk_index.uncompressed_size, "a chunk's index")
            self._file.seek(chunk_index.chunk_start_offset + 1 + 8 + 16)
            (claimed,) = struct.unpack("<Q", self._file.read(8))
            CHUNK_BYTES.check(self.path, claimed, "a chunk's decompressed size")

    def _ordered_messages(self, channels: dict[int, Channel]) -> Iterator[tuple[Channel, Message]]:
        """Yield the messages of ``channels`` in log-time order, one chunk in memory at a time.

        The mcap seeking reader passes every message through a heap to merge chunks. Logs
        written by one process have chunks that do not overlap in time; for those, reading
        the chunks in order and sorting each one is the same order at a fraction of the
        cost (``benchmarks/bench_io.py``). Overlapping chunks take the mcap reader's path.
        """
        assert self._reader is not None
        assert self._file is not None
        summary = self._reader.get_summary()
        assert summary is not None
        index = sorted(
            summary.chunk_indexes, key=lambda c: (c.message_start_time, c.chunk_start_offset)
        )
        overlapping = any(b.message_start_time < a.message_end_time for a, b in pairwise(index))
        if overlapping or not index:
            self._check_chunk_claims(index)  # mcap's reader inflates what a chunk claims
            for _schema, channel, message in self._reader.iter_messages(
                topics=sorted({c.topic for c in channels.values()}), log_time_order=True
            ):
                yield channel, message
            return
        wanted = set(channels)
        for chunk_index in index:
            if not wanted.intersection(chunk_index.message_index_offsets):
                continue
            self._file.seek(chunk_index.chunk_start_offset + 1 + 8)
            chunk = Chunk.read(ReadDataStream(self._file))
            messages = [
                r
                for r in chunk_records(self.path, chunk)
                if isinstance(r, Message) and r.channel_id in wanted
            ]
            messages.sort(key=_log_time)
            for message in messages:
                yield channels[message.channel_id], message

    def _decode(self, channel: Channel, message: Message) -> list[Sample]:
        decoder = self._decoders.get(channel.id) or self._decoder(channel)
        try:
            return decoder(message.data, message.log_time, channel.topic)
        except SchemaError:
            raise
        except Exception as err:  # a decoder on untrusted bytes may raise anything
            raise SchemaError(
                self.path,
                f"cannot decode a message on {channel.topic!r} at {message.log_time} ns "
                f"({type(err).__name__}: {err})",
                "the message does not match its schema; re-record or drop the topic",
            ) from err


def _with_fallback(
    fast: RawDecoder, generic: Callable[[bytes, int, str], list[Sample]]
) -> Callable[[bytes, int, str], list[Sample]]:
    """Decode with the struct fast path, and with the generic decoder where it cannot."""

    def decode(data: bytes, log_time: int, topic: str) -> list[Sample]:
        try:
            return fast(data, log_time, topic)
        except (ValueError, struct.error, UnicodeDecodeError):
            return generic(data, log_time, topic)

    return decode


def _object_decoder(
    msgtype: str, decode: Callable[[bytes], Any]
) -> Callable[[bytes, int, str], list[Sample]]:
    def decoded(data: bytes, log_time: int, topic: str) -> list[Sample]:
        return samples_from_object(msgtype, decode(data), log_time, topic)

    return decoded


def _log_time(message: Message) -> int:
    return int(message.log_time)


# ----------------------------------------------------------------------------------------
# ROS 1 and ROS 2 bags (rosbags)


def check_bag1_records(path: Path) -> None:
    """Walk a ROS 1 bag's top-level records; refuse headers and chunk claims past the limits.

    rosbags reads a record header of any length it is given and inflates a chunk to its
    claim; this walk reads only the headers (it seeks over the data), so it costs a few
    reads per chunk. A truncated bag is left to rosbags, which names the damage.

    Raises:
        ConfigError: a record header or a chunk's decompressed size past its limit.
    """
    size = path.stat().st_size
    max_header, max_chunk = BAG_HEADER_BYTES.value, CHUNK_BYTES.value
    with path.open("rb") as f:
        f.seek(len(BAG_MAGIC))
        while f.tell() + 4 <= size:
            (header_len,) = struct.unpack("<I", f.read(4))
            if header_len > max_header:
                BAG_HEADER_BYTES.check(path, header_len, "a record header")
            header = f.read(header_len)
            if len(header) < header_len or f.tell() + 4 > size:
                return  # truncated: rosbags says so
            fields = _bag_fields(header)
            (data_len,) = struct.unpack("<I", f.read(4))
            if fields.get("op") == b"\x05" and len(fields.get("size", b"")) == 4:
                (claimed,) = struct.unpack("<I", fields["size"])
                if claimed > max_chunk:
                    CHUNK_BYTES.check(path, claimed, "a chunk's decompressed size")
            f.seek(data_len, 1)


_DB3_TABLES = ("schema", "metadata", "topics", "message_definitions", "messages")
_DB3_STEPS = 50_000_000  # SQLite VM steps for the checks: a few seconds of a real bag's worth
_DB3_TEXT = {
    "metadata": ("metadata",),
    "topics": ("name", "type", "serialization_format", "offered_qos_profiles"),
    "message_definitions": ("topic_type", "encoding", "encoded_message_definition"),
}


def check_db3(path: Path) -> None:
    """Check a rosbag2 SQLite file before rosbags queries it: tables, not views, of bounded size.

    rosbags runs its queries without a time or size bound: a ``message_definitions`` that is
    an endless recursive view hangs it, a definition of 1 GB takes gigabytes. Here the file
    is opened read-only, every query runs under a progress handler that stops it, the
    tables rosbag2 writes must be tables, and their text cells are bounded.

    Raises:
        LogFormatError: a view or trigger in place of a table, or a query past its steps.
        ConfigError: a text cell past :data:`~pushlog.limits.BAG_HEADER_BYTES`.
    """
    import sqlite3  # noqa: PLC0415 - ROS 2 SQLite bags only

    fix = "the bag's SQLite file is not one rosbag2 wrote; re-record it or export it again"
    steps = [0]

    def progress() -> int:
        steps[0] += 1
        return 1 if steps[0] * 1000 > _DB3_STEPS else 0  # non-zero stops the query

    try:
        db = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as err:
        raise LogFormatError(path, f"cannot open the SQLite file ({err})", fix) from err
    try:
        db.set_progress_handler(progress, 1000)
        kinds = dict(
            db.execute(
                "SELECT name, type FROM sqlite_master WHERE name IN (?, ?, ?, ?, ?)",
                _DB3_TABLES,
            ).fetchall()
        )
        for name, kind in kinds.items():
            if kind != "table":
                raise LogFormatError(path, f"{name!r} is a {kind}, not a table", fix)
        bound = BAG_HEADER_BYTES.value
        for table, columns in _DB3_TEXT.items():
            if table not in kinds:
                continue
            present = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
            for column in sorted(present.intersection(columns)):
                (longest,) = db.execute(
                    # length() of a blob reads its size, not its content (a 1 GB zeroblob)
                    f"SELECT max(length({column})) FROM {table}"  # noqa: S608 - rosbag2's names
                ).fetchone()
                if longest is not None and longest > bound:
                    BAG_HEADER_BYTES.check(path, longest, f"a {table}.{column} entry")
    except sqlite3.OperationalError as err:
        if steps[0] * 1000 > _DB3_STEPS:
            raise LogFormatError(
                path, "its tables take longer to read than a bag's (a crafted view?)", fix
            ) from err
        raise LogFormatError(path, f"cannot read the SQLite file ({err})", fix) from err
    except sqlite3.Error as err:
        raise LogFormatError(path, f"cannot read the SQLite file ({err})", fix) from err
    finally:
        db.close()


def _bag_fields(header: bytes) -> dict[str, bytes]:
    """Return a bag record header's fields (``name=value``, each after its 4-byte length)."""
    fields, k = {}, 0
    while k + 4 <= len(header):
        (n,) = struct.unpack_from("<I", header, k)
        name, _, value = header[k + 4 : k + 4 + n].partition(b"=")
        fields[name.decode("latin-1")] = value
        k += 4 + n
    return fields


class BagLog(LogReader):
    """A ROS 1 ``.bag`` or a ROS 2 bag directory, read with rosbags' ``AnyReader``."""

    def __init__(self, path: Path, fmt: str) -> None:
        """Prepare; :meth:`open` opens the bag."""
        super().__init__(path)
        self.format = fmt
        self._reader: AnyReader | None = None
        self._decoders: dict[str, Callable[[bytes, int, str], list[Sample]]] = {}

    def _fix(self) -> str:
        if self.format == "ros1":
            return "the bag is truncated or damaged; try `rosbag reindex` on it or re-record"
        return "the bag is damaged; check its metadata.yaml and storage files"

    def open(self) -> None:
        """Open the bag and read its connections."""
        default = ros2_typestore() if self.format == "ros2" else ros1_typestore()
        if self.format == "ros1" and self.path.suffix != ".bag":
            # rosbags picks its reader by the suffix and would call the file damaged
            raise LogFormatError(
                self.path,
                f"is a ROS 1 bag (by its bytes) named {self.path.suffix or 'without a suffix'}",
                f"rename it to {self.path.with_suffix('.bag').name!r}",
            )
        if self.format == "ros1":
            check_bag1_records(self.path)
        elif self.path.is_dir():
            for db3 in sorted(self.path.glob("*.db3")):
                check_db3(db3)
        try:
            reader = AnyReader([self.path], default_typestore=default)
            reader.open()
        except Exception as err:  # rosbags raises many types on damaged bags
            raise LogFormatError(
                self.path,
                f"cannot open {self.format} bag ({type(err).__name__}: {err})",
                self._fix(),
            ) from err
        self._reader = reader
        per_topic: dict[str, TopicInfo] = {}
        for conn in reader.connections:
            old = per_topic.get(conn.topic)
            enc = "ros1" if self.format == "ros1" else "cdr"
            per_topic[conn.topic] = TopicInfo(
                conn.topic,
                normalize_msgtype(conn.msgtype),
                conn.msgcount + (old.count if old else 0),
                enc,
            )
        count = sum(t.count for t in per_topic.values())
        self.summary = LogSummary(
            topics=per_topic,
            start_ns=int(reader.start_time) if count else 0,
            end_ns=max(int(reader.end_time) - 1, 0) if count else 0,
            message_count=count,
            metadata=self._read_metadata(),
        )

    def _read_metadata(self) -> dict[str, dict[str, str]]:
        meta: dict[str, dict[str, str]] = {}
        if self.format == "ros2":
            try:
                doc: Any = load_yaml(self.path / "metadata.yaml", "the bag's metadata", "")
                custom = doc["rosbag2_bagfile_information"].get("custom_data") or {}
            except (ConfigError, KeyError, TypeError, AttributeError):
                return meta
            for key, value in custom.items():
                try:
                    parsed = json.loads(value)
                except (TypeError, ValueError):
                    parsed = None
                meta[str(key)] = (
                    {str(k): str(v) for k, v in parsed.items()}
                    if isinstance(parsed, dict)
                    else {"value": str(value)}
                )
            return meta
        # ROS 1: pushlog's metadata topic
        assert self._reader is not None
        conns = [c for c in self._reader.connections if c.topic == "/pushlog/metadata"]
        try:
            for conn, _t, raw in self._reader.messages(connections=conns):
                text = str(getattr(self._reader.deserialize(raw, conn.msgtype), "data", ""))
                for name, record in json.loads(text).items():
                    meta[str(name)] = {str(k): str(v) for k, v in record.items()}
        except Exception:  # noqa: BLE001 - damaged metadata is reported as absent, not fatal
            return {}
        return meta

    def close(self) -> None:
        """Close the bag."""
        if self._reader is not None:
            try:
                self._reader.close()
            finally:
                self._reader = None

    def _decoder(self, conn: Any) -> Callable[[bytes, int, str], list[Sample]]:  # noqa: ANN401
        cached = self._decoders.get(conn.msgtype)
        if cached is not None:
            return cached
        assert self._reader is not None
        reader = self._reader
        msgtype = conn.msgtype
        enc = "ros1" if self.format == "ros1" else "cdr"
        std = ros1_typestore() if enc == "ros1" else ros2_typestore()
        fast = fast_decoder(msgtype, enc, _same_layout(reader.typestore.fielddefs, std, msgtype))

        def generic(data: bytes, log_time: int, topic: str) -> list[Sample]:
            return samples_from_object(msgtype, reader.deserialize(data, msgtype), log_time, topic)

        decoder = generic if fast is None else _with_fallback(fast, generic)
        self._decoders[msgtype] = decoder
        return decoder

    def samples(self, topics: Collection[str]) -> Iterator[tuple[str, list[Sample]]]:
        """Yield ``(topic, samples)`` per message of ``topics`` in log-time order."""
        wanted = set(topics)
        for t in wanted:
            self.require_topic(t)
        assert self._reader is not None
        conns = [c for c in self._reader.connections if c.topic in wanted]
        it = self._reader.messages(connections=conns)
        while True:
            try:
                conn, t_ns, raw = next(it)
            except StopIteration:
                return
            except Exception as err:  # rosbags raises many types on damaged chunks
                raise LogFormatError(
                    self.path,
                    f"damaged data in {self.format} bag ({type(err).__name__}: {err})",
                    self._fix(),
                ) from err
            try:
                out = self._decoder(conn)(raw, t_ns, conn.topic)
            except Exception as err:  # a decoder on untrusted bytes may raise anything
                raise SchemaError(
                    self.path,
                    f"cannot decode a message on {conn.topic!r} at {t_ns} ns "
                    f"({type(err).__name__}: {err})",
                    "the message does not match its definition; re-record or drop the topic",
                ) from err
            yield conn.topic, out


def log_size_bytes(path: Path) -> int:
    """Return the size of a log file or bag directory in bytes."""
    if path.is_dir():
        return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    return path.stat().st_size


def _glob(pattern: str) -> list[Path]:
    """Expand a user's glob, absolute or relative, sorted; ``**`` never enters a symlink.

    pathlib's ``**`` (Python < 3.13) does not follow symbolic links to directories, where
    ``glob.glob`` does: two links that point up the tree made it walk for ever.
    """
    p = Path(pattern)
    root = Path(p.anchor) if p.is_absolute() else Path()
    rel = str(p.relative_to(p.anchor)) if p.is_absolute() else pattern
    try:
        return sorted(root.glob(rel))
    except (ValueError, NotImplementedError, OSError):
        return []  # an unusable pattern (empty, or "**" misused) matches nothing


def expand_logs(patterns: Iterable[str]) -> list[Path]:
    """Expand files, ROS 2 bag directories and quoted globs into log paths.

    A directory that is not itself a ROS 2 bag is searched for ``*.mcap``, ``*.bag`` and bag
    directories, sorted by name.

    Raises:
        LogFormatError: if a pattern matches nothing.
    """
    out: list[Path] = []
    for pattern in patterns:
        p = Path(pattern)
        if p.exists():
            candidates = [p]
        else:
            candidates = _glob(pattern)
            if not candidates:
                raise LogFormatError(p, "no such file, directory or glob match", "check the path")
        for c in candidates:
            if c.is_dir() and not (c / "metadata.yaml").is_file():
                found = sorted(
                    [
                        *c.glob("*.mcap"),
                        *c.glob("*.bag"),
                        *(d.parent for d in c.glob("*/metadata.yaml")),
                    ]
                )
                if not found:
                    raise LogFormatError(
                        c, "directory holds no .mcap, .bag or ROS 2 bag", "pass the logs themselves"
                    )
                out.extend(found)
            else:
                out.append(c)
    return out
