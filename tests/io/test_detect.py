"""A lab's bag without a topic map: the roles found from its types, names and tf frames.

The lab bag is written by ROS 1's own rosbag (Debian's python3-rosbag, in Debian's Python)
as a lab's robot writes it: tf map -> odom -> base_link, the chair on ``/chair/pose``
(PoseStamped), ``/cmd_vel``, a navigation goal and no pushlog metadata or events. Its
content is the shipped sample's, re-published that way, so the oracle is the sample read
with its own canonical topics.
"""

from __future__ import annotations

import json
import os
import subprocess
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from pushlog.cli import cli, main
from pushlog.errors import SchemaError
from pushlog.io.detect import detect_topic_map, topic_map_of
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap, load_topic_map, topic_map_for
from tests.conftest import SAMPLES

DEBIAN_PYTHON = Path("/usr/bin/python3")
ODOM = (0.7, -0.4, 0.3)  # map -> odom: x, y, yaw

WRITE_LAB_BAG = textwrap.dedent(
    """
    import json, math, sys
    import rosbag, rospy
    from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
    from tf2_msgs.msg import TFMessage
    data = json.load(open(sys.argv[2]))
    ox, oy, oyaw = data["odom"]

    def stamp(ns):
        return rospy.Time(ns // 10**9, ns % 10**9)

    def quat(yaw):
        return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)

    def tf(ns, parent, child, x, y, yaw):
        t = TransformStamped()
        t.header.stamp, t.header.frame_id, t.child_frame_id = stamp(ns), parent, child
        t.transform.translation.x, t.transform.translation.y = x, y
        q = t.transform.rotation
        q.x, q.y, q.z, q.w = quat(yaw)
        return t

    with rosbag.Bag(sys.argv[1], "w", compression="lz4") as bag:
        for ns, (x, y, yaw) in data["robot"]:
            # base_link in odom = inverse(map -> odom) * robot in map
            dx, dy = x - ox, y - oy
            c, s = math.cos(-oyaw), math.sin(-oyaw)
            msg = TFMessage([tf(ns, "map", "odom", ox, oy, oyaw),
                             tf(ns, "odom", "base_link", c * dx - s * dy, s * dx + c * dy,
                                yaw - oyaw)])
            bag.write("/tf", msg, stamp(ns))
        for ns, (x, y, yaw) in data["chair"]:
            p = PoseStamped()
            p.header.stamp, p.header.frame_id = stamp(ns), "map"
            p.pose.position.x, p.pose.position.y = x, y
            q = p.pose.orientation
            q.x, q.y, q.z, q.w = quat(yaw)
            for topic in ["/chair/pose", *data["also"]]:
                bag.write(topic, p, stamp(ns))
        for ns, (vx, vy, w) in data["cmd"]:
            t = Twist()
            t.linear.x, t.linear.y, t.angular.z = vx, vy, w
            bag.write("/cmd_vel", t, stamp(ns))
        goal = PoseStamped()
        goal.header.frame_id = "map"
        goal.pose.orientation.w = 1.0
        bag.write("/goal_pose", goal, stamp(data["robot"][0][0]))
    """
)


