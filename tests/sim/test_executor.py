"""Closed-loop execution in pybullet: success, replanning on deviation, collision counting."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

import pushlog
from pushlog.execution.params import ExecuteParams
from pushlog.io.maps import load_world
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import scene_world
from pushlog.sim.executor import execute, prisms_of
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Status
from tests.conftest import cpu_hog, reachable_goal, tiny_suite

pytestmark = pytest.mark.sim
MAPS = Path(__file__).resolve().parents[2] / "datasets" / "maps"
START, GOAL = np.array([1.5, 1.5, 0.0]), np.array([3.2, 1.8, 0.6])


@pytest.mark.parametrize("sensing", ["ideal", "tags", "depth"])
def test_short_closed_loop_run_succeeds(chair: Library, tmp_path: Path, sensing: str) -> None:
    """The same plan executed seeing the object in the simulator, by tags, by depth clouds."""
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([7.5, 7.5, 0.0])
    goal = reachable_goal(chair, start)
    first = plan(world, chair, start, goal, PlanParams(), seed=0)
    assert first.status is Status.EXACT
    out = tmp_path / "run.mcap"
    # the tags run replans with the anytime mode: its parameters reach the log
    plan_params = PlanParams(improve=2000 if sensing == "tags" else 0)
    result = execute(
        world,
        chair,
        start,
        goal,
        first,
        ExecuteParams(max_pushes=15, sensing=sensing),
        plan_params,
        seed=0,
        log_path=out,
    )
    assert result.success, result.reason
    assert result.position_error_m <= 0.2 and result.heading_error_rad <= np.pi / 9
    assert result.collisions == 0
    assert result.pushes == len(result.steps) >= 1
    with out.open("rb") as f:
        reader = make_reader(f)
        topics = {c.topic for c in reader.get_summary().channels.values()}  # type: ignore[union-attr]
        (meta,) = [m.metadata for m in reader.iter_metadata() if m.name == "pushlog.execute"]
    settings = json.loads(meta["params"])
    assert settings["execute"]["sensing"] == sensing and settings["execute"]["max_pushes"] == 15
    assert settings["plan"]["improve"] == plan_params.improve and settings["seed"] == 0
    assert {
        "/tf",
        "/cmd_vel",
        "/pushlog/events",
        "/pushlog/execute/d2",
        "/pushlog/execute/expected",
        "/pushlog/execute/scene",
        "/map",
        "/pushlog/execute/plan",
        "/pushlog/execute/plan/path",
    } <= topics
    _check_self_contained(out, result.pushes)
    _check_plans(out, first, result.replans)
    if sensing == "ideal":
        _check_report(out, result.pushes, [s.threshold for s in result.steps])


def _check_report(out: Path, pushes: int, thresholds: list[float]) -> None:
    """The execution's report draws its scene, each step's ellipse with its id, and d²."""
    from pushlog.apps.review import review, to_html

    rv = review(out)
    assert rv.thresholds == pytest.approx(thresholds, abs=1e-3)  # each step's, from its event
    assert {"start", "goal", "expected"} <= set(rv.shapes) and len(rv.shapes["expected"]) == pushes
    page = to_html(rv)
    for gid in ("start-0", "goal-0", "expected-0", f"expected-{pushes - 1}", "object-path"):
        assert f'id="{gid}"' in page, gid
    assert "χ²₃(0.95) = 7.81" in page and "d² of the outcome" in page
    assert "heading error</th><td>" in page and "°</td>" in page  # degrees, unit in the value


def _check_plans(out: Path, first: object, replans: int) -> None:
    """The log carries the first plan's steps at its start and every replan's route."""
    from mcap_ros2.decoder import DecoderFactory

    with out.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [
            (ch.topic, m.log_time, d)
            for _, ch, m, d in reader.iter_decoded_messages(
                topics=["/pushlog/execute/plan", "/pushlog/execute/plan/path", "/tf"]
            )
        ]
    t0 = min(t for topic, t, _ in msgs if topic == "/tf")
    steps = [(t, d) for topic, t, d in msgs if topic == "/pushlog/execute/plan"]
    at_start = [d for t, d in steps if t == t0]
    planned = first.steps  # type: ignore[attr-defined]
    assert [d.sequence_id for d in at_start] == [st.sequence_id for st in planned]
    e = at_start[0].expected  # a Pose2D: plottable as .expected.x in Foxglove
    assert np.allclose([e.x, e.y, e.theta], planned[0].expected)
    sigma = np.sqrt(np.diag(np.asarray(planned[0].covariance)))
    assert np.allclose(at_start[0].sigma, sigma)  # plottable per step
    routes = [d for topic, _, d in msgs if topic == "/pushlog/execute/plan/path"]
    assert len(routes) == 1 + replans
    assert len(routes[0].poses) == len(planned) + 1


def _check_self_contained(out: Path, pushes: int) -> None:
    """The log carries its map and scene at the start and each push's ellipse at its start."""
    from mcap_ros2.decoder import DecoderFactory

    from pushlog.types import EventKind

    wanted = ["/map", "/pushlog/execute/scene", "/pushlog/execute/expected", "/pushlog/events"]
    with out.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [
            (ch.topic, m.log_time, d)
            for _, ch, m, d in reader.iter_decoded_messages(topics=[*wanted, "/tf"])
        ]
    first = min(t for topic, t, _ in msgs if topic == "/tf")
    (grid,) = [(t, d) for topic, t, d in msgs if topic == "/map"]
    assert grid[0] == first and grid[1].info.width > 0
    (scene,) = [d for topic, _, d in msgs if topic == "/pushlog/execute/scene"]
    assert {"start", "goal"} <= {mk.ns for mk in scene.markers}
    starts = [
        t for topic, t, d in msgs if topic == "/pushlog/events" and d.kind == EventKind.PUSH_START
    ]
    ellipses = [
        (t, d.markers[0].id) for topic, t, d in msgs if topic == "/pushlog/execute/expected"
    ]
    assert [k for _, k in ellipses] == list(range(pushes))
    assert [t for t, _ in ellipses] == starts[:pushes]  # each at the start of its push


