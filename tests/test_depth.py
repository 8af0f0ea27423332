"""Depth point clouds: rendered clouds, PointCloud2 in all formats, registration, ingest."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlog.apps.ingest import IngestParams, extract_log, ingest
from pushlog.apps.score import score_log
from pushlog.errors import ConfigError, SchemaError
from pushlog.geometry import se2
from pushlog.io.decode import CloudSample
from pushlog.io.messages import point_cloud2
from pushlog.io.reader import open_log
from pushlog.io.topicmap import CloudSource, PoseSource, TopicMap, load_topic_map
from pushlog.io.typestores import ros2_typestore
from pushlog.io.writer import LogFormat, TrialLogWriter
from pushlog.models import OBJECTS, ROBOT
from pushlog.sim import sensing
from pushlog.sim.world import World, WorldParams
from pushlog.stages.registration import (
    ModelCloud,
    Registrar,
    RegistrationParams,
    model_mesh_of,
)
from tests.conftest import record_cmd

PIPELINES = Path(__file__).resolve().parent.parent / "pipelines"
OBJECTS_DIR = Path(__file__).resolve().parent.parent / "datasets" / "objects"


def _registrar(name: str = "chair") -> Registrar:
    p = RegistrationParams()
    return Registrar(ModelCloud.of_mesh(model_mesh_of(OBJECTS[name]), p), p)


def _view(world: World, obj: np.ndarray, robot: np.ndarray, seed: int = 0) -> np.ndarray:
    """Return a rendered, noisy cloud of the world's object in the map frame."""
    world.place_object(obj)
    world.place_robot(sensing.PARKED)  # the robot's own body is not rendered (self filter)
    cam = sensing.DepthCamera(world.cid, ROBOT, sensing.SensingParams("depth"))
    pts = cam.points(robot, np.random.default_rng(seed))
    return sensing.cloud_in_map(pts, robot, ROBOT)


def _camera(robot: np.ndarray) -> np.ndarray:
    return sensing.cloud_in_map(np.zeros((1, 3)), robot, ROBOT)[0]


def _err(pose: np.ndarray, truth: np.ndarray) -> tuple[float, float]:
    d = pose - truth
    return math.hypot(d[0], d[1]), math.degrees(abs(float(se2.wrap(d[2]))))


def test_the_renderer_reconstructs_the_floor_exactly() -> None:
    world = World(WorldParams(object_name="chair"))
    try:
        world.place_object(np.array([5.0, 5.0, 0.0]))  # out of view: only the floor
        robot = np.array([0.0, 0.0, 0.3])
        cam = sensing.DepthCamera(
            world.cid, ROBOT, sensing.SensingParams("depth", depth_sigma_per_m2=0.0)
        )
        pts = sensing.cloud_in_map(cam.points(robot, np.random.default_rng(0)), robot, ROBOT)
    finally:
        world.close()
    assert len(pts) > 2000
    assert np.abs(pts[:, 2]).max() < 1e-4  # every point on the floor plane, z = 0
    rng_m = np.linalg.norm(pts - _camera(robot), axis=1)
    assert rng_m.min() >= ROBOT.camera_range[0] and rng_m.max() <= ROBOT.camera_range[1]


@pytest.mark.parametrize(
    ("obj", "robot"),
    [
        ((0.0, 0.0, 0.3), (-1.6, 0.2, 0.1)),  # seen from behind the backrest
        ((0.5, -0.3, 2.5), (1.8, 0.4, -2.9)),  # seen from the front
        ((0.2, 0.1, -1.2), (0.9, 1.5, -2.1)),  # from the side, 1.6 m
    ],
)
def test_known_cloud_poses_are_recovered(
    obj: tuple[float, float, float], robot: tuple[float, float, float]
) -> None:
    world = World(WorldParams(object_name="chair"))
    try:
        truth = np.array(obj)
        r = np.array(robot)
        cloud = _view(world, truth, r)
    finally:
        world.close()
    reg = _registrar()
    outline = np.asarray(ROBOT.footprint)
    glob = reg.register(cloud, _camera(r), None, r, outline)
    assert glob.ok, glob.reason
    pos, yaw = _err(glob.pose, truth)
    assert pos < 0.02 and yaw < 2.0
    start = se2.compose(truth, np.array([0.06, -0.05, math.radians(10.0)]))
    tracked = reg.register(cloud, _camera(r), start, r, outline)
    assert tracked.ok and tracked.method == "prior"
    pos, yaw = _err(tracked.pose, truth)
    assert pos < 0.02 and yaw < 2.0


