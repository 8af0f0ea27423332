"""The planner: conservative collision checks, achievable plans, statuses, plan files."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from rosbags.highlevel import AnyReader

from pushlog.errors import ConfigError, PushlogError
from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.io.store.library import require_kept, save_library
from pushlog.io.store.plan import read_plan, write_plan
from pushlog.io.typestores import ros2_typestore
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.index import sigma_points
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import World, polygon_at
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Plan, Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def exact_object_free(world: World, lib: Library, pose: np.ndarray) -> bool:
    return world.exact_free(polygon_at(lib.object_footprint, pose))


@pytest.mark.parametrize("which", ["object", "robot"])
def test_raster_check_never_calls_a_collision_free(library: Library, which: str) -> None:
    world = load_world(MAPS / "cluttered_room.yaml")
    outline = library.object_footprint if which == "object" else library.robot_footprint
    fp = Footprint.of(outline)
    rng = np.random.default_rng(3)
    poses = np.column_stack(
        [
            rng.uniform(-0.5, 15.5, 4000),
            rng.uniform(-0.5, 15.5, 4000),
            rng.uniform(-np.pi, np.pi, 4000),
        ]
    )
    ours = Checker(world.grid).free(fp, poses)
    exact = np.array([world.exact_free(polygon_at(outline, p)) for p in poses])
    assert not np.any(ours & ~exact), "a colliding pose was reported free"
    # and it is not uselessly conservative: most exactly-free poses are found free
    assert ours.sum() >= 0.7 * exact.sum()


def test_sigma_points() -> None:
    cov = np.diag([0.01, 0.04, 0.09])
    pts = sigma_points(np.array([1.0, 2.0, 0.5]), cov, 3.0)
    assert pts.shape == (7, 3)
    assert np.allclose(pts[0], [1.0, 2.0, 0.5])
    assert np.allclose(pts[1], [1.3, 2.0, 0.5]) and np.allclose(pts[5], [1.0, 1.4, 0.5])


def replay_is_free(world: World, lib: Library, result: Plan, zeta: float = 3.0) -> None:
    by_id = {s.sequence_id: s for s in lib.sequences}
    for step in result.steps:
        s = by_id[step.sequence_id]
        q = s.sequence
        for k in q.keyframes:
            obj = se2.compose(step.start, q.object_in_start[k])
            rob = se2.compose(obj, q.robot_in_object[k])
            assert world.exact_free(polygon_at(lib.object_footprint, obj)), (
                f"step {step.index}: object keyframe {k} collides"
            )
            assert world.exact_free(polygon_at(lib.robot_footprint, rob)), (
                f"step {step.index}: robot keyframe {k} collides"
            )
        for chi in sigma_points(s.stats.mean, s.stats.covariance, zeta):
            assert exact_object_free(world, lib, se2.compose(step.start, chi)), (
                f"step {step.index}: a sigma point collides"
            )
        obj_at_rest = polygon_at(lib.object_footprint, step.start)
        for r in step.approach:
            robot = polygon_at(lib.robot_footprint, r)
            assert world.exact_free(robot), f"step {step.index}: approach pose {r} collides"
        assert np.allclose(step.approach[-1], step.robot_start)
        inner = step.approach[1:-1]
        assert all(not polygon_at(lib.robot_footprint, r).intersects(obj_at_rest) for r in inner)
    last = result.steps[-1].expected
    assert math.hypot(*(last[:2] - result.goal[:2])) <= 0.2
    assert abs(float(se2.wrap(last[2] - result.goal[2]))) <= math.pi / 9


@pytest.mark.parametrize(
    "map_name", ["small_room.yaml", "cluttered_room.yaml", "ros/cluttered_room.yaml"]
)
def test_plans_are_achievable_on_exact_geometry(library: Library, map_name: str) -> None:
    world = load_world(MAPS / map_name)
    scene = load_world(MAPS / "cluttered_room.yaml") if map_name.startswith("ros/") else world
    start, goal = (
        ((1.2, 1.2, 0.0), (4.2, 2.2, 1.2))
        if map_name == "small_room.yaml"
        else ((1.5, 1.5, 0.0), (5.0, 5.0, 1.5))
    )
    result = plan(
        world,
        library,
        start,
        goal,
        PlanParams(time_limit_s=60),
        seed=1,
        robot_start=(0.5, 0.5, 0.0),
    )
    assert result.status is Status.EXACT, result.message
    assert len(result.steps) >= 2
    replay_is_free(scene, library, result)


def test_object_level_plan_is_deterministic(library: Library) -> None:
    world = load_world(MAPS / "small_room.yaml")
    a = plan(
        world, library, (1.2, 1.2, 0.0), (4.2, 2.2, 1.2), PlanParams(), seed=7, reposition=False
    )
    b = plan(
        world, library, (1.2, 1.2, 0.0), (4.2, 2.2, 1.2), PlanParams(), seed=7, reposition=False
    )
    c = plan(
        world, library, (1.2, 1.2, 0.0), (4.2, 2.2, 1.2), PlanParams(), seed=8, reposition=False
    )
    assert [s.sequence_id for s in a.steps] == [s.sequence_id for s in b.steps]
    assert all(
        np.array_equal(x.expected, y.expected) for x, y in zip(a.steps, b.steps, strict=True)
    )
    assert a.nodes == b.nodes and (
        a.nodes != c.nodes or [s.sequence_id for s in a.steps] != [s.sequence_id for s in c.steps]
    )


def test_statuses(library: Library) -> None:
    world = load_world(MAPS / "small_room.yaml")
    p = PlanParams()
    inside_table = (3.0, 4.5, 0.0)
    assert (
        plan(world, library, inside_table, (4.0, 2.0, 0.0), p, reposition=False).status
        is Status.INVALID_START
    )
    r = plan(world, library, (1.2, 1.2, 0.0), (9.0, 2.0, 0.0), p, reposition=False)
    assert r.status is Status.INVALID_GOAL and "outside the map" in r.message
    assert (
        plan(world, library, (1.2, 1.2, 0.0), (3.0, 4.5, 0.0), p, reposition=False).status
        is Status.INVALID_GOAL
    )
    r = plan(
        world,
        library,
        (1.2, 1.2, 0.0),
        (4.8, 4.8, 3.0),
        dataclasses.replace(p, node_cap=3),
        reposition=False,
    )
    assert r.status is Status.NO_PLAN and "node cap of 3" in r.message and not r.hemmed_in
    r = plan(
        world,
        library,
        (1.2, 1.2, 0.0),
        (4.8, 4.8, 3.0),
        dataclasses.replace(p, time_limit_s=0.0),
        reposition=False,
    )
    assert r.status is Status.TIMEOUT


def test_empty_and_unreliable_libraries(library: Library) -> None:
    with pytest.raises(PushlogError, match="the library is empty"):
        require_kept(dataclasses.replace(library, sequences=()), "libs/x")
    dropped = tuple(dataclasses.replace(s, kept=False) for s in library.sequences)
    with pytest.raises(PushlogError, match="none of the library's 10 sequences passed"):
        require_kept(dataclasses.replace(library, sequences=dropped), "libs/x")


def test_bad_scene_files(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("size: [10, 10]\nobstacles:\n  - triangle: {center: [1, 1]}\n")
    with pytest.raises(ConfigError, match="unknown obstacle kind 'triangle'"):
        load_world(bad)
    bad.write_text(
        "size: [10, 10]\nobstacles:\n  - polygon: {points: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n"
    )
    with pytest.raises(ConfigError, match="self-intersecting"):
        load_world(bad)
    bad.write_text("obstacles: []\n")
    with pytest.raises(ConfigError, match="needs 'size"):
        load_world(bad)


def test_scene_and_ros_map_agree() -> None:
    scene = load_world(MAPS / "cluttered_room.yaml")
    ros = load_world(MAPS / "ros" / "cluttered_room.yaml")
    assert (scene.width, scene.height) == (ros.width, ros.height) == (15.0, 15.0)
    assert ros.grid.resolution == 0.05
    for p in [(7.5, 7.5), (3.0, 3.0), (12.5, 10.8)]:  # round table, desk, the cart
        assert ros.grid.clearance(np.array([p]))[0] < 0.0 + 0.1
    assert scene.exact_free(shapely.Point(1.5, 1.5).buffer(0.2))


def test_plan_file_round_trip(library: Library, tmp_path: Path) -> None:
    world = load_world(MAPS / "small_room.yaml")
    result = plan(
        world,
        library,
        (1.2, 1.2, 0.0),
        (4.2, 2.2, 1.2),
        PlanParams(),
        seed=2,
        robot_start=(0.5, 0.5, 0.0),
    )
    assert result.status is Status.EXACT
    out = tmp_path / "plan.mcap"
    write_plan(out, result, library, world, {"map": "small_room.yaml"}, tree=True)
    back = read_plan(out)
    assert back.metadata["status"] == "EXACT" and back.metadata["pushes"] == len(result.steps)
    by_id = {s.sequence_id: s for s in library.sequences}
    for a, b in zip(result.steps, back.steps, strict=True):
        assert a.sequence_id == b.sequence_id
        assert np.allclose(a.start, b.start) and np.allclose(a.expected, b.expected)
        assert np.allclose(a.covariance, b.covariance) and np.allclose(a.approach, b.approach)
        assert np.allclose(b.commands, by_id[a.sequence_id].sequence.command)
    with AnyReader([out], default_typestore=ros2_typestore()) as reader:
        topics = {c.topic for c in reader.connections}
    assert {
        "/pushlog/plan",
        "/map",
        "/pushlog/plan/markers",
        "/pushlog/plan/approach",
        "/cmd_vel",
        "/tf",
        "/pushlog/plan/tree",
    } <= topics
    # the tree as Foxglove's own reader decodes it: one LINE_LIST (5 in
    # visualization_msgs/Marker.msg) in the map frame, a segment parent → child per node
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with out.open("rb") as f:
        decoded = [
            msg
            for _, _, _, msg in make_reader(
                f, decoder_factories=[DecoderFactory()]
            ).iter_decoded_messages(topics=["/pushlog/plan/tree"])
        ]
    assert len(decoded) == 1 and len(decoded[0].markers) == 1
    marker = decoded[0].markers[0]
    assert (marker.ns, marker.id, marker.type, marker.action) == ("tree", 0, 5, 0)
    assert marker.header.frame_id == "map"
    assert marker.scale.x > 0.0 and marker.color.a > 0.0
    q = marker.pose.orientation  # a valid quaternion: the identity, not all zeros
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    o = marker.pose.position  # the points are in the map frame itself: no offset
    assert (o.x, o.y, o.z) == (0.0, 0.0, 0.0)
    want = [
        xy
        for k, c in enumerate(result.tree_parent)
        if c >= 0
        for xy in (result.tree_poses[c, :2], result.tree_poses[k, :2])
    ]
    assert len(want) == 2 * (result.nodes - 1) > 0  # the root alone has no parent
    got = np.array([(q.x, q.y, q.z) for q in marker.points])
    np.testing.assert_allclose(got[:, :2], np.array(want), atol=1e-12)
    assert not got[:, 2].any()


def test_cli_plan_json_exit_codes_and_determinism(library: Library, tmp_path: Path) -> None:
    lib_dir = tmp_path / "lib"
    save_library(library, lib_dir)
    base = [
        sys.executable,
        "-m",
        "pushlog.cli",
        "plan",
        "--library",
        str(lib_dir),
        "--map",
        str(MAPS / "small_room.yaml"),
        "--start",
        "1.2",
        "1.2",
        "0",
        "--seed",
        "4",
        "--json",
    ]
    runs = [
        subprocess.run(
            [*base, "--goal", "4.2", "2.2", "1.2"], capture_output=True, text=True, check=False
        )
        for _ in range(2)
    ]
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr
    docs = [json.loads(r.stdout) for r in runs]
    for d in docs:
        d.pop("planning_time_s")
    assert docs[0] == docs[1] and docs[0]["status"] == "EXACT"
    bad = subprocess.run(
        [*base, "--goal", "3.0", "4.5", "0"], capture_output=True, text=True, check=False
    )
    assert bad.returncode == 6 and json.loads(bad.stdout)["status"] == "INVALID_GOAL"
    plain = [a for a in base if a != "--json"]
    bad = subprocess.run(
        [*plain, "--goal", "3.0", "4.5", "0"], capture_output=True, text=True, check=False
    )  # without --json: a one-line error on stderr, like every command's bad input
    assert bad.returncode == 6 and bad.stdout == ""
    assert bad.stderr.startswith("pushlog: error: INVALID_GOAL: ") and bad.stderr.count("\n") == 1
    out = tmp_path / "p.mcap"
    ok = subprocess.run(
        [*base, "--goal", "4.2", "2.2", "1.2", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert ok.returncode == 0 and out.is_file()
    again = subprocess.run(
        [*base, "--goal", "4.2", "2.2", "1.2", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert again.returncode == 2 and "--force" in again.stderr


def test_kernel_matches_numpy_reference(library: Library) -> None:
    world = load_world(MAPS / "doorways.yaml")
    checker = Checker(world.grid)
    rng = np.random.default_rng(9)
    poses = np.column_stack(
        [rng.uniform(0, 15, 3000), rng.uniform(0, 15, 3000), rng.uniform(-np.pi, np.pi, 3000)]
    )
    for outline in (library.object_footprint, library.robot_footprint):
        fp = Footprint.of(outline)
        assert np.array_equal(checker.free(fp, poses), checker.free_numpy(fp, poses))


def test_bucketed_nearest_equals_linear_scan() -> None:
    from pushlog.planning.rrt_kernels import bucket_insert, bucket_most_similar, most_similar

    rng = np.random.default_rng(5)
    n = 3000
    poses = np.column_stack(
        [rng.uniform(0, 15, n), rng.uniform(0, 15, n), rng.uniform(-np.pi, np.pi, n)]
    )
    alive = rng.random(n) > 0.3
    head = np.full((30, 30), -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    for k in range(n):
        bucket_insert(head, nxt, k, poses[k, 0], poses[k, 1], 0.0, 0.0, 0.5)
    for _ in range(300):
        t = (rng.uniform(0, 15), rng.uniform(0, 15), rng.uniform(-np.pi, np.pi))
        a = most_similar(poses, alive, n, *t, math.hypot(15, 15))
        b = bucket_most_similar(head, nxt, poses, alive, *t, math.hypot(15, 15), 0.0, 0.0, 0.5)
        assert a == b


def test_evaluate_gives_a_row_per_batch(library: Library, tmp_path: Path) -> None:
    from pushlog.apps.evaluate import evaluate, write_evaluation
    from pushlog.apps.params import EvaluateParams

    lib = dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(s, batch=k // 4) for k, s in enumerate(library.sequences)
        ),
    )
    world = load_world(MAPS / "small_room.yaml")
    ev = evaluate(
        world,
        lib,
        (1.2, 1.2, 0.0),
        EvaluateParams(goals=3, attempts=2, target_share=1.01, time_limit_s=2.0),
    )
    assert [r.batch for r in ev.rows] == [0, 1, 2]  # 10 sequences in batches of 4
    assert [r.sequences for r in ev.rows] == [4, 8, 10]
    assert all(r.goals == 3 and r.attempts == 2 for r in ev.rows)
    out = tmp_path / "eval"
    write_evaluation(ev, out)
    rows = (out / "proficiency.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + 3 and rows[0].startswith("batch,sequences,")
    assert (out / "proficiency.png").read_bytes()[:4] == b"\x89PNG"
    stop_early = evaluate(
        world,
        lib,
        (1.2, 1.2, 0.0),
        EvaluateParams(goals=3, attempts=2, target_share=0.0, time_limit_s=2.0),
    )
    assert len(stop_early.rows) == 1 and stop_early.stopped_at_batch == 0


def test_execution_noise_widens_the_sigma_points(library: Library) -> None:
    from pushlog.planning.index import build_index

    plain = build_index(library, 3.0)
    noisy = build_index(library, 3.0, None, (0.02, 0.02, 0.02))
    spread = np.abs(plain.sigma - plain.mean[:, None, :]).max(axis=(1, 2))
    wider = np.abs(noisy.sigma - noisy.mean[:, None, :]).max(axis=(1, 2))
    assert (wider > spread).all()
    assert np.array_equal(plain.cov, noisy.cov)  # the library's statistics stay as learned


def test_ompl_queries_stop_on_a_check_count_not_the_clock(library: Library) -> None:
    from pushlog.planning.robot import RobotPlanner, SE2Query, se2_path, seed_ompl

    world = load_world(MAPS / "doorways.yaml")
    robots = RobotPlanner(world, Footprint.of(library.robot_footprint), library.object_footprint)
    far_obj = np.array([1.0, 1.0, 0.0])
    a, b = np.array([2.5, 2.5, 0.0]), np.array([12.5, 12.5, 1.0])  # through both doors
    runs = []
    for _ in range(2):
        seed_ompl(7)
        runs.append(robots.path(a, b, far_obj))
    assert runs[0] is not None and runs[1] is not None
    assert np.array_equal(runs[0], runs[1])  # same seed, same path
    # the same query on a budget of 200 checks stops on the count, long before any clock
    # (OMPL asks the condition between iterations, so one motion check may overrun it)
    obj = polygon_at(robots.object_outline, far_obj)
    seed_ompl(7)
    query = SE2Query(max_checks=200)
    found = se2_path(world.bounds, lambda x, y, th: robots.valid((x, y, th), obj), a, b, query)
    assert found is None and 200 <= query.checks < 1000 and not query.timed_out
    seed_ompl(7)
    again = SE2Query(max_checks=200)
    se2_path(world.bounds, lambda x, y, th: robots.valid((x, y, th), obj), a, b, again)
    assert again.checks == query.checks  # the overrun too is a function of the seed
    assert robots.timeouts == 0


@pytest.mark.parametrize("clearance", [0.0, 0.15])
def test_every_step_of_a_plan_passes_the_executors_recheck(
    library: Library, clearance: float
) -> None:
    """The executor re-asks the planner's test before each push: at the plan's own nodes it
    must agree with the planner (same thresholds, same clearance), else executions would
    replan for nothing."""
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt import achievable_from

    world = load_world(MAPS / "cluttered_room.yaml")
    params = PlanParams(clearance=clearance)
    result = plan(world, library, (1.5, 1.5, 0.0), (5.0, 5.0, 1.5), params, seed=3)
    assert result.status is Status.EXACT, result.message
    index = build_index(library, params.zeta)
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    for step in result.steps:
        ok = achievable_from(world, ob, rb, index, step.start, clearance)
        assert ok[np.flatnonzero(index.ids == step.sequence_id)[0]]
        # and the clearance is kept: on exact geometry, at every keyframe of the step
        q = next(s for s in library.sequences if s.sequence_id == step.sequence_id)
        keyframes = se2.compose(step.start, q.sequence.object_in_start[q.sequence.keyframes][1:])
        assert world.clearance_of(library.object_footprint, keyframes) >= clearance
    # against a wall, the pushes that would drive the object into it are not achievable
    at_wall = np.array([0.45, 7.5, math.pi])  # facing the wall at x = 0, 10 cm from it
    free_there = achievable_from(world, ob, rb, index, at_wall)
    forward = [i for i, s in enumerate(index.sequences) if s.stats.mean[0] > 0.2]
    assert forward and not free_there[forward].any()


def slot_world(gap: float) -> World:
    """Return an 8 m × 6 m room split at x = 4 by a wall with one ``gap`` m slot at y = 3."""
    from pushlog.planning.world import scene_world

    wall = {
        "size": [8.0, 6.0],
        "obstacles": [
            {"box": {"center": [4.0, 1.5 - gap / 4], "size": [0.2, 3.0 - gap / 2]}},
            {"box": {"center": [4.0, 4.5 + gap / 4], "size": [0.2, 3.0 - gap / 2]}},
        ],
    }
    return scene_world(wall, Path("slot"))


def test_robot_paths_from_the_raster_where_its_disk_fits_else_from_ompl(library: Library) -> None:
    from pushlog.planning.robot import RobotPlanner, seed_ompl

    fp = Footprint.of(library.robot_footprint)
    far_obj = np.array([1.0, 1.0, 0.0])
    a, b = np.array([2.5, 2.5, 0.0]), np.array([12.5, 12.5, 1.0])
    world = load_world(MAPS / "doorways.yaml")  # through both doors: wide enough for the disk
    robots = RobotPlanner(world, fp, library.object_footprint)
    path = robots.path(a, b, far_obj)
    assert path is not None and (robots.raster_queries, robots.ompl_queries) == (1, 0)
    obj = polygon_at(robots.object_outline, far_obj)
    assert np.array_equal(path[0], a) and np.array_equal(path[-1], b)
    assert all(robots.segment_valid(p, q, obj) for p, q in itertools.pairwise(path))
    assert np.array_equal(robots.path(a, b, far_obj), path)  # no seed involved: the same
    # a wall whose gap (0.68 m) is narrower than the robot's disk (0.93 m with the margin)
    # and its length (0.70 m) but wider than it is across (0.56 m): the robot starts and ends
    # broadside, and with 6 cm a side only OMPL gets through (the lattice's cell centres
    # miss the gap's middle); a planner without OMPL finds nothing
    gap = 0.68
    slot = slot_world(gap)
    robots = RobotPlanner(slot, fp, library.object_footprint)
    seed_ompl(3)
    broadside = math.pi / 2
    through = robots.path(np.array([2.0, 3.0, broadside]), np.array([6.0, 3.0, broadside]), far_obj)
    assert through is not None and (robots.raster_queries, robots.ompl_queries) == (0, 1)
    slot_obj = polygon_at(robots.object_outline, far_obj)
    assert all(robots.segment_valid(p, q, slot_obj) for p, q in itertools.pairwise(through))
    no_ompl = RobotPlanner(slot, fp, library.object_footprint, ompl=False)
    assert (
        no_ompl.path(np.array([2.0, 3.0, broadside]), np.array([6.0, 3.0, broadside]), far_obj)
        is None
    )
    assert (no_ompl.raster_queries, no_ompl.lattice_queries, no_ompl.ompl_queries) == (0, 0, 0)


def test_the_lattice_object_check_agrees_with_shapely(library: Library) -> None:
    """``_clear_of_polygon`` passes a pose only if the robot's outline misses the object's,
    and fails every pose where they overlap (random poses around the chair)."""
    from pushlog.planning.robot_kernels import _clear_of_polygon

    fp = Footprint.of(library.robot_footprint)
    chair = polygon_at(library.object_footprint, np.array([0.0, 0.0, 0.4]))
    ring = np.asarray(chair.exterior.coords[:-1], dtype=np.float64)
    rng = np.random.default_rng(5)
    poses = np.column_stack([rng.uniform(-1.2, 1.2, (400, 2)), rng.uniform(-math.pi, math.pi, 400)])
    clear = np.array([_clear_of_polygon(x, y, th, fp.points, fp.cover, ring) for x, y, th in poses])
    gap = np.array([polygon_at(fp.outline, p).distance(chair) for p in poses])
    assert not clear[gap == 0.0].any()  # never clear where they touch
    assert clear[gap > 2 * fp.cover].all()  # always clear with room for the cover radius
    assert 50 < clear.sum() < 350  # both kinds were drawn


def test_a_gap_the_disk_cannot_pass_is_passed_on_the_robot_lattice(library: Library) -> None:
    """Between the disk raster and OMPL: the robot's (x, y, θ) lattice, turning as it goes.

    A 0.80 m gap: narrower than the robot's disk with the raster's margins, wider than the
    robot is across with room for the checker's own margin; start and end broadside (the
    robot must turn to pass), the chair parked beside the start (its exact outline in the
    rasters). No OMPL query, no seed: the path is the same every time, and valid throughout.
    """
    from pushlog.planning.robot import RobotPlanner

    fp = Footprint.of(library.robot_footprint)
    gap = 0.80
    slot = slot_world(gap)
    assert 2 * fp.radius > gap > 2 * float(np.abs(fp.outline[:, 1]).max())
    chair = np.array([2.0, 4.0, 0.3])
    a, b = np.array([2.0, 3.0, math.pi / 2]), np.array([6.0, 3.0, math.pi / 2])
    robots = RobotPlanner(slot, fp, library.object_footprint)
    path = robots.path(a, b, chair)
    assert path is not None
    assert (robots.raster_queries, robots.lattice_queries, robots.ompl_queries) == (0, 1, 0)
    obj = polygon_at(robots.object_outline, chair)
    assert np.array_equal(path[0], a) and np.array_equal(path[-1], b)
    assert all(robots.segment_valid(p, q, obj) for p, q in itertools.pairwise(path))
    # the turns: the robot passes the wall (x = 4) at a heading along the gap
    at_wall = path[np.argmin(np.abs(path[:, 0] - 4.0))]
    assert abs(math.sin(at_wall[2])) < 0.5
    again = RobotPlanner(slot, fp, library.object_footprint).path(a, b, chair)
    assert again is not None and np.array_equal(again, path)


def test_the_index_sigma_points_equal_the_one_by_one_function(library: Library) -> None:
    from pushlog.planning.index import build_index

    extra = (0.02, 0.01, 0.03)
    index = build_index(library, 3.0, None, extra)
    floor = np.diag(np.square(extra))
    one_by_one = [sigma_points(s.stats.mean, s.stats.covariance + floor, 3.0) for s in library.kept]
    assert np.array_equal(index.sigma, np.array(one_by_one))


def test_a_robot_query_no_path_can_solve_is_answered_without_ompl(library: Library) -> None:
    """The object parked in the only doorway: the robot's inscribed disk cannot pass."""
    from pushlog.planning.robot import RobotPlanner
    from pushlog.planning.world import scene_world

    door = 1.0  # a 1 m doorway in a wall across the room; the chair (0.7 m) stands in it
    wall = {
        "size": [8.0, 6.0],
        "obstacles": [
            {"box": {"center": [4.0, (3.0 - door / 2) / 2], "size": [0.2, 3.0 - door / 2]}},
            {"box": {"center": [4.0, 6.0 - (3.0 - door / 2) / 2], "size": [0.2, 3.0 - door / 2]}},
        ],
    }
    room = scene_world(wall, Path("door"))
    robots = RobotPlanner(room, Footprint.of(library.robot_footprint), library.object_footprint)
    a, b = np.array([2.0, 3.0, 0.0]), np.array([6.0, 3.0, 0.0])
    assert robots.path(a, b, np.array([7.0, 1.0, 0.0])) is not None  # the door is open
    assert robots.path(a, b, np.array([4.0, 3.0, 0.0])) is None  # the chair blocks it
    assert (robots.pruned_queries, robots.ompl_queries) == (1, 0)


