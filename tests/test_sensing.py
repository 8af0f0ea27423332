"""Real-robot sensing: simulated tags and localization, ingest through tf, the tracker."""

from __future__ import annotations

import math
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.score import score_log
from pushlog.errors import TransformError
from pushlog.geometry import se2
from pushlog.io import topics
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap, load_topic_map
from pushlog.io.typestores import ALVAR_MARKERS_MSGTYPE, ros1_typestore
from pushlog.io.writer import LogFormat, TrialLogWriter
from pushlog.models import OBJECTS, ROBOT
from pushlog.sim import sensing
from pushlog.stages.segment import FINAL_ESTIMATED, unusable
from pushlog.stages.tracker import Contact, Track, TrackerParams, track
from pushlog.types import EventKind, PoseTrack
from pushlog.types.log import Timeline
from tests.conftest import record_cmd

PIPELINES = Path(__file__).resolve().parent.parent / "pipelines"


def test_tracker_bridges_a_gap_marks_it_and_gates_an_outlier() -> None:
    rng = np.random.default_rng(1)
    grid = (np.arange(0, 8, 1 / 30) * 1e9).astype(np.int64)

    def truth(t: np.ndarray) -> np.ndarray:
        s = t * 1e-9
        return np.column_stack([0.3 * s, 0.2 * np.sin(0.5 * s), 0.1 * s])

    tm = (np.arange(0, 8, 1 / 15) * 1e9).astype(np.int64)
    tm = tm[~((tm > 3e9) & (tm < 4e9)) & ~((tm > 5.5e9) & (tm < 7.0e9))]  # 1 s and 1.5 s gaps
    z = truth(tm) + rng.normal(0.0, [0.01, 0.01, math.radians(1.0)], (tm.size, 3))
    z[10] += [0.4, 0.0, 0.0]  # an outlier
    tr = track(tm, z, grid, TrackerParams(max_gap_s=1.2))
    assert tr.rejected == 1 and tr.rejected_t_ns.tolist() == [int(tm[10])]
    err = np.hypot(*(tr.poses[:, :2] - truth(grid)[:, :2]).T)
    in_gap = (grid > 3.1e9) & (grid < 3.9e9)
    assert tr.estimated[in_gap].all() and not tr.estimated[(grid > 1e9) & (grid < 2e9)].any()
    assert tr.valid[in_gap].all() and err[in_gap].max() < 0.05
    assert not tr.valid[(grid > 5.7e9) & (grid < 6.8e9)].any()  # longer than max_gap_s
    assert np.median(err[tr.valid & ~tr.estimated]) < 0.01


def _push_scene() -> tuple[np.ndarray, np.ndarray, np.ndarray, Contact]:
    """The robot drives at 0.3 m/s from 1 s and meets the resting chair at 2 s: stamps,
    true robot and chair poses, and the tracker's contact geometry."""
    t = np.arange(0, 6, 1 / 30)
    grid = (t * 1e9).astype(np.int64)
    outline = np.asarray(OBJECTS["chair"].outline_between(*ROBOT.heights))
    ahead = ROBOT.front - float(outline[:, 0].min())  # the chair's centre when touching
    rx = np.where(t < 1.0, 0.0, 0.3 * (t - 1.0))
    ox = np.maximum(0.3 + ahead, rx + ahead)
    robot = np.column_stack([rx, np.zeros_like(t), np.zeros_like(t)])
    obj = np.column_stack([ox, np.zeros_like(t), np.zeros_like(t)])
    track_ = PoseTrack("map", "base_link", grid, robot)
    return grid, robot, obj, Contact(np.asarray(ROBOT.footprint), outline, track_)