def _lab_bag(tmp_path: Path, source: Path, also: tuple[str, ...] = ()) -> tuple[Path, object]:
    """Re-publish ``source``'s robot, chair and commands the way a lab bag has them
    (``also``: more topics with the chair's poses)."""
    if not DEBIAN_PYTHON.exists():
        pytest.fail("Debian's python3 is missing: `make test` installs it with python3-rosbag")
    with open_log(source) as reader:
        ex = extract(reader, TopicMap())
    data = {
        "odom": ODOM,
        "also": list(also),
        "robot": [[int(t), p.tolist()] for t, p in zip(ex.robot.t_ns, ex.robot.poses, strict=True)],
        "chair": [
            [int(t), p.tolist()] for t, p in zip(ex.object.t_ns, ex.object.poses, strict=True)
        ],
        "cmd": [
            [int(t), c.tolist()] for t, c in zip(ex.command.t_ns, ex.command.commands, strict=True)
        ],
    }
    (tmp_path / "data.json").write_text(json.dumps(data))
    bag = tmp_path / f"lab{len(also)}.bag"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    run = subprocess.run(
        [str(DEBIAN_PYTHON), "-c", WRITE_LAB_BAG, str(bag), str(tmp_path / "data.json")],
        capture_output=True,
        text=True,
        check=False,
        env=env,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    return bag, ex


def _main(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """Run the CLI as the ``pushlog`` command does (errors: one line, exit 2)."""
    try:
        main(args)
        code = 0
    except SystemExit as exc:
        code = int(exc.code or 0)
    got = capsys.readouterr()
    return code, got.out, got.err


def test_a_lab_bag_ingests_without_a_topic_map(tmp_path: Path) -> None:
    bag, truth = _lab_bag(tmp_path, SAMPLES / "chair_pushes.mcap")
    with open_log(bag) as reader:
        assert not reader.metadata  # nothing of pushlog's
        found = detect_topic_map(reader)
        tm = found.topic_map
        assert tm.robot.tf == ("map", "base_link")  # through odom, as tf composes it
        assert tm.object.topic == "/chair/pose" and tm.object_name == "chair"  # not the goal
        assert tm.command == "/cmd_vel" and tm.events is None
        ex = extract(reader, tm)
    # the chain map -> odom -> base_link gives back the robot's poses in map
    assert np.array_equal(ex.robot.t_ns, truth.robot.t_ns)  # type: ignore[attr-defined]
    assert np.allclose(ex.robot.poses, truth.robot.poses, atol=1e-6)  # type: ignore[attr-defined]
    assert np.allclose(ex.object.poses, truth.object.poses, atol=1e-6)  # type: ignore[attr-defined]

    r = CliRunner().invoke(cli, ["ingest", str(bag), "--out", str(tmp_path / "trials")])
    assert r.exit_code == 0, r.output
    assert "object chair: topic /chair/pose" in r.stdout and "robot: tf map -> base_link" in (
        r.stdout
    )
    manifest = json.loads((tmp_path / "trials" / "manifest.json").read_text())
    assert manifest["logs"][0]["topics"].startswith("frame: map; robot: tf map -> base_link")
    doc = json.loads(
        CliRunner()
        .invoke(cli, ["-q", "ingest", str(bag), "--out", str(tmp_path / "t2"), "--json"])
        .stdout
    )
    assert doc["kept"] >= 3  # the sample's three configurations' pushes, segmented from data


def test_topicmap_writes_the_map_it_detected(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag, _ = _lab_bag(tmp_path, SAMPLES / "chair_pushes.mcap")
    out = tmp_path / "map.yaml"
    r = CliRunner().invoke(cli, ["topicmap", str(bag), "--out", str(out)])
    assert r.exit_code == 0, r.output
    doc = yaml.safe_load(out.read_text())
    assert doc["robot"] == {"tf": ["map", "base_link"]}
    assert doc["object"] == {"name": "chair", "topic": "/chair/pose"}
    assert doc["command"] == {"topic": "/cmd_vel"} and doc["events"] is None
    # what ingest reads back with --pipeline is the map that was detected
    with open_log(bag) as reader:
        detected = detect_topic_map(reader).topic_map
    loaded = load_topic_map(out)
    assert (loaded.frame, loaded.robot, loaded.object, loaded.command, loaded.events) == (
        detected.frame,
        detected.robot,
        detected.object,
        detected.command,
        detected.events,
    )
    code, _, err = _main(["topicmap", str(bag), "--out", str(out)], capsys)
    assert code == 2 and "--force" in err  # never over a file silently
    printed = CliRunner().invoke(cli, ["topicmap", str(bag)])
    assert printed.exit_code == 0 and yaml.safe_load(printed.stdout) == doc


def test_ambiguous_or_missing_roles_name_the_key_that_fixes_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag, _ = _lab_bag(tmp_path, SAMPLES / "chair_pushes.mcap", also=("/cart/pose",))
    with open_log(bag) as reader:
        # two object-like pose topics: the error lists both and the key that settles it
        with pytest.raises(SchemaError, match=r"/cart/pose', '/chair/pose'.*object: \{topic:"):
            detect_topic_map(reader)
        assert detect_topic_map(reader, "cart").topic_map.object.topic == "/cart/pose"
        with pytest.raises(SchemaError, match=r"pushlog topicmap .* --out map.yaml"):
            detect_topic_map(reader, "trolley")  # --object trolley: no such topic or frame
    code, _, err = _main(["-q", "ingest", str(bag), "--out", str(tmp_path / "t")], capsys)
    assert code == 2 and "Traceback" not in err and err.count("\n") == 1
    assert err.startswith(f"pushlog: error: {bag}: cannot tell which is the object's pose")
    assert not (tmp_path / "t").exists()


def test_pushlog_logs_keep_their_canonical_topics() -> None:
    """A log pushlog wrote is read in its canonical topics, never re-guessed."""
    tm = topic_map_for(None, None)
    for name in ("chair_pushes.mcap", "chair_pushes.bag", "chair_joystick.bag"):
        with open_log(SAMPLES / name) as reader:
            used, detected = topic_map_of(tm, reader)
        assert detected is None and used.object.tf == ("map", "chair")


def test_a_robot_localized_by_amcl_with_odometry_and_tf_in_odom(tmp_path: Path) -> None:
    """tf has only odom -> base_link; AMCL's pose (in map), the odometry and the object's
    pose topic (in map) are topics: the frame is map, the robot AMCL's, the object its own."""
    from pushlog.io import messages as m
    from pushlog.io.writer import TrialLogWriter

    path = tmp_path / "amcl.mcap"
    with TrialLogWriter(path) as log:
        for k in range(50):
            t = 10**18 + k * 33_333_333
            robot = (1.0 + 0.01 * k, 2.0, 0.1)
            log.write_tf(t, [("odom", "base_link", (0.01 * k, 0.0, 0.0))])
            cov = m.pose_with_covariance_stamped(log.store, t, "map", robot, np.eye(3) * 1e-4)
            log.write_message("/amcl_pose", "geometry_msgs/msg/PoseWithCovarianceStamped", t, cov)
            log.write_pose("/odom_pose", t, (0.01 * k, 0.0, 0.0), frame_id="odom")
            log.write_pose("/cart/pose", t, (2.0 + 0.01 * k, 2.0, 0.0))
            log.write_command(t, (0.3, 0.0, 0.0))
    with open_log(path) as reader:
        found = detect_topic_map(reader)
        ex = extract(reader, found.topic_map)
    tm = found.topic_map
    assert tm.frame == "map" and tm.robot.topic == "/amcl_pose"
    assert tm.object.topic == "/cart/pose" and tm.object_name == "cart"
    assert np.allclose(ex.robot.poses[-1], (1.49, 2.0, 0.1))
