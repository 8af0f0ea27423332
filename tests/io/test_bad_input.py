"""Every kind of bad input ends in a named PushlogError that says the file and the way out."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from pushlog.errors import LogFormatError, SchemaError, TransformError
from pushlog.io import messages as m
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import PoseSource, TopicMap
from pushlog.io.typestores import ros2_typestore
from pushlog.io.writer import TrialLogWriter


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(LogFormatError, match="no such file"):
        open_log(tmp_path / "nope.mcap")


def test_empty_file(tmp_path: Path) -> None:
    p = tmp_path / "empty.mcap"
    p.touch()
    with pytest.raises(LogFormatError, match=r"empty\.mcap: file is empty \(0 bytes\)"):
        open_log(p)


def test_not_a_log(tmp_path: Path) -> None:
    p = tmp_path / "notes.bag"
    p.write_text("these are my notes, not a bag\n")
    with pytest.raises(LogFormatError, match="not a log: starts with"):
        open_log(p)


def test_directory_without_metadata(tmp_path: Path) -> None:
    with pytest.raises(LogFormatError, match="not a ROS 2 bag"):
        open_log(tmp_path)


def test_a_ros1_bag_named_mcap_says_rename_it(session_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = session_log("s.bag")
    misnamed = path.with_name("s.mcap")
    path.rename(misnamed)
    with pytest.raises(
        LogFormatError, match=r"is a ROS 1 bag .* named \.mcap; rename it to 's\.bag'"
    ):
        open_log(misnamed)


def test_truncated_mcap_names_salvage(session_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = session_log("t.mcap")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(LogFormatError, match=r"truncated MCAP .*--salvage"):
        open_log(path)


def test_salvage_recovers_complete_chunks(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    _write_uncompressed(path, n=3000, chunk_size=4096)
    data = path.read_bytes()
    with path.open("rb") as f:
        total = make_reader(f).get_summary().statistics.message_count  # type: ignore[union-attr]
    path.write_bytes(data[: len(data) // 2])
    with open_log(path, salvage=True) as reader:
        report = reader.salvage
        assert report is not None
        assert report.truncated
        assert 0 < report.recovered_messages < total
        assert report.lost_messages is None  # the summary with the total went with the tail
        got = sum(len(s) for _t, s in reader.samples(["/cmd_vel"]))
    assert got == report.recovered_messages
    assert "salvaged" in report.describe()


def _write_uncompressed(path: Path, n: int, chunk_size: int) -> None:
    store = ros2_typestore()
    text, _ = store.generate_msgdef("geometry_msgs/msg/Twist", ros_version=2)
    with path.open("wb") as f:
        w = McapWriter(f, compression=CompressionType.NONE, chunk_size=chunk_size)
        w.start(profile="ros2", library="test")
        sid = w.register_schema("geometry_msgs/msg/Twist", "ros2msg", text.encode())
        cid = w.register_channel("/cmd_vel", "cdr", sid)
        for i in range(n):
            data = store.serialize_cdr(
                m.twist(store, (0.001 * i, 0.0, 0.0)), "geometry_msgs/msg/Twist"
            )
            w.add_message(cid, log_time=1000 + i, data=bytes(data), publish_time=1000 + i)
        w.finish()


def test_bad_chunk_crc_is_an_error_not_silence(tmp_path: Path) -> None:
    path = tmp_path / "crc.mcap"
    _write_uncompressed(path, n=3000, chunk_size=4096)
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
        assert summary is not None
        chunk = summary.chunk_indexes[2]
    data = bytearray(path.read_bytes())
    # flip a byte of a message payload in the middle of the third chunk's records
    data[chunk.chunk_start_offset + chunk.chunk_length // 2] ^= 0x55
    path.write_bytes(bytes(data))
    tm = TopicMap(robot=PoseSource(topic="/cmd_vel"))
    with (
        open_log(path) as reader,
        pytest.raises(LogFormatError, match=r"crc\.mcap: corrupted chunk .*--salvage"),
    ):
        list(reader.samples(["/cmd_vel"]))
    del tm
    with open_log(path, salvage=True) as reader:
        assert reader.salvage is not None
        assert reader.salvage.bad_chunks == 1
        assert reader.salvage.lost_messages is not None and reader.salvage.lost_messages > 0
        assert reader.salvage.recovered_messages + reader.salvage.lost_messages == 3000


def test_truncated_bag(session_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = session_log("t.bag")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(LogFormatError, match=r"t\.bag: cannot open ros1 bag .*reindex"):
        open_log(path)


def test_zero_messages(tmp_path: Path) -> None:
    path = tmp_path / "zero.mcap"
    with TrialLogWriter(path) as log:
        log.set_metadata("pushlog", {"note": "nothing recorded"})
    with pytest.raises(SchemaError, match="log has no messages"):
        open_log(path)


def test_zero_message_bag(tmp_path: Path) -> None:
    path = tmp_path / "zero.bag"
    with TrialLogWriter(path):
        pass
    with pytest.raises(SchemaError, match="log has no messages"):
        open_log(path)


def test_missing_topic_lists_existing(session_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = session_log("s.mcap")
    with (
        open_log(path) as reader,
        pytest.raises(
            SchemaError, match=r"topic '/joy/cmd' not in the log; it has \['/chair/pose'"
        ),
    ):
        extract(reader, TopicMap(command="/joy/cmd"))


def test_unknown_message_type(tmp_path: Path) -> None:
    path = tmp_path / "u.mcap"
    with TrialLogWriter(path) as log:
        log.write_tf(1, [("map", "base_link", (0, 0, 0)), ("map", "chair", (1, 0, 0))])
        log.write_message("/cmd_vel", "std_msgs/msg/String", 1, m.string(log.store, "forward"))
    with (
        open_log(path) as reader,
        pytest.raises(
            SchemaError, match=r"command topic '/cmd_vel' has message type 'std_msgs/msg/String'"
        ),
    ):
        extract(reader, TopicMap())


def _log_with(path: Path, poses: list[tuple[int, int, tuple[float, float, float]]]) -> None:
    """Write tf, commands and a /chair/pose whose (log time, header stamp, pose) are given."""
    with TrialLogWriter(path) as log:
        for log_t, stamp, pose in poses:
            log.write_tf(log_t, [("map", "base_link", (0.0, 0.0, 0.0)), ("map", "chair", pose)])
            log.write_command(log_t, (0.0, 0.0, 0.0))
            log.write_message(
                "/chair/pose",
                "geometry_msgs/msg/PoseStamped",
                log_t,
                m.pose_stamped(log.store, stamp, "map", pose),
            )


def test_time_going_backwards(tmp_path: Path) -> None:
    path = tmp_path / "back.mcap"
    _log_with(
        path, [(10, 10, (0, 0, 0)), (20, 20, (0, 0, 0)), (30, 5, (0, 0, 0)), (40, 40, (0, 0, 0))]
    )
    with (
        open_log(path) as reader,
        pytest.raises(
            SchemaError,
            match=r"time goes backwards on object topic '/chair/pose' at message 2: 20 ns -> 5 ns",
        ),
    ):
        extract(reader, TopicMap(object=PoseSource(topic="/chair/pose")))


def test_nan_pose(tmp_path: Path) -> None:
    path = tmp_path / "nan.mcap"
    _log_with(path, [(10, 10, (0, 0, 0)), (20, 20, (math.nan, 0, 0)), (30, 30, (0, 0, 0))])
    with (
        open_log(path) as reader,
        pytest.raises(SchemaError, match=r"transform map -> chair has a non-finite value \[nan"),
    ):
        extract(reader, TopicMap())


@pytest.mark.parametrize("bad", [(0, 0, 0, 0), (0, 0, 1e200, 1), (0, 0, 0, 1.1)])
def test_a_quaternion_not_of_unit_length_is_an_error_not_a_traceback(
    tmp_path: Path, bad: tuple[float, float, float, float]
) -> None:
    path = tmp_path / "bad_q.mcap"
    with TrialLogWriter(path) as log:
        for k, q in enumerate([(0, 0, 0, 1), bad, (0, 0, 0, 1.005)]):
            t = (k + 1) * 10
            log.write_tf(t, [("map", "base_link", (0.0, 0.0, 0.0))])
            log.write_tf3(t, [("map", "chair", (1.0, 0.0, 0.0), q)])
            log.write_command(t, (0.0, 0.0, 0.0))
    with (
        open_log(path) as reader,
        pytest.raises(SchemaError, match=r"map -> chair has a rotation quaternion .* not of unit"),
    ):
        extract(reader, TopicMap())


def test_infinite_pose_on_topic(tmp_path: Path) -> None:
    path = tmp_path / "inf.mcap"
    with TrialLogWriter(path) as log:
        for t in (10, 20, 30):
            log.write_tf(t, [("map", "base_link", (0.0, 0.0, 0.0))])
            log.write_command(t, (0.0, 0.0, 0.0))
            log.write_pose("/chair/pose", t, (math.inf if t == 20 else 0.0, 0.0, 0.0))
    with (
        open_log(path) as reader,
        pytest.raises(
            SchemaError, match=r"object topic '/chair/pose' has a non-finite value \[inf"
        ),
    ):
        extract(reader, TopicMap(object=PoseSource(topic="/chair/pose")))


def test_chain_never_connects(tmp_path: Path) -> None:
    path = tmp_path / "split.mcap"
    with TrialLogWriter(path) as log:
        for t in (10, 20, 30):
            log.write_tf(
                t, [("map", "base_link", (0.0, 0.0, 0.0)), ("odom", "chair", (1.0, 0.0, 0.0))]
            )
            log.write_command(t, (0.0, 0.0, 0.0))
    with (
        open_log(path) as reader,
        pytest.raises(
            TransformError,
            match=r"no transform chain from 'map' to 'chair'; the tf frames form the trees \[\['base_link', 'map'\], \['chair', 'odom'\]\]",
        ),
    ):
        extract(reader, TopicMap())


def test_wrong_object_name_points_to_object_flag(session_log) -> None:  # type: ignore[no-untyped-def]
    path, _ = session_log("s.mcap")
    with open_log(path) as reader, pytest.raises(TransformError, match="--object"):
        extract(reader, TopicMap().with_object("trolley"))


def test_legacy_tf_tfmessage_in_ros1_bag(tmp_path: Path) -> None:
    from pushlog.io.typestores import ros1_typestore

    path = tmp_path / "legacy.bag"
    store = ros1_typestore()
    with TrialLogWriter(path) as log:
        for k in range(5):
            t = 1_000_000_000 + k * 100_000_000
            msg = store.types["tf/msg/tfMessage"](
                transforms=[
                    m.transform_stamped(store, t, "map", "base_link", (0.1 * k, 0.0, 0.0)),
                    m.transform_stamped(store, t, "map", "chair", (1.0, 0.0, 0.0)),
                ]
            )
            log.write_message("/tf", "tf/msg/tfMessage", t, msg)
            log.write_command(t, (0.1, 0.0, 0.0))
    with open_log(path) as reader:
        assert reader.topics["/tf"].msgtype == "tf/msg/tfMessage"
        ex = extract(reader, TopicMap())
    assert np.allclose(ex.robot.poses[:, 0], [0.0, 0.1, 0.2, 0.3, 0.4])
