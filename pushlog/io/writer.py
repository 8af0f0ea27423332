"""The canonical trial-log writer: one API, three formats.

* ``mcap``: a single ``.mcap`` in the ROS 2 profile (``ros2msg`` schemas, CDR), which
  Foxglove opens directly and rosbags' ``AnyReader`` reads; metadata as MCAP metadata records.
* ``ros2``: a ROS 2 bag directory (rosbag2 version 9), ``mcap`` or ``sqlite3`` storage;
  metadata in ``metadata.yaml`` ``custom_data``.
* ``ros1``: a ROS 1 ``.bag`` with LZ4-compressed chunks; metadata on ``/pushlog/metadata``.

Writers refuse an existing output unless ``overwrite``; output appears under its final name
only when complete (:func:`pushlog.io.atomic.atomic_path`).
"""

from __future__ import annotations

import contextlib
import functools
import json
import struct
from collections.abc import Mapping
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Protocol, Self

import lz4.frame  # type: ignore[import-untyped]
import numpy.typing as npt
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.typesys.store import Typestore

import pushlog
from pushlog.errors import ConfigError
from pushlog.io import messages as m
from pushlog.io import topics
from pushlog.io.atomic import atomic_path
from pushlog.io.lazystore import cached
from pushlog.io.logformat import LogFormat, format_for_path
from pushlog.io.typestores import (
    EVENT_MSGTYPE,
    ros1_full_text,
    ros1_writer_typestore,
    ros2_writer_typestore,
)
from pushlog.types import TrialEvent

__all__ = ["LogFormat", "TrialLogWriter", "format_for_path", "pushlog_metadata"]


def _qos(topic: str) -> Qos:
    """Return the QoS a topic is offered with: reliable, keep-last; transient_local if latched."""
    return _qos_of(latched=topic in topics.LATCHED)


def _qos_of(*, latched: bool) -> Qos:
    zero = QosTime(0, 0)  # unspecified: the middleware's default (infinite)
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else 10,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )


def _qos_text(topic: str) -> str:
    """Return rosbags' text (rosbag2 metadata version 8) of the QoS ``topic`` is offered with.

    From a cache: rosbags' rosbag2 package, imported for ``dump_qos_v8`` alone, costs 40 ms
    of a command that writes an MCAP plan file (it brings its readers and a YAML library).
    """
    return _qos_texts()[topic in topics.LATCHED]


@functools.cache
def _qos_texts() -> dict[bool, str]:
    return cached("qos", "offered_qos_profiles, rosbag2 metadata v8", _dump_qos_texts)


def _dump_qos_texts() -> dict[bool, str]:
    from rosbags.rosbag2.metadata import dump_qos_v8  # noqa: PLC0415 - see _qos_text

    return {latched: dump_qos_v8([_qos_of(latched=latched)]) for latched in (False, True)}


class _Backend(Protocol):
    store: Typestore

    def add_topic(self, topic: str, msgtype: str) -> None: ...
    def write(self, topic: str, t_ns: int, msgtype: str, message: object) -> None: ...
    def set_metadata(self, name: str, data: Mapping[str, str]) -> None: ...
    def close(self) -> None: ...


class _McapBackend:
    def __init__(self, path: Path) -> None:
        self.store: Typestore = ros2_writer_typestore()
        self._file: IO[bytes] = path.open("wb")
        self._writer = McapWriter(
            self._file, compression=CompressionType.ZSTD, enable_data_crcs=True
        )
        self._writer.start(profile="ros2", library=f"pushlog {pushlog.__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        if msgtype not in self._schemas:
            text, _ = self.store.generate_msgdef(msgtype, ros_version=2)
            self._schemas[msgtype] = self._writer.register_schema(
                name=msgtype, encoding="ros2msg", data=text.encode()
            )
        self._channels[topic] = self._writer.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=self._schemas[msgtype],
            metadata={"offered_qos_profiles": _qos_text(topic)},  # the ros2 profile's
        )
        self._sequence[topic] = 0

    def write(self, topic: str, t_ns: int, msgtype: str, message: object) -> None:
        data = self.store.serialize_cdr(message, msgtype)
        seq = self._sequence[topic]
        self._sequence[topic] = seq + 1
        self._writer.add_message(
            channel_id=self._channels[topic],
            log_time=t_ns,
            publish_time=t_ns,
            sequence=seq,
            data=bytes(data),
        )

    def set_metadata(self, name: str, data: Mapping[str, str]) -> None:
        self._writer.add_metadata(name, dict(data))

    def close(self) -> None:
        self._writer.finish()  # type: ignore[no-untyped-call]
        self._file.close()