def test_a_perturbed_object_triggers_a_replan(chair: Library) -> None:
    world = load_world(MAPS / "small_room.yaml")
    first = plan(world, chair, START, GOAL, PlanParams(), seed=0)
    result = execute(
        world,
        chair,
        START,
        GOAL,
        first,
        ExecuteParams(max_pushes=4, max_replans=3),
        PlanParams(),
        seed=0,
        perturb=(0, (0.0, 0.6, 0.8)),
    )
    assert result.steps[0].deviated and result.steps[0].d2 > 7.81
    assert result.replans >= 1


def test_collisions_are_counted(chair: Library) -> None:
    planned = load_world(MAPS / "small_room.yaml")
    # the simulated room has a wall the planner does not know, right in front of the object
    hidden = scene_world(
        {
            "size": [6.0, 6.0],
            "obstacles": [
                {"box": {"center": [2.3, 1.5], "size": [0.2, 3.0]}},
                {"box": {"center": [3.0, 4.5], "size": [1.2, 0.6]}},
            ],
        },
        Path("hidden"),
    )
    # the paper's test of each step from the mean: the plan whose first push meets the wall
    paper = PlanParams(chain_zeta=0.0)
    first = plan(planned, chair, START, GOAL, paper, seed=0)
    result = execute(
        planned,
        chair,
        START,
        GOAL,
        first,
        ExecuteParams(max_pushes=2, max_replans=0),
        paper,
        seed=0,
        sim_world=hidden,
    )
    assert result.collisions >= 1
    assert not result.success
    # every onset attributed: its step, phase, body, what it hit, and the plan's clearance
    log = result.collision_log
    assert len(log) == result.collisions
    assert {c.phase for c in log} <= {"approach", "push"}
    hits = [c for c in log if c.obstacle == "obstacle 0"]  # the wall the planner did not know
    assert hits and all(c.planned_clearance_m > 0.05 for c in hits)
    assert all(abs(c.x - 2.3) < 0.2 for c in hits)  # the contact point is on that wall


def test_ros_map_becomes_walls() -> None:
    ros = load_world(MAPS / "ros" / "cluttered_room.yaml")
    prisms = prisms_of(ros)
    assert 50 < len(prisms) < 5000
    area = sum((p[1][0] - p[0][0]) * (p[3][1] - p[0][1]) for p in prisms)
    assert np.isclose(area, ros.grid.occupied.sum() * ros.grid.resolution**2, rtol=1e-6)


