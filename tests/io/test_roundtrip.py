"""Every writer round-trips through a third-party reader, and through pushlog's own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from pushlog.apps.samples import write_session
from pushlog.errors import OutputExistsError
from pushlog.geometry import se2
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import PoseSource, TopicMap
from pushlog.io.typestores import ros2_typestore
from pushlog.io.writer import TrialLogWriter

FORMATS = [
    ("s.mcap", None, "mcap"),
    ("s.bag", None, "mcap"),
    ("s_ros2", "ros2", "mcap"),
    ("s_db3", "ros2", "sqlite3"),
]


@pytest.mark.parametrize(("name", "fmt", "storage"), FORMATS)
def test_rosbags_anyreader_reads_every_format(
    tmp_path: Path, name: str, fmt: str | None, storage: str
) -> None:
    path = tmp_path / name
    track = write_session(path, fmt, storage=storage)
    seen: dict[str, int] = {}
    robot = []
    with AnyReader([path], default_typestore=ros2_typestore()) as reader:
        for conn, _t, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            seen[conn.msgtype] = seen.get(conn.msgtype, 0) + 1
            if conn.topic == "/tf":
                tr = msg.transforms[0].transform  # type: ignore[attr-defined]
                q = [tr.rotation.x, tr.rotation.y, tr.rotation.z, tr.rotation.w]
                robot.append(
                    [tr.translation.x, tr.translation.y, float(se2.yaw_from_quaternion(q))]
                )
    assert seen["tf2_msgs/msg/TFMessage"] == len(track.t_ns)
    assert seen["geometry_msgs/msg/Twist"] == len(track.t_ns)
    assert seen["pushlog_msgs/msg/TrialEvent"] == len(track.events)
    assert seen["visualization_msgs/msg/MarkerArray"] > 0
    assert np.allclose(np.array(robot), np.array(track.robot), atol=1e-9)


def test_mcap_reader_with_ros2_decoder_reads_canonical_log(tmp_path: Path) -> None:
    path = tmp_path / "s.mcap"
    track = write_session(path)
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        cmds = [
            (m.linear.x, m.linear.y, m.angular.z)
            for _s, c, _m, m in reader.iter_decoded_messages(topics=["/cmd_vel"])
        ]
        meta = {r.name: r.metadata for r in reader.iter_metadata()}
    assert np.allclose(np.array(cmds), np.array(track.command))
    assert meta["pushlog"]["object"] == "chair"
    assert "pushlog_version" in meta["pushlog"]


@pytest.mark.parametrize(("name", "fmt", "storage"), FORMATS)
def test_pushlog_extracts_ground_truth_from_every_format(
    tmp_path: Path, name: str, fmt: str | None, storage: str
) -> None:
    path = tmp_path / name
    track = write_session(path, fmt, storage=storage)
    with open_log(path) as reader:
        ex = extract(reader, TopicMap())
        assert reader.metadata["pushlog"]["object"] == "chair"
    assert np.array_equal(ex.robot.t_ns, np.array(track.t_ns))
    assert np.allclose(ex.robot.poses, np.array(track.robot), atol=1e-9)
    assert np.allclose(ex.object.poses, np.array(track.obj), atol=1e-9)
    assert np.allclose(ex.command.commands, np.array(track.command))
    assert [e.kind for e in ex.events] == [
        e.kind for e in sorted(track.events, key=lambda e: e.t_ns)
    ]


def test_pose_topic_source_equals_tf_source(session_log) -> None:  # type: ignore[no-untyped-def]
    path, track = session_log("s.bag")
    with open_log(path) as reader:
        ex = extract(reader, TopicMap(object=PoseSource(topic="/chair/pose")))
    assert np.allclose(ex.object.poses, np.array(track.obj), atol=1e-9)


def test_foxglove_protobuf_and_json_channels(tmp_path: Path) -> None:
    from pushlog.apps.samples import write_foxglove_protobuf

    path = tmp_path / "fox.mcap"
    track = write_foxglove_protobuf(path)
    with open_log(path) as reader:
        assert reader.topics["/tf"].encoding == "protobuf"
        assert reader.topics["/cmd_vel"].encoding == "json"
        ex = extract(reader, TopicMap())
        ex2 = extract(reader, TopicMap(object=PoseSource(topic="/chair/pose")))
    assert np.allclose(ex.robot.poses, np.array(track.robot), atol=1e-9)
    assert np.allclose(ex2.object.poses, np.array(track.obj), atol=1e-9)
    assert np.allclose(ex.command.commands, np.array(track.command))


@pytest.mark.parametrize("name", ["a.mcap", "a.bag", "a_dir"])
def test_writers_refuse_to_overwrite(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    write_session(path)
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(OutputExistsError, match="--force"):
        write_session(path)
    write_session(path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize("name", ["a.mcap", "a.bag", "a_dir"])
def test_writer_leaves_nothing_on_error(tmp_path: Path, name: str) -> None:
    path = tmp_path / name

    def write_then_fail() -> None:
        with TrialLogWriter(path) as log:
            log.write_command(1, (0.1, 0.0, 0.0))
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        write_then_fail()
    assert list(tmp_path.iterdir()) == []


def test_ros2_bag_layout_has_final_names(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_session(path, "ros2")
    assert sorted(p.name for p in path.iterdir()) == ["bag.mcap", "metadata.yaml"]
    assert [p.name for p in tmp_path.iterdir()] == ["bag"]


def test_sample_logs_are_reproducible(tmp_path: Path) -> None:
    from tests.conftest import SAMPLES

    path = tmp_path / "chair_pushes.mcap"
    write_session(path)
    assert path.read_bytes() == (SAMPLES / "chair_pushes.mcap").read_bytes()


def _qos_log(path: Path) -> None:
    with TrialLogWriter(path) as log:
        log.write_tf(1_000, [("map", "base_link", (0.0, 0.0, 0.0))])
        log.write_tf(1_000, [("base_link", "camera_link", (0.1, 0.0, 0.0))], static=True)
        log.set_metadata("pushlog.test", {"k": "v"})


def test_ros2_bags_are_version_8_with_qos_strings_humble_and_jazzy_read(tmp_path: Path) -> None:
    """Humble's rosbag2 reads offered_qos_profiles as a string (a list fails); Jazzy too below 9."""
    import yaml

    bag = tmp_path / "qos"
    _qos_log(bag)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 8
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in info["topics_with_message_count"]
    }
    assert all(isinstance(v, str) for v in qos.values())
    durability = {k: yaml.safe_load(v)[0]["durability"] for k, v in qos.items()}
    assert durability == {"/tf": 2, "/tf_static": 1}  # volatile, transient_local (rmw values)
    assert all(isinstance(t["topic_metadata"]["type_description_hash"], str)
               for t in info["topics_with_message_count"])  # fmt: skip
    with AnyReader([bag], default_typestore=ros2_typestore()) as reader:
        assert {c.topic for c in reader.connections} == {"/tf", "/tf_static"}