def test_a_bad_fit_is_rejected() -> None:
    world = World(WorldParams(object_name="cart"))  # a cart is not a chair
    try:
        robot = np.array([-1.6, 0.0, 0.0])
        cart = _view(world, np.zeros(3), robot)
        world.place_object(np.array([6.0, 6.0, 0.0]))
        floor = _view(world, np.array([6.0, 6.0, 0.0]), robot)
    finally:
        world.close()
    reg = _registrar("chair")
    fit = reg.register(cart, _camera(robot))
    assert not fit.ok and fit.reason
    empty = reg.register(floor, _camera(robot))
    assert not empty.ok and empty.reason == "too few points"


def test_a_fit_standing_in_seen_free_space_is_rejected() -> None:
    """A chair turned 180° fits the visible backrest but stands where the floor was seen."""
    world = World(WorldParams(object_name="chair"))
    try:
        truth = np.array([0.0, 0.0, 0.0])
        robot = np.array([-1.5, 0.0, 0.0])
        cloud = _view(world, truth, robot)
    finally:
        world.close()
    reg = _registrar()
    good = reg.register(cloud, _camera(robot), truth)
    src = reg._cloud(reg.segment(cloud, truth)).voxel_down_sample(0.02)
    cam = _camera(robot)
    pose, full, _ = reg._icp(src, np.array([-0.42, 0.0, math.pi]), cam, ((0.08, True),))
    flipped = reg._check(src, cloud, pose, full, cam, "prior")
    assert good.ok and good.violation < 0.1
    assert flipped.violation > RegistrationParams().max_violation


@pytest.mark.parametrize("fmt", [LogFormat.MCAP, LogFormat.ROS1, LogFormat.ROS2])
def test_pointcloud2_round_trips_in_every_format(tmp_path: Path, fmt: LogFormat) -> None:
    pts = np.random.default_rng(0).uniform(-2, 2, (500, 3)).astype(np.float32)
    suffix = {LogFormat.MCAP: ".mcap", LogFormat.ROS1: ".bag", LogFormat.ROS2: ""}[fmt]
    path = tmp_path / f"cloud{suffix}"
    with TrialLogWriter(path, fmt) as log:
        for k in range(3):
            msg = point_cloud2(log.store, 10**9 * (k + 1), "camera_optical", pts[k:])
            log.write_message(sensing.DEPTH_TOPIC, "sensor_msgs/msg/PointCloud2", 10**9, msg)
    with open_log(path) as reader:
        got = [s for _, ss in reader.samples([sensing.DEPTH_TOPIC]) for s in ss]
    assert [type(s) for s in got] == [CloudSample] * 3
    assert got[0].frame == "camera_optical" and got[1].t_ns == 2 * 10**9
    assert np.array_equal(got[2].points, pts[2:].astype(np.float64))


def test_a_cloud_with_extra_fields_padding_and_nans_decodes() -> None:
    from pushlog.io.decode import samples_from_object

    store = ros2_typestore()
    t = store.types
    n = 4
    # x y z as float64 at offsets 0, 8, 16, an rgb float32 at 24, padding to 32 bytes
    data = np.zeros(
        n, dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("rgb", "<f4"), ("_", "V4")]
    )
    data["x"], data["y"], data["z"] = [1, 2, np.nan, 4], [5, 6, 7, 8], [9, 10, 11, 12]
    fields = [
        t["sensor_msgs/msg/PointField"](name=c, offset=8 * k, datatype=8, count=1)
        for k, c in enumerate("xyz")
    ] + [t["sensor_msgs/msg/PointField"](name="rgb", offset=24, datatype=7, count=1)]
    msg = point_cloud2(store, 5, "cam", np.zeros((0, 3)))
    msg.fields, msg.point_step, msg.width, msg.row_step = fields, 32, n, 32 * n
    msg.data = np.frombuffer(data.tobytes(), dtype=np.uint8)
    (s,) = samples_from_object("sensor_msgs/msg/PointCloud2", msg, 0, "/c")
    assert isinstance(s, CloudSample)
    assert s.points.tolist() == [[1, 5, 9], [2, 6, 10], [4, 8, 12]]  # the NaN point dropped