class _Ros2Backend:
    def __init__(self, path: Path, storage: str) -> None:
        from rosbags.rosbag2 import StoragePlugin  # noqa: PLC0415 - see _qos_text
        from rosbags.rosbag2 import Writer as Bag2Writer  # noqa: PLC0415

        self.store: Typestore = ros2_writer_typestore()
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        # Version 8, not rosbags' default 9: version 9 writes offered_qos_profiles as a YAML
        # list, which Humble's rosbag2 (it reads a string for every version >= 4) refuses;
        # Jazzy reads the string form for versions 4-8 and ignores nothing Humble needs.
        self._writer = Bag2Writer(path, version=8, storage_plugin=plugin)
        self._writer.open()
        self._conns: dict[str, Any] = {}

    def add_topic(self, topic: str, msgtype: str) -> None:
        self._conns[topic] = self._writer.add_connection(
            topic, msgtype, typestore=self.store, offered_qos_profiles=[_qos(topic)]
        )

    def write(self, topic: str, t_ns: int, msgtype: str, message: object) -> None:
        self._writer.write(self._conns[topic], t_ns, self.store.serialize_cdr(message, msgtype))

    def set_metadata(self, name: str, data: Mapping[str, str]) -> None:
        self._writer.set_custom_data(name, json.dumps(dict(data), sort_keys=True))

    def close(self) -> None:
        self._writer.close()


CHUNK_BYTES = 64 * 1024  # a ROS 1 bag's chunk size before compression
BAG_HEADER_BYTES = 4096  # a ROS 1 bag header record's header and padding, as rosbag writes it


def roslz4_frame(data: bytes) -> bytes:
    """Return ``data`` as the LZ4 frame ROS 1's roslz4 reads.

    Independent blocks, a content checksum, no stored size. rosbags' ROS 1 writer compresses
    chunks with python-lz4's defaults (linked blocks, the content size in the header, no
    checksum), which every LZ4 frame reader but roslz4 reads; ROS 1's own rosbag, its
    ``check``, ``reindex`` and ``decompress`` then fail with "malformed data to decompress".
    These flags are the ones roslz4's stream format has (tested against Debian's
    python3-rosbag in tests/io/test_ros1_reference.py).
    """
    out: bytes = lz4.frame.compress(
        data, compression_level=0, block_linked=False, content_checksum=True, store_size=False
    )
    return out


def pad_bag_header_like_rosbag(path: Path, f: IO[bytes]) -> None:
    """Rewrite a ROS 1 bag's header record (at offset 13) padded as ROS 1's rosbag pads it.

    ``f`` writes the bag at ``path`` and is left positioned after the record. rosbag pads
    the record's data to 4096 bytes less the header's length; rosbags to 4096 bytes less the
    header and both length fields, 8 bytes fewer. Both read either, but
    ``rosbag reindex`` rewrites the header in its own layout, which overwrote the first 8
    bytes of the first chunk of our bags (reindexed bags then failed to open). Called after
    rosbags writes the header, on opening (so chunks start where rosbag's would, and a bag
    cut short can be reindexed) and on closing.
    """
    f.flush()
    with path.open("rb") as r:
        r.seek(13)
        size = struct.unpack("<I", r.read(4))[0]
        header = r.read(size)
    pad = BAG_HEADER_BYTES - size
    f.seek(13)
    f.write(struct.pack("<I", size) + header + struct.pack("<I", pad) + b" " * pad)