@pytest.mark.parametrize("cache", ["built now", "read back"])
def test_mcap_channels_offer_qos_and_ros1_bags_latch(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cache: str
) -> None:
    """The MCAP channels' QoS texts (from pushlog's cache of rosbags' text, built now or
    read back from the file) are those rosbags' rosbag2 writer writes each time."""
    import yaml
    from rosbags.rosbag1 import Reader as Bag1Reader

    from pushlog.io import lazystore, writer

    monkeypatch.setattr(lazystore, "CACHE_DIR", tmp_path / "cache")
    writer._qos_texts.cache_clear()
    if cache == "read back":
        writer._qos_texts()
        writer._qos_texts.cache_clear()
        assert len(list((tmp_path / "cache").glob("qos-*.pickle"))) == 1

    path = tmp_path / "qos.mcap"
    _qos_log(path)
    with path.open("rb") as f:
        channels = make_reader(f).get_summary().channels.values()  # type: ignore[union-attr]
        qos = {c.topic: yaml.safe_load(c.metadata["offered_qos_profiles"]) for c in channels}
        texts = {c.topic: c.metadata["offered_qos_profiles"] for c in channels}
    assert qos["/tf_static"][0]["durability"] == 1 and qos["/tf_static"][0]["depth"] == 1
    assert qos["/tf"][0]["durability"] == 2
    bag2 = tmp_path / "qos-bag2"  # the texts rosbags' own rosbag2 writer makes, each time
    _qos_log(bag2)
    info = yaml.safe_load((bag2 / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    made = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
            for t in info["topics_with_message_count"]}  # fmt: skip
    assert texts == made

    bag = tmp_path / "qos.bag"
    _qos_log(bag)
    with Bag1Reader(bag) as reader:
        latching = {c.topic: c.ext.latching for c in reader.connections}
    assert latching == {"/tf": None, "/tf_static": 1, "/pushlog/metadata": 1}