@pytest.fixture(scope="module")
def depth_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("depth") / "chair_depth.mcap"
    subprocess.run(
        [*record_cmd(out, "--sensing", "depth")[:-2], "--configs", "2", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return out


def test_a_depth_log_has_clouds_and_no_true_object_pose(depth_log: Path) -> None:
    with open_log(depth_log) as reader:
        assert reader.topics[sensing.DEPTH_TOPIC].msgtype == "sensor_msgs/msg/PointCloud2"
        assert "/chair/pose" not in reader.topics
        ex = extract_log(reader, TopicMap.depth("chair"))
    assert ex.detections
    assert len(ex.object) >= 0.9 * ex.dropped_samples["object_clouds_unfit"] + 20
    with open_log(depth_log) as reader:  # registration is deterministic
        again = extract_log(reader, TopicMap.depth("chair"))
    assert np.array_equal(again.object.poses, ex.object.poses)


def test_depth_estimates_score_within_the_targets(depth_log: Path) -> None:
    tm = load_topic_map(PIPELINES / "real-ros2-depth.yaml")
    assert tm.object.cloud is not None and tm.object.cloud.model.endswith("chair.ply")
    sc = score_log(depth_log, tm, sensing.ground_truth_topic("chair"), sensing.GROUND_TRUTH_ROBOT)
    pos, yaw = sc.observed.median()
    assert pos <= 0.03 and math.degrees(yaw) <= 3.0
    ds = ingest([depth_log], tm, IngestParams())
    assert len(ds.trials) + len(ds.dropped) == 4 and len(ds.trials) >= 3  # 2 configs × 2


def test_the_model_file_and_bad_cloud_settings_are_clear_errors(
    depth_log: Path, tmp_path: Path
) -> None:
    missing = TopicMap(
        object_name="chair",
        object=PoseSource(cloud=CloudSource("/camera/depth/points", str(tmp_path / "no.ply"))),
    )
    with open_log(depth_log) as reader, pytest.raises(ConfigError, match="model mesh not found"):
        extract_log(reader, missing)
    wrong_topic = TopicMap(object_name="chair", object=PoseSource(cloud=CloudSource("/nope")))
    with open_log(depth_log) as reader, pytest.raises(SchemaError, match="/nope"):
        extract_log(reader, wrong_topic)
    bad = tmp_path / "tm.yaml"
    bad.write_text("object: {name: chair, cloud: {topic: /camera/depth/points, voxl: 0.02}}\n")
    with pytest.raises(ConfigError, match="unknown settings"):
        load_topic_map(bad)
    r = subprocess.run(
        [sys.executable, "-m", "pushlog.cli", "info", str(depth_log), "--pipeline", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "voxl" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_shipped_mesh_is_the_built_in_model() -> None:
    from pushlog.stages.registration import load_model_mesh

    for name, model in OBJECTS.items():
        mesh = load_model_mesh(OBJECTS_DIR / f"{name}.ply")
        built = model_mesh_of(model)
        assert np.allclose(np.asarray(mesh.vertices), np.asarray(built.vertices), atol=1e-6)


def test_heading_spikes_are_found_and_turning_is_not() -> None:
    from pushlog.stages.registration import heading_spikes

    th = np.radians(np.arange(0, 200, 10.0))  # turning steadily, 10° per fit
    poses = np.column_stack([np.zeros(th.size), np.zeros(th.size), th])
    assert not heading_spikes(poses).any()
    poses[5, 2] += math.pi / 2  # a 90° fit
    poses[12:14, 2] += math.pi  # two flipped fits in a row
    assert np.flatnonzero(heading_spikes(poses)).tolist() == [5, 12, 13]


def test_clouds_are_thinned_and_rate_limited_at_reading(tmp_path: Path) -> None:
    from pushlog.io.extract import scan, thin

    dense = np.repeat(np.array([[0.0, 0.0, 1.0], [0.5, 0.0, 1.0]]), 50, axis=0)
    dense += np.random.default_rng(0).uniform(0.0, 0.004, dense.shape)  # within 1 cm cells
    assert thin(dense, 0.01).shape == (2, 3) and thin(dense, 0.01).dtype == np.float32
    path = tmp_path / "fast.mcap"
    with TrialLogWriter(path, LogFormat.MCAP) as log:
        for k in range(30):  # 30 Hz for 1 s
            msg = point_cloud2(log.store, 10**9 + k * 33_333_333, "camera_optical", dense)
            log.write_message(sensing.DEPTH_TOPIC, "sensor_msgs/msg/PointCloud2", 10**9, msg)
    with open_log(path) as reader:
        sc = scan(reader, TopicMap.depth("chair"), strict=False)
    assert len(sc.clouds) == 5  # the default max_rate_hz
    assert all(len(c.points) == 2 for c in sc.clouds)