def test_the_sequence_index_is_built_once_per_library_and_parameters(library: Library) -> None:
    import dataclasses as dc

    from pushlog.planning.index import build_index, cached_index

    a = cached_index(library, 3.0)
    assert cached_index(library, 3.0) is a
    assert cached_index(library, 1.0) is not a and cached_index(library, 1.0).sigma.shape == (
        a.sigma.shape
    )
    np.testing.assert_array_equal(a.sigma, build_index(library, 3.0).sigma)
    # another library object (even an equal one) gets its own
    other = dc.replace(library)
    assert cached_index(other, 3.0) is not a
    # the batches and the extra spread reach the index it builds
    first = min(s.batch for s in library.kept) + 1
    np.testing.assert_array_equal(
        cached_index(library, 3.0, first).ids, build_index(library, 3.0, first).ids
    )
    extra = (0.01, 0.02, 0.03)
    np.testing.assert_array_equal(
        cached_index(library, 3.0, None, extra).sigma, build_index(library, 3.0, None, extra).sigma
    )
    # it holds the last 8 it built: the newest kept, the oldest dropped
    from pushlog.planning import index as index_module

    built = [cached_index(library, 1.0 + 0.1 * k) for k in range(10)]
    assert len(index_module._CACHE) == index_module._CACHE_SIZE == 8
    assert cached_index(library, 1.9) is built[-1] and cached_index(library, 1.2) is built[2]
    assert cached_index(library, 1.0) is not built[0]