class _Ros1Backend:
    def __init__(self, path: Path) -> None:
        # rosbags' ROS 1 package loads its reader too: only for commands that write a bag
        from rosbags.rosbag1 import Writer as Bag1Writer  # noqa: PLC0415

        self.store: Typestore = ros1_writer_typestore()
        self._writer = Bag1Writer(path)
        self._writer.set_compression(Bag1Writer.CompressionFormat.LZ4)
        self._writer.compressor = roslz4_frame
        # chunks of 64 KiB (rosbags: 1 MiB): a bag cut short (a crash, a full disk) loses at
        # most its last chunk when `rosbag reindex` recovers it, since an LZ4 chunk cannot
        # be read in part; the index costs about 1 % more space
        self._writer.chunk_threshold = CHUNK_BYTES
        self._writer.open()
        assert self._writer.bio is not None
        pad_bag_header_like_rosbag(path, self._writer.bio)
        self._conns: dict[str, Any] = {}
        self._metadata: dict[str, dict[str, str]] = {}
        self._first_t: int | None = None

    def _connection(self, topic: str, msgtype: str, latching: int | None) -> Connection:
        # the definition as ROS 1's rosbag writes it (comments included), so that
        # `rosbag check` finds the bag's types equal to the installed ones
        msgdef, md5sum = self.store.generate_msgdef(msgtype)
        msgdef = ros1_full_text(self.store, msgtype) or msgdef
        return self._writer.add_connection(
            topic, msgtype, msgdef=msgdef, md5sum=md5sum, latching=latching
        )

    def add_topic(self, topic: str, msgtype: str) -> None:
        latching = 1 if topic in topics.LATCHED else None
        self._conns[topic] = self._connection(topic, msgtype, latching)

    def write(self, topic: str, t_ns: int, msgtype: str, message: object) -> None:
        if self._first_t is None:
            self._first_t = t_ns
        self._writer.write(self._conns[topic], t_ns, self.store.serialize_ros1(message, msgtype))

    def set_metadata(self, name: str, data: Mapping[str, str]) -> None:
        self._metadata[name] = dict(data)

    def close(self) -> None:
        if self._metadata:
            conn = self._connection(topics.METADATA, topics.STRING_MSGTYPE, 1)
            text = json.dumps(self._metadata, sort_keys=True)
            msg = m.string(self.store, text)
            self._writer.write(
                conn,
                self._first_t or 0,
                self.store.serialize_ros1(msg, topics.STRING_MSGTYPE),
            )
        self._writer.close()
        with self._writer.path.open("r+b") as f:
            pad_bag_header_like_rosbag(self._writer.path, f)