def test_a_push_in_a_gap_is_bridged_where_the_robot_meets_the_object() -> None:
    grid, _, obj, contact = _push_scene()
    rng = np.random.default_rng(3)
    tm = grid[::2]
    tm = tm[~((tm > 1.6e9) & (tm < 2.6e9))]  # unseen from 0.4 s before the robot arrives
    z = obj[np.searchsorted(grid, tm)] + rng.normal(0, [0.01, 0.01, 0.017], (tm.size, 3))
    p = TrackerParams(max_gap_s=1.2)
    plain, touched = track(tm, z, grid, p), track(tm, z, grid, p, contact)
    gap = (grid > 1.6e9) & (grid < 2.6e9)

    def worst(tr: Track) -> float:
        return float(np.hypot(*(tr.poses[gap, :2] - obj[gap, :2]).T).max())

    # a constant-velocity smoother starts the chair moving early (the cubic's corner error)
    assert worst(plain) > 0.045 and worst(touched) < 0.035
    assert touched.touched is not None and plain.touched is None
    assert not touched.touched[grid < 1.5e9].any()  # the robot is still 0.3 m away
    assert touched.touched[(grid > 2.0e9) & (grid < 2.1e9)].all()  # it meets the chair


def test_an_object_that_something_else_shoves_is_followed() -> None:
    # someone shoves the chair to 0.5 m/s in 0.2 s, 5 m from the robot: neither the quiet
    # model of an untouched object nor the gate may lose it (before the rewind to the last
    # accepted detection, the plain filter lost it for 26 detections with seed 5)
    grid, robot, _, contact = _push_scene()
    t = grid * 1e-9
    v = np.clip((t - 2.0) / 0.2, 0.0, 1.0) * 0.5
    obj = np.column_stack([5.0 + np.cumsum(v) / 30, np.zeros_like(t), np.zeros_like(t)])
    still = replace(contact, robot=PoseTrack("map", "base_link", grid, robot * 0.0))
    for seed in (3, 4, 5, 6):
        rng = np.random.default_rng(seed)
        tm = grid[::2]
        z = obj[::2] + rng.normal(0, [0.01, 0.01, 0.017], (tm.size, 3))
        for c in (None, still):
            tr = track(tm, z, grid, TrackerParams(), c)
            assert tr.rejected <= 1, (seed, c is None)
            assert float(np.hypot(*(tr.poses[:, :2] - obj[:, :2]).T).max()) < 0.04


def _timeline(n: int, estimated: np.ndarray) -> Timeline:
    z = np.zeros((n, 3))
    return Timeline(np.arange(n, dtype=np.int64), z, z, z, np.ones(n, dtype=bool), estimated, None)


def test_a_final_pose_from_tracker_estimates_only_is_not_a_trial() -> None:
    est = np.zeros(40, dtype=bool)
    assert unusable(_timeline(40, est), 0, 39) == ""
    est[25:] = True
    assert unusable(_timeline(40, est), 0, 39) == FINAL_ESTIMATED
    est[35] = False  # one detection near the end is enough
    assert unusable(_timeline(40, est), 0, 39) == ""


def _write_tag_log(path: Path, *, with_camera: bool) -> tuple[np.ndarray, np.ndarray]:
    """Write exact (noise-free) tag detections of a known object pose; return truth."""
    model = OBJECTS["chair"]
    robot, obj = np.array([1.0, 2.0, 0.3]), np.array([1.9, 2.35, 1.1])
    exact = sensing.SensingParams(
        "tags", tag_sigma_base=0.0, tag_sigma_per_m=0.0, tag_sigma_rot_deg=0.0, tag_dropout=0.0
    )
    link = sensing.camera_link_in_base(ROBOT)
    with TrialLogWriter(path, LogFormat.MCAP) as log:
        if with_camera:
            log.write_tf3(
                0,
                [
                    (topics.BASE_FRAME, sensing.CAMERA_LINK, tuple(link.t), link.quat()),
                    (
                        sensing.CAMERA_LINK,
                        sensing.CAMERA_OPTICAL,
                        (0.0, 0.0, 0.0),
                        sensing.optical_in_link().quat(),
                    ),
                ],
                static=True,
            )
        for k in range(10):
            t = 1_000_000_000 + k * 100_000_000
            log.write_tf(t, [(topics.MAP_FRAME, "odom", (0.1, -0.2, 0.05))])
            odom_base = se2.compose(se2.inverse(np.array([0.1, -0.2, 0.05])), robot)
            log.write_tf(t, [("odom", topics.BASE_FRAME, odom_base)])
            seen = sensing.detect_tags(t, robot, obj, model, ROBOT, exact, np.random.default_rng())
            assert seen, "the test pose must show the camera a tag"
            log.write_tf3(
                t,
                [
                    (
                        sensing.CAMERA_OPTICAL,
                        sensing.tag_frame(d.tag),
                        tuple(d.pose.t),
                        d.pose.quat(),
                    )
                    for d in seen
                ],
            )
            log.write_command(t, (0.0, 0.0, 0.0))
    return robot, obj