def test_bench_runs_both_planners_through_the_executor(tmp_path: Path) -> None:
    from pushlog.apps.bench import run_suite, wilson, write_bench

    suite = tiny_suite(1)
    runs = run_suite(suite)
    assert [r.planner for r in runs] == ["pushlog", "baseline"]
    assert all(r.pushes >= 1 for r in runs if r.planned)
    result = write_bench(runs, tmp_path / "bench", suite=suite)
    assert [r["planner"] for r in result["summary"]] == ["pushlog", "baseline"]
    made = json.loads((tmp_path / "bench" / "bench.json").read_text())
    assert made["suite"]["tasks_per_scene"] == suite["tasks_per_scene"]
    assert made["packages"]["pushlog"] == pushlog.__version__
    assert made["packages"]["numpy"] == np.__version__
    text = (tmp_path / "bench" / "summary.md").read_text()
    table = text.split("\n\n")[0].splitlines()
    assert len(table) == 4  # header, rule, pushlog, baseline
    assert "## Per object" in text and "## Paired on the same tasks" in text
    assert result["paired"]["tasks"] == 1
    lo, hi = wilson(9, 10)
    assert 0.59 < lo < 0.6 and 0.98 < hi <= 1.0


def test_a_bench_task_gives_the_same_row_in_process_and_on_a_pool_under_load() -> None:
    """Closed-loop rows do not depend on the machine's load (OMPL stops on a check count)."""
    import dataclasses

    from pushlog.apps.bench import run_suite
    from pushlog.parallel import LocalExecutor

    suite = tiny_suite(1)

    def rows(executor: LocalExecutor) -> list[dict[str, object]]:
        out = []
        for r in run_suite(suite, executor=executor):
            d = dataclasses.asdict(r)
            for k in [k for k in d if "time" in k and k != "sim_time_s"]:
                del d[k]  # measured, not computed
            out.append({k: repr(v) for k, v in d.items()})  # repr: NaN equals NaN
        return out

    inline = rows(LocalExecutor(1))
    with cpu_hog():
        assert rows(LocalExecutor(2)) == inline


def test_a_chair_hemmed_in_at_a_wall_gets_out_and_is_placed(chair: Library) -> None:
    """Near a wall no sequence passes the planner's 6 cm margin; one push out on exact
    geometry gets the chair free, and the run goes on to place it."""
    from pushlog.geometry import se2
    from pushlog.planning.collision import Footprint
    from pushlog.planning.escape import escape_step
    from pushlog.planning.robot import RobotPlanner
    from pushlog.types.plan import Plan

    world = load_world(MAPS / "small_room.yaml")
    fp = chair.object_footprint
    start = np.array([-fp[:, 0].min() + 0.02, 3.0, 0.0])  # the seat 2 cm from the west wall
    near = plan(
        world,
        chair,
        start,
        start + np.array([2.0, 0.0, 0.0]),
        PlanParams(zeta=0.0),
        seed=0,
        check_start=False,
    )
    assert near.status is Status.NO_PLAN and near.message.endswith("hemmed in") and near.hemmed_in
    robots = RobotPlanner(world, Footprint.of(chair.robot_footprint), fp)
    robot0 = se2.compose(start, np.array([1.2, 0.0, np.pi]))
    out = escape_step(world, chair, start, start, robot0, robots)
    assert out.status is Status.EXACT and len(out.steps) == 1
    assert out.steps[0].expected[0] > start[0] + 0.1  # away from the wall
    # the goal: one reliable push beyond where the escape should leave the chair
    best = min(chair.kept, key=lambda q: float(np.hypot(*q.stats.std[:2])))
    goal = se2.compose(out.steps[0].expected, best.stats.mean)
    # an execution that starts there gets the same way out as its first plan
    from pushlog.execution.policy import first_plan

    opening = first_plan(world, chair, start, goal, PlanParams(), ExecuteParams(), seed=0)
    assert opening.status is Status.EXACT and opening.params["planner"] == "escape"
    np.testing.assert_allclose(opening.steps[0].approach[-1], opening.steps[0].robot_start)
    plain = first_plan(
        world, chair, start, goal, PlanParams(), ExecuteParams(planner="baseline"), seed=0
    )
    assert plain.status is not Status.EXACT or plain.params.get("planner") != "escape"
    first = Plan(Status.EXACT, (), start, goal, 0, 0, 0.0, 0)  # nothing to do but replan
    result = execute(
        world, chair, start, goal, first, ExecuteParams(max_pushes=12), PlanParams(), seed=0
    )
    assert "hemmed in" not in result.reason
    assert result.success, result.reason
    assert result.collisions == 0