class TrialLogWriter:
    """Write a pushing log in the canonical topics, in any of the three formats.

    Use as a context manager; on an exception nothing is left under the final name::

        with TrialLogWriter(Path("chair.mcap")) as log:
            log.set_metadata("pushlog.world", {"object": "chair"})
            log.write_tf(t_ns, [("map", "base_link", robot), ("map", "chair", chair)])
            log.write_command(t_ns, (0.3, 0.0, 0.0))
    """

    def __init__(
        self,
        path: Path | str,
        fmt: LogFormat | str | None = None,
        *,
        storage: str = "mcap",
        overwrite: bool = False,
    ) -> None:
        """Prepare a writer; nothing is written until the context is entered."""
        self.path = Path(path)
        self.format = LogFormat(fmt) if fmt is not None else format_for_path(self.path)
        if storage not in {"mcap", "sqlite3"}:
            raise ConfigError(
                self.path, f"unknown ROS 2 storage {storage!r}", "use mcap or sqlite3"
            )
        self.storage = storage
        self.overwrite = overwrite
        self._backend: _Backend | None = None
        self._topics: dict[str, str] = {}
        self._stack: contextlib.ExitStack | None = None
        self.message_count = 0

    def __enter__(self) -> Self:
        """Open the temporary output."""
        stack = contextlib.ExitStack()
        tmp = stack.enter_context(atomic_path(self.path, overwrite=self.overwrite))
        try:
            if self.format is LogFormat.MCAP:
                self._backend = _McapBackend(tmp)
            elif self.format is LogFormat.ROS1:
                self._backend = _Ros1Backend(tmp)
            else:
                self._backend = _Ros2Backend(tmp, self.storage)
        except BaseException:
            stack.__exit__(None, None, None)
            raise
        self._stack = stack
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """Finish the output and move it into place, or discard it on error."""
        assert self._stack is not None
        stack, self._stack = self._stack, None
        if exc is None:
            try:
                self._require().close()
            except BaseException as err:
                stack.__exit__(type(err), err, err.__traceback__)
                raise
            stack.__exit__(None, None, None)
        else:
            with contextlib.suppress(Exception):
                self._require().close()
            stack.__exit__(exc_type, exc, tb)

    def _require(self) -> _Backend:
        if self._backend is None:
            raise RuntimeError("TrialLogWriter used outside its 'with' block")
        return self._backend

    @property
    def store(self) -> Typestore:
        """Return the typestore messages must be built in (ROS 1 or ROS 2)."""
        return self._require().store

    def write_message(self, topic: str, msgtype: str, t_ns: int, message: object) -> None:
        """Write any message built in :attr:`store` (registers the topic on first use)."""
        backend = self._require()
        known = self._topics.get(topic)
        if known is None:
            backend.add_topic(topic, msgtype)
            self._topics[topic] = msgtype
        elif known != msgtype:
            raise ValueError(f"topic {topic!r} was registered as {known}, not {msgtype}")
        backend.write(topic, int(t_ns), msgtype, message)
        self.message_count += 1

    def write_tf(
        self,
        t_ns: int,
        transforms: list[tuple[str, str, npt.ArrayLike]],
        *,
        static: bool = False,
    ) -> None:
        """Write planar transforms ``(parent, child, (x, y, theta))`` on ``/tf``."""
        topic = topics.TF_STATIC if static else topics.TF
        self.write_message(
            topic, topics.TF_MSGTYPE, t_ns, m.tf_message(self.store, t_ns, transforms)
        )

    def write_tf3(self, t_ns: int, transforms: list[m.Transform3], *, static: bool = False) -> None:
        """Write 3D transforms ``(parent, child, xyz, quaternion xyzw)`` on ``/tf``."""
        topic = topics.TF_STATIC if static else topics.TF
        self.write_message(
            topic, topics.TF_MSGTYPE, t_ns, m.tf_message_3d(self.store, t_ns, transforms)
        )

    def write_command(self, t_ns: int, command: npt.ArrayLike, topic: str = topics.CMD_VEL) -> None:
        """Write a body-frame command (vx, vy, omega) as ``geometry_msgs/msg/Twist``."""
        self.write_message(topic, topics.TWIST_MSGTYPE, t_ns, m.twist(self.store, command))

    def write_pose(
        self, topic: str, t_ns: int, pose: npt.ArrayLike, frame_id: str = topics.MAP_FRAME
    ) -> None:
        """Write a planar pose as ``geometry_msgs/msg/PoseStamped``."""
        self.write_message(
            topic, topics.POSE_MSGTYPE, t_ns, m.pose_stamped(self.store, t_ns, frame_id, pose)
        )

    def write_markers(
        self, t_ns: int, specs: list[m.MarkerSpec], topic: str = topics.MARKERS
    ) -> None:
        """Write outlines and labels as ``visualization_msgs/msg/MarkerArray``."""
        self.write_message(
            topic, topics.MARKERS_MSGTYPE, t_ns, m.marker_array(self.store, t_ns, specs)
        )

    def write_event(self, event: TrialEvent) -> None:
        """Write a trial event on ``/pushlog/events``."""
        msg = m.trial_event(
            self.store,
            event.t_ns,
            event.kind,
            event.object_name,
            event.configuration,
            event.trial,
            event.detail,
        )
        self.write_message(topics.EVENTS, EVENT_MSGTYPE, event.t_ns, msg)

    def set_metadata(self, name: str, data: Mapping[str, object]) -> None:
        """Store a named metadata record (values are turned into strings; dicts to JSON)."""
        text = {
            k: v if isinstance(v, str) else json.dumps(v, sort_keys=True) for k, v in data.items()
        }
        self._require().set_metadata(name, text)


def pushlog_metadata(params: Mapping[str, object]) -> dict[str, object]:
    """Return the standard provenance record: pushlog version plus the given parameters."""
    return {"pushlog_version": pushlog.__version__, **params}
