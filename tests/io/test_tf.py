"""The transform buffer composes chains and interpolates as tf does."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pushlog.geometry import se2
from pushlog.io.decode import FrameSample
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.tf import TransformBuffer
from pushlog.io.topicmap import PoseSource, TopicMap
from pushlog.io.writer import TrialLogWriter

S = 1_000_000_000


def sample(t: int, parent: str, child: str, pose: np.ndarray) -> FrameSample:
    q = se2.quaternion_from_yaw(pose[2])
    return FrameSample(t, parent, child, float(pose[0]), float(pose[1]), 0.0, *map(float, q))


def map_to_odom(t_s: float) -> np.ndarray:
    return np.array([0.1 * t_s, -0.05 * t_s, 0.02 * t_s])


def odom_to_base(t_s: float) -> np.ndarray:
    return np.array([1.0 + 0.3 * t_s, 0.5, 0.4 + 0.1 * t_s])


def test_chain_composition_with_interpolation() -> None:
    buf = TransformBuffer()
    for k in range(11):  # map -> odom at 1 Hz (slow localisation), linear in time
        buf.add(sample(k * S, "map", "odom", map_to_odom(k)))
    for k in range(301):  # odom -> base_link at 30 Hz
        buf.add(sample(k * S // 30, "odom", "base_link", odom_to_base(k / 30)))
    buf.add(sample(0, "base_link", "camera", np.array([0.2, 0.0, 0.0])), static=True)
    chain = buf.chain("map", "camera")
    assert chain is not None
    assert [(e.parent, e.child, fwd) for e, fwd in chain] == [
        ("map", "odom", True),
        ("odom", "base_link", True),
        ("base_link", "camera", True),
    ]
    t_query = np.array([int(0.5 * S), int(3.25 * S), int(9.9 * S)])
    tf, valid = buf.lookup(chain, t_query)
    assert valid.all()
    for i, t in enumerate(t_query / S):
        want = se2.compose(se2.compose(map_to_odom(t), odom_to_base(t)), np.array([0.2, 0.0, 0.0]))
        assert np.allclose(tf.planar()[i], want, atol=1e-6)
    # inverse direction, and outside the span is flagged
    back = buf.chain("camera", "map")
    assert back is not None
    tf2, _ = buf.lookup(back, t_query)
    assert np.allclose(se2.compose(tf.planar(), tf2.planar()), 0.0, atol=1e-6)
    _, valid = buf.lookup(chain, np.array([11 * S]))
    assert not valid.any()
    assert buf.chain("map", "nowhere") is None


def test_pose_topic_in_odom_is_composed_into_map(tmp_path: Path) -> None:
    path = tmp_path / "odom.bag"
    truth = []
    with TrialLogWriter(path) as log:
        for k in range(90):
            t = 5 * S + k * S // 30
            ts = k / 30
            if k % 10 == 0:
                log.write_tf(t, [("map", "odom", map_to_odom(ts))])
            log.write_tf(t, [("odom", "base_link", odom_to_base(ts))])
            log.write_command(t, (0.3, 0.0, 0.1))
            chair_in_odom = np.array([2.0, 1.0 + 0.01 * k, 0.3])
            log.write_pose("/chair/pose", t, chair_in_odom, frame_id="odom")
            truth.append(se2.compose(map_to_odom(ts), chair_in_odom))
    with open_log(path) as reader:
        ex = extract(reader, TopicMap(object=PoseSource(topic="/chair/pose")))
    # the last 9 poses come after the last map->odom update: tf does not extrapolate
    assert ex.dropped_samples["object"] == 9
    assert np.allclose(ex.object.poses, np.array(truth)[:81], atol=1e-6)
    assert ex.robot.poses.shape == (81, 3)