def test_the_api_executes_as_the_command_does(tmp_path: Path, chair: Library) -> None:
    """``api.execute_plan`` without ``plan_params`` (re)plans as ``pushlog execute`` does:
    the anytime mode with a push-risk cost, the defaults the command's --help shows."""
    from pushlog import api
    from pushlog.cli import cli
    from pushlog.io.store.library import save_library

    lib = tmp_path / "lib"
    save_library(chair, lib)
    start = np.array([7.5, 7.5, 0.0])
    goal = reachable_goal(chair, start)
    out = tmp_path / "run.mcap"
    api.execute_plan(
        None,
        ExecuteParams(max_pushes=4),
        library_path=lib,
        map_path=MAPS / "empty_15x15.yaml",
        start=tuple(start),
        goal=tuple(goal),
        out=out,
    )
    with out.open("rb") as f:
        (meta,) = [
            m.metadata for m in make_reader(f).iter_metadata() if m.name == "pushlog.execute"
        ]
    planned = json.loads(meta["params"])["plan"]
    defaults = {p.name: p.default for p in cli.commands["execute"].params}
    assert (planned["improve"], planned["risk_weight"]) == (
        defaults["improve"],
        defaults["risk_weight"],
    )
    assert planned["improve"] > 0 and planned["risk_weight"] > 0


def test_a_suite_with_library_seeds_runs_every_task_with_each_draw() -> None:
    """Each seed records its own library; the seed-0 draw gives the row the plain suite gives."""
    import dataclasses

    from pushlog.apps.bench import run_suite, suite_libraries
    from pushlog.parallel import LocalExecutor

    suite = {**tiny_suite(1), "planners": ["pushlog"]}
    seeded = {**suite, "library_seeds": [0, 1]}
    libs = suite_libraries(seeded, LocalExecutor(1), [0, 0], lambda _k, _r: None)
    assert list(libs) == ["chair@0", "chair@1"]
    means = [np.array([s.stats.mean for s in lib.sequences]) for lib in libs.values()]
    assert means[0].shape == means[1].shape and not np.allclose(means[0], means[1])

    def row(r: object) -> dict[str, str]:
        d = dataclasses.asdict(r)  # type: ignore[call-overload]
        return {k: repr(v) for k, v in d.items() if "time" not in k}

    runs = run_suite(seeded)
    assert [(r.object, r.library_seed) for r in runs] == [("chair", 0), ("chair", 1)]
    assert runs[0].start == runs[1].start and runs[0].goal == runs[1].goal  # the same task
    (plain,) = run_suite(suite)
    assert row(runs[0]) == row(plain)


def test_an_executed_push_reproduces_its_recording(chair: Library) -> None:
    """The library's two shortest pushes, replayed by the executor in an empty room (its
    approach from 0.4 m behind, the stop, the commands): in the frame of its recorded
    trials' mean, each lands within 3 σ of them plus 4 cm / 7° per axis, and about as far
    from where it started as they did — not standing still (the repeat loops of the bench
    were executed pushes that did not reproduce their recording). Measured: 7 cm / 1.4 cm /
    6° and 4 cm / 0.6 cm / 1° off; a start 10 cm farther back puts one 8 cm across (its
    bound 6.4 cm). Not inside the 3-trial prediction region: a fresh object's casters
    turned one push 6° more than its three recorded trials (d² 26 against χ²₃ 7.8)."""

    from pushlog.geometry import se2

    start = np.array([7.5, 7.5, 0.4])
    shortest = sorted(chair.kept, key=lambda q: float(np.hypot(*q.stats.mean[:2])))[:2]
    for q in shortest:
        outcome = _executed_alone(chair, q, start)
        finals = np.array([t.final for t in q.trials if t.used])
        off = se2.relative(finals.mean(axis=0), outcome)
        bound = 3 * finals.std(axis=0, ddof=1) + np.array([0.04, 0.04, np.radians(7.0)])
        assert np.all(np.abs(off) < bound), (q.sequence_id, off, bound)
        moved = np.hypot(*outcome[:2])
        recorded = np.hypot(finals[:, 0], finals[:, 1])
        assert 0.5 * recorded.min() < moved < 1.5 * recorded.max()


def test_an_executed_mirrored_twin_does_what_its_push_does_in_the_mirror(
    chair: Library,
) -> None:
    """The chair's most turning push and its twin (pushlog.library.mirror), each replayed
    alone by the executor from the same start in an empty room: the twin's outcome is the
    push's executed outcome reflected (y and θ negated by hand) to 2 cm and 3°, turning the
    other way. The symmetry the twins rely on, checked in pybullet rather than assumed
    (measured on a chair library of 11 pushes: 0.1–1.5 cm and 0.1–2.2° apart over 4
    pushes × 3 starts, while the push itself lands up to 9 cm and 19° from its recording)."""

    from pushlog.geometry import se2
    from pushlog.library.mirror import mirror_sequence

    start = np.array([7.5, 7.5, 0.4])
    q = max(chair.kept, key=lambda s: abs(float(s.stats.mean[2])))
    assert abs(q.stats.mean[2]) > np.radians(10.0)  # it turns: its mirror image is another push
    pushed, twin = (_executed_alone(chair, s, start) for s in (q, mirror_sequence(q)))
    reflected = pushed * np.array([1.0, -1.0, -1.0])
    assert abs(twin[0] - reflected[0]) < 0.02 and abs(twin[1] - reflected[1]) < 0.02
    assert abs(float(se2.wrap(twin[2] - reflected[2]))) < np.radians(3.0)
    assert np.sign(twin[2]) == -np.sign(pushed[2]) != 0