@pytest.mark.parametrize("name", ["cluttered_room.yaml", "doorways.yaml", "small_room.yaml"])
def test_the_distance_field_equals_scipys(name: str) -> None:
    """edt's squared distances, square-rooted: bit for bit what scipy.ndimage computes."""
    from scipy import ndimage

    grid = load_world(MAPS / name).grid
    expected = ndimage.distance_transform_edt(~grid.occupied) * grid.resolution
    assert np.array_equal(grid.dist, expected)


def test_the_kernels_load_without_scipy_linalg_and_leave_numba_blas_working() -> None:
    """Loading the kernels answers numba's BLAS probe without importing scipy.linalg, and
    puts numba's own check back: a BLAS kernel compiled afterwards still runs."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np, numba, numba.np.linalg as nl\n"
        "import pushlog.planning.collision_kernels, pushlog.planning.rrt_kernels\n"
        "import pushlog.planning.robot_kernels, pushlog.planning.lattice_kernels\n"
        "print('scipy.linalg' in sys.modules, nl.ensure_blas.__name__)\n"
        "f = numba.njit(lambda a, b: np.dot(a, b))\n"
        "print(f(np.eye(2), np.array([[1.0, 2.0], [3.0, 4.0]]))[1, 0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["False", "ensure_blas", "3.0"]


# ---- the method's mechanisms, each against an oracle of its own (not the code under test) ----


def _with_stats(lib: Library, covs: dict[int, np.ndarray], n: int = 8) -> Library:
    """``lib`` with the outcome covariance of the sequences in ``covs`` replaced (n trials)."""
    from pushlog.types import OutcomeStats

    seqs = tuple(
        dataclasses.replace(s, stats=OutcomeStats(n, s.stats.mean, covs[s.sequence_id] * (n - 1)))
        if s.sequence_id in covs
        else s
        for s in lib.sequences
    )
    return dataclasses.replace(lib, sequences=seqs)


def _scene(*obstacles: dict[str, object]) -> World:
    from pushlog.planning.world import scene_world

    return scene_world({"size": [10.0, 10.0], "obstacles": list(obstacles)}, Path("test-scene"))


def _correlated_cov() -> np.ndarray:
    """A covariance with strong correlations between x, y and θ (no zero off the diagonal)."""
    a = np.array([[0.05, 0.0, 0.0], [0.04, 0.03, 0.0], [-0.02, 0.05, 0.04]])
    return a @ a.T


def _check_sigma_oracle(mean: np.ndarray, cov: np.ndarray, pts: np.ndarray, zeta: float) -> None:
    dev = pts - mean
    dev[:, 2] = se2.wrap(dev[:, 2])
    assert np.allclose(dev[0], 0.0)
    # any matrix square root S (S Sᵀ = Σ) gives points whose scatter is 2ζ²Σ; rows of a
    # Cholesky factor (Lᵀ L ≠ Σ for a correlated Σ) do not
    np.testing.assert_allclose(dev[1:].T @ dev[1:], 2.0 * zeta**2 * cov, rtol=1e-9, atol=1e-12)
    # each lies on the ζ-ellipsoid, measured with the eigendecomposition's inverse
    w, v = np.linalg.eigh(cov)
    inv = v @ np.diag(1.0 / w) @ v.T
    np.testing.assert_allclose(np.einsum("ki,ij,kj->k", dev[1:], inv, dev[1:]), zeta**2, rtol=1e-9)
    np.testing.assert_allclose(dev[1:4], -dev[4:7], atol=1e-12)  # in ± pairs


def test_sigma_points_of_a_correlated_covariance_span_it() -> None:
    cov, mean = _correlated_cov(), np.array([1.0, -2.0, 0.4])
    for zeta in (1.0, 3.0):
        _check_sigma_oracle(mean, cov, sigma_points(mean, cov, zeta), zeta)


def test_the_index_sigma_points_span_correlated_covariances(library: Library) -> None:
    """The batched path (every sequence at once) against the same oracle."""
    from pushlog.planning.index import build_index

    base = _correlated_cov()
    covs = {s.sequence_id: base * (1 + 0.1 * k) for k, s in enumerate(library.kept)}
    lib = _with_stats(library, covs)
    index = build_index(lib, 3.0)
    for k, s in enumerate(index.sequences):
        _check_sigma_oracle(s.stats.mean, covs[s.sequence_id], index.sigma[k], 3.0)


def _straight(lib: Library) -> LibrarySequence:
    """The library's longest straight push (no turn, no drift)."""
    return max(
        (s for s in lib.kept if abs(s.stats.mean[2]) < 1e-6 and abs(s.stats.mean[1]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )


def test_achievable_needs_every_sigma_point_free(library: Library) -> None:
    """A push whose mean outcome is clear of a wall but whose 3σ outcome is not is refused."""
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt import achievable_from

    x = np.array([3.0, 5.0, 0.0])
    half = float(library.object_footprint[:, 1].max())
    wall_y = 5.0 + half + 0.15  # the object's keyframes pass 0.15 m from the wall
    world = _scene({"box": {"center": [5.0, wall_y + 0.25], "size": [6.0, 0.5]}})
    s = _straight(library)
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    for sigma_y, expected in ((0.01, True), (0.08, False)):
        cov = np.diag([0.02**2, sigma_y**2, 0.01**2])
        lib = _with_stats(library, {s.sequence_id: cov})
        index = build_index(lib, 3.0)
        k = int(np.flatnonzero(index.ids == s.sequence_id)[0])
        # the oracle: the exact footprint at the mean and at μ ± 3σ_y (the axis of a diagonal Σ)
        assert exact_object_free(world, lib, se2.compose(x, s.stats.mean))
        lateral = [
            se2.compose(x, s.stats.mean + np.array([0.0, sgn * 3 * sigma_y, 0.0]))
            for sgn in (1, -1)
        ]
        assert all(exact_object_free(world, lib, p) for p in lateral) is expected
        assert bool(achievable_from(world, ob, rb, index, x)[k]) is expected, sigma_y


def test_a_keyframe_between_start_and_end_alone_can_make_a_push_unachievable(
    library: Library,
) -> None:
    """An obstacle that only the middle of a turning push sweeps over (the object's first
    and last frames, the robot's and the outcome's spread clear of it by 0.16 m)."""
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt import achievable_from

    s = max(library.kept, key=lambda q: q.stats.mean[2])  # the sharpest left turn
    q = s.sequence
    x = np.array([3.0, 3.0, 0.0])
    centre = se2.compose(x, np.array([0.59, 0.39, 0.0]))[:2]
    world = _scene({"circle": {"center": centre.tolist(), "radius": 0.1}})
    obj = se2.compose(x, q.object_in_start)
    rob = se2.compose(obj, q.robot_in_object)
    # the oracle, exact and on every frame (not the keyframes the library chose)
    hit = [not exact_object_free(world, library, p) for p in obj]
    assert not hit[0] and not hit[-1] and sum(hit) >= 20
    assert all(world.exact_free(polygon_at(library.robot_footprint, p)) for p in rob[[0, -1]])
    assert world.clearance_of(library.object_footprint, obj[[0, -1]]) > 0.15
    for chi in sigma_points(s.stats.mean, s.stats.covariance, 3.0):
        assert exact_object_free(world, library, se2.compose(x, chi))
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    index = build_index(library, 3.0)
    k = int(np.flatnonzero(index.ids == s.sequence_id)[0])
    assert not achievable_from(world, ob, rb, index, x)[k]
    assert achievable_from(_scene(), ob, rb, index, x)[k]  # without the obstacle it is


@pytest.mark.parametrize("which", ["object", "robot"])
def test_the_collision_margin_refuses_every_touch_and_accepts_beyond_its_bound(
    library: Library, which: str
) -> None:
    """Poses swept towards a box in 2 mm steps at many headings, judged by exact geometry:
    every pose that touches it is refused and every pose clear by more than the check's
    documented bound (cover radius + 2 cell diagonals) is accepted, on both paths."""
    world = _scene({"box": {"center": [5.0, 5.0], "size": [1.0, 1.0], "yaw": 0.3}})
    outline = library.object_footprint if which == "object" else library.robot_footprint
    fp = Footprint.of(outline)
    checker = Checker(world.grid)
    box = world.obstacles[0]
    rng = np.random.default_rng(11)
    r = np.arange(0.2, 2.0, 0.002)
    rays = [
        np.column_stack([5.0 + r * math.cos(a), 5.0 + r * math.sin(a), np.full(r.size, h)])
        for a, h in rng.uniform(-np.pi, np.pi, (150, 2))
    ]
    p = np.vstack(rays)
    gap = np.array([polygon_at(outline, q).distance(box) for q in p])
    band = (gap > -0.01) & (gap < 0.15)
    p, gap = p[band], gap[band]
    bound = fp.cover + 2 * world.grid.resolution * math.sqrt(2.0)
    assert (gap <= 0).sum() > 1000 and (gap > bound).sum() > 1000
    for free in (checker.free(fp, p), checker.free_numpy(fp, p)):
        assert not free[gap <= 0].any(), "a pose touching the box was reported free"
        assert free[gap > bound + 1e-9].all(), "a pose clear beyond the margin was refused"


@pytest.mark.parametrize("which", ["object", "robot"])
def test_the_collision_margin_is_the_cover_radius_plus_a_cell_diagonal(
    library: Library, which: str
) -> None:
    """The documented rule, evaluated here on the raw distance field: a pose is free when its
    centre's clearance (field − res·√2) exceeds the circumradius, or when every sample point's
    cell lies farther than cover + res·√2 from an occupied cell. Poses within a few mm of
    that threshold on both sides are checked (a margin of 0 or twice it fails)."""
    world = _scene({"circle": {"center": [5.0, 5.0], "radius": 0.4}})
    outline = library.object_footprint if which == "object" else library.robot_footprint
    fp = Footprint.of(outline)
    g = world.grid
    diag = g.resolution * math.sqrt(2.0)
    threshold = fp.cover + diag
    rng = np.random.default_rng(5)
    r = rng.uniform(0.3, 1.0, 30000)
    a = rng.uniform(-np.pi, np.pi, 30000)
    p = np.column_stack([5 + r * np.cos(a), 5 + r * np.sin(a), rng.uniform(-np.pi, np.pi, 30000)])

    def field(xy: np.ndarray) -> np.ndarray:
        j = np.floor((xy[..., 0] - g.origin[0]) / g.resolution).astype(int)
        i = np.floor((xy[..., 1] - g.origin[1]) / g.resolution).astype(int)
        return g.dist[i, j]

    c, s = np.cos(p[:, 2:3]), np.sin(p[:, 2:3])
    pts = np.stack(
        [
            p[:, 0:1] + c * fp.points[:, 0] - s * fp.points[:, 1],
            p[:, 1:2] + s * fp.points[:, 0] + c * fp.points[:, 1],
        ],
        axis=-1,
    )
    nearest = field(pts).min(axis=1)
    disk = field(p[:, :2]) - diag > fp.radius
    expected = disk | (nearest > threshold)
    near = ~disk & (np.abs(nearest - threshold) < 0.01)
    assert (near & expected).sum() > 30 and (near & ~expected).sum() > 30
    checker = Checker(world.grid)
    assert np.array_equal(checker.free(fp, p), expected)
    assert np.array_equal(checker.free_numpy(fp, p), expected)
    # the planner's achievability kernels get the same thresholds (the object's grown by the
    # planning clearance)
    from pushlog.planning.rrt import thresholds

    np.testing.assert_allclose(
        thresholds(g.resolution, fp, fp, 0.1),
        [fp.radius + 0.1, threshold + 0.1, fp.radius, threshold],
    )


def test_achievable_checks_the_outcome_turned_either_way(library: Library) -> None:
    """A long object whose outcome spreads in heading: an obstacle that only the outcome
    turned by −3σ_θ meets (the last of the seven sigma points) makes the push unachievable."""
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt import achievable_from

    rect = np.array([[0.4, 0.15], [-0.4, 0.15], [-0.4, -0.15], [0.4, -0.15]])
    s = _straight(library)
    x = np.array([3.0, 5.0, 0.0])
    centre = se2.compose(x, np.array([0.72, 0.32, 0.0]))[:2]
    world = _scene({"circle": {"center": centre.tolist(), "radius": 0.05}})
    q = s.sequence
    for sigma_theta, expected in ((0.01, True), (0.25, False)):
        cov = np.diag([0.01**2, 0.01**2, sigma_theta**2])
        lib = dataclasses.replace(_with_stats(library, {s.sequence_id: cov}), object_footprint=rect)
        turned = [
            se2.compose(x, s.stats.mean + np.array([0.0, 0.0, g * 3 * sigma_theta]))
            for g in (1, -1)
        ]
        # the oracle (shapely): clear at the mean, its keyframes and turned +3σ_θ; turned −3σ_θ
        # it meets the obstacle only when σ_θ is wide
        assert exact_object_free(world, lib, se2.compose(x, s.stats.mean))
        assert all(
            exact_object_free(world, lib, se2.compose(x, q.object_in_start[k])) for k in q.keyframes
        )
        assert exact_object_free(world, lib, turned[0])
        assert exact_object_free(world, lib, turned[1]) is expected
        ob, rb = Footprint.of(rect), Footprint.of(lib.robot_footprint)
        index = build_index(lib, 3.0)
        k = int(np.flatnonzero(index.ids == s.sequence_id)[0])
        assert bool(achievable_from(world, ob, rb, index, x)[k]) is expected, sigma_theta


def test_the_extension_prefers_the_outcome_most_similar_to_the_sample(library: Library) -> None:
    """sim(p₁, p₂) = (dmax / dist) · cos(θ₁ − θ₂), by hand for every outcome of a node: the
    RRT's extend step takes the outcome nearest the sample in position and heading."""
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt_kernels import outcomes

    index = build_index(library, 3.0)
    x = np.array([5.0, 5.0, 0.3])
    dmax = math.hypot(15.0, 15.0)
    rng = np.random.default_rng(4)
    for _ in range(20):
        target = np.array([rng.uniform(3, 8), rng.uniform(3, 8), rng.uniform(-np.pi, np.pi)])
        finals, sim, _ = outcomes(
            x, index.mean, np.arange(len(index)), *target, dmax, 0.0, 0.0, 0.0, 0.2, 0.35
        )
        expected = se2.compose(x, index.mean)
        np.testing.assert_allclose(finals[:, :2], expected[:, :2], atol=1e-12)
        d = np.hypot(*(expected[:, :2] - target[:2]).T)
        by_hand = dmax / d * np.cos(expected[:, 2] - target[2])
        np.testing.assert_allclose(sim, by_hand, rtol=1e-9)
    # the goal test: within δ of the goal's position and ω of its heading, both
    goal = se2.compose(x, index.mean[0])
    for dxy, dth, hit in ((0.1, 0.2, True), (0.1, 0.5, False), (0.3, 0.0, False)):
        g = goal + np.array([dxy, 0.0, dth])
        _, _, hits = outcomes(x, index.mean, np.arange(1), *g, dmax, *g, 0.2, 0.35)
        assert bool(hits[0]) is hit, (dxy, dth)


@pytest.mark.parametrize(
    ("obstacle", "message"),
    [
        ("circle: {center: [1, 1], radius: 0}", "radius: must be positive"),
        ("circle: {center: [1, 1], radius: -1}", "radius: must be positive"),
        ("circle: {center: [1, 1], radius: true}", "radius: expected numbers"),
        ("box: {center: [1, 1], size: [-1, 2]}", "size: must be positive"),
        ("box: {center: [1, 1e400], size: [1, 2]}", "non-finite"),
        (f"box: {{center: [1, 1{'0' * 400}], size: [1, 2]}}", "center: expected numbers"),
    ],
)
def test_scene_values_that_are_not_sizes_are_refused(
    tmp_path: Path, obstacle: str, message: str
) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"size: [10, 10]\nobstacles:\n  - {obstacle}\n")
    with pytest.raises(ConfigError, match=message):
        load_world(bad)


def _wall_with_a_gap(gap: float) -> World:
    """A 15 m map cut in two by a wall across x = 7.5 m with one gap of ``gap`` m."""
    from pushlog.planning.world import scene_world

    lo, hi = 7.5 - gap / 2, 7.5 + gap / 2
    wall = [
        {"box": {"center": [7.5, lo / 2], "size": [0.3, lo], "yaw": 0.0}},
        {"box": {"center": [7.5, (15 + hi) / 2], "size": [0.3, 15 - hi], "yaw": 0.0}},
    ]
    return scene_world({"size": [15.0, 15.0], "obstacles": wall}, Path(f"gap-{gap:g}"))


def test_a_stalled_tree_hands_over_to_the_lattice_search(chair: Library) -> None:
    """Seven sequences and a 0.9 m gap: the random tree fills its side (the node cap, no
    plan); at 8 000 nodes the lattice search threads the gap."""
    world = _wall_with_a_gap(0.9)
    start, goal = np.array([5.0, 6.0, 0.0]), np.array([10.0, 9.0, 0.0])
    alone = plan(world, chair, start, goal, PlanParams(handover_nodes=0), seed=0, reposition=False)
    assert alone.status is Status.NO_PLAN and alone.nodes == PlanParams().node_cap
    r = plan(world, chair, start, goal, PlanParams(), seed=0, reposition=False)
    assert r.status is Status.EXACT and r.nodes == PlanParams().handover_nodes
    assert r.params["handover"]["pushes"] == len(r.steps) >= 3
    # a chain of pushes from the start, through the wall, into the goal region
    assert np.allclose(r.steps[0].start, start)
    for a, b in itertools.pairwise(r.steps):
        assert np.allclose(a.expected, b.start)
    xs = [s.expected[0] for s in r.steps]
    assert xs[0] < 7.5 < xs[-1]
    end = r.steps[-1].expected
    assert (
        math.hypot(*(end[:2] - goal[:2])) <= 0.2 and abs(se2.wrap(end[2] - goal[2])) <= math.pi / 9
    )
    checker = Checker(world.grid)
    fp = Footprint.of(chair.object_footprint)
    assert checker.free(fp, np.array([s.expected for s in r.steps])).all()


def test_the_index_holds_each_kept_sequence_of_the_first_batches_and_what_it_checks(
    library: Library,
) -> None:
    """`batches=m` keeps the sequences of batches 0 … m − 1 (an evaluation's first m); the
    index's keyframe poses are each sequence's own, padded with its last; the object's
    checks are the keyframes after the first, then the sigma points (built here by hand)."""
    from pushlog.planning.index import build_index

    batches = sorted({s.batch for s in library.kept})
    assert len(batches) >= 2
    for m in (batches[1], batches[-1], batches[-1] + 1):
        index = build_index(library, 3.0, m)
        assert [int(i) for i in index.ids] == [s.sequence_id for s in library.kept if s.batch < m]
    index = build_index(library, 3.0)
    assert index.ids.dtype == np.int64
    k_max = max(s.sequence.keyframes.size for s in index.sequences)
    for n, s in enumerate(index.sequences):
        kf = list(s.sequence.keyframes) + [s.sequence.keyframes[-1]] * (
            k_max - s.sequence.keyframes.size
        )
        np.testing.assert_array_equal(index.object_keyframes[n], s.sequence.object_in_start[kf])
        by_hand = np.vstack([s.sequence.object_in_start[kf][1:], index.sigma[n]])
        np.testing.assert_array_equal(index.object_checks[n], by_hand)
        assert index.object_checks.flags.c_contiguous