def test_known_tag_poses_give_the_object_pose_through_tf(tmp_path: Path) -> None:
    robot, obj = _write_tag_log(tmp_path / "tags.mcap", with_camera=True)
    with open_log(tmp_path / "tags.mcap") as reader:
        ex = extract(reader, TopicMap.sensed("chair"))
    assert ex.detections and len(ex.object) >= 10
    assert np.allclose(ex.object.poses[:, :2], obj[:2], atol=1e-6)
    assert np.allclose(ex.object.poses[:, 2], obj[2], atol=1e-6)
    assert np.allclose(ex.robot.poses, robot, atol=1e-6)


def test_a_chain_that_never_connects_is_a_clear_error(tmp_path: Path) -> None:
    _write_tag_log(tmp_path / "nocam.mcap", with_camera=False)
    with (
        open_log(tmp_path / "nocam.mcap") as reader,
        pytest.raises(TransformError, match="no transform chain from 'map' to 'tag36h11:"),
    ):
        extract(reader, TopicMap.sensed("chair"))


@pytest.fixture(scope="module")
def tags_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tags") / "chair_tags.bag"
    subprocess.run(
        record_cmd(out, "--sensing", "tags"),
        check=True,
        capture_output=True,
    )
    return out


def test_a_ros1_bag_with_a_custom_marker_type_ingests(tags_bag: Path) -> None:
    assert ALVAR_MARKERS_MSGTYPE not in ros1_typestore().types  # read from the bag itself
    tm = load_topic_map(PIPELINES / "real-ros1-tags.yaml")
    with open_log(tags_bag) as reader:
        assert reader.topics["/ar_pose_marker"].msgtype == ALVAR_MARKERS_MSGTYPE
        assert topics.object_pose_topic("chair") not in reader.topics  # no true pose on tf
    ds = ingest([tags_bag], tm, IngestParams())
    assert len(ds.trials) >= 10
    assert ds.obj is not None and ds.obj.name == "chair"


def test_tag_estimates_score_within_the_targets(tags_bag: Path) -> None:
    tm = load_topic_map(PIPELINES / "real-ros1-tags.yaml")
    sc = score_log(tags_bag, tm, sensing.ground_truth_topic("chair"), sensing.GROUND_TRUTH_ROBOT)
    pos, yaw = sc.observed.median()
    assert pos <= 0.02 and math.degrees(yaw) <= 2.0
    assert sc.detections.median()[0] > pos  # the tracker improves on raw detections
    # remove every detection for 1 s while the object moves in a push: the gap is bridged
    with open_log(tags_bag) as reader:
        events = extract(reader, tm).events
    starts = [e.t_ns for e in events if e.kind == EventKind.PUSH_START]
    mid = starts[3] + 300_000_000
    holed = score_log(
        tags_bag,
        replace(tm, tracker=TrackerParams(max_gap_s=1.5)),
        sensing.ground_truth_topic("chair"),
        sensing.GROUND_TRUTH_ROBOT,
        holes=((mid, mid + 1_000_000_000),),
    )
    assert holed.bridged.position.size >= 25  # 1 s at 30 Hz, less what the gate cuts
    assert holed.bridged.max()[0] < 0.05