def test_a_plan_made_with_mirror_twins_executes_from_its_file(
    tmp_path: Path, chair: Library
) -> None:
    """`pushlog plan --mirror-twins` to where only the twin of the chair's most turning push
    gets (that push alone kept): the plan's step is the twin, and `pushlog execute PLAN`
    runs it from the file — the twins built again from the library the plan names — where
    before it ended in a KeyError. With --no-mirror-twins the same goal has no plan."""
    import dataclasses

    from click.testing import CliRunner

    from pushlog.cli import cli
    from pushlog.geometry import se2
    from pushlog.io.store.library import save_library
    from pushlog.library.mirror import mirror_sequence
    from pushlog.types.library import TWIN_ID_OFFSET

    q = max(chair.kept, key=lambda s: abs(float(s.stats.mean[2])))
    only = dataclasses.replace(
        chair,
        sequences=tuple(dataclasses.replace(s, kept=s is q) for s in chair.sequences),
    )
    save_library(only, tmp_path / "lib")
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(start, mirror_sequence(q).stats.mean)
    where = ["--library", str(tmp_path / "lib"), "--map", str(MAPS / "empty_15x15.yaml")]
    poses = ["--start", *map(str, start), "--goal", *map(str, goal), "--node-cap", "300"]
    run = CliRunner().invoke(cli, ["plan", *where, *poses, "--no-mirror-twins", "--json"])
    assert run.exit_code == 3, run.output  # NO_PLAN: the recorded push turns the other way
    plan_file = tmp_path / "plan.mcap"
    run = CliRunner().invoke(
        cli, ["plan", *where, *poses, "--mirror-twins", "--out", str(plan_file)]
    )
    assert run.exit_code == 0, run.output
    # a twin is named to the reader as its push, mirrored (not by its id 1 000 000 + id)
    assert f"sequence {q.sequence_id} mirrored" in run.output, run.output
    log = tmp_path / "run.mcap"
    args = ["-q", "execute", str(plan_file), "--max-pushes", "1", "--out", str(log), "--json"]
    run = CliRunner().invoke(cli, args)
    assert run.exit_code == 0, run.output
    doc = json.loads(run.output)
    assert [s["sequence_id"] for s in doc["steps"]] == [TWIN_ID_OFFSET + q.sequence_id]
    # learning from use, as the README's tour does it: the execution names the library on
    # disk (twins do not count in its id), so it updates it; the twin's push is a new one
    trials, updated = tmp_path / "run_trials", tmp_path / "lib-used"
    run = CliRunner().invoke(cli, ["-q", "ingest", str(log), "--out", str(trials)])
    assert run.exit_code == 0, run.output
    args = ["-q", "build-library", "--update", str(tmp_path / "lib"), str(trials)]
    run = CliRunner().invoke(cli, [*args, "--out", str(updated), "--json"])
    assert run.exit_code == 0, run.output


def _executed_alone(lib: Library, q: LibrarySequence, start: np.ndarray) -> np.ndarray:
    """Plan the one push ``q`` (alone kept) from ``start`` in an empty room, execute it once
    (no replan, no learning) and return where it moved the object, in its start frame."""
    import dataclasses

    from pushlog.geometry import se2

    world = load_world(MAPS / "empty_15x15.yaml")
    only = dataclasses.replace(
        lib,
        sequences=(*(dataclasses.replace(s, kept=False) for s in lib.sequences if s is not q), q),
    )
    goal = se2.compose(start, q.stats.mean)
    first = plan(world, only, start, goal, PlanParams(), seed=0)
    assert [st.sequence_id for st in first.steps] == [q.sequence_id]
    params = ExecuteParams(max_pushes=1, max_replans=0, learn=False)
    result = execute(world, only, start, goal, first, params, PlanParams(), seed=0)
    (step,) = result.steps
    return se2.relative(np.array(step.start), np.array(step.observed))
