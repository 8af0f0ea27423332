"""The execution policy without a simulator: a kinematic robot behind the Robot interface.

The kinematic robot moves the object exactly as the played sequence's mean says (plus an
offset a test chooses), so the policy's decisions — test, replan, stop — can be pinned on
known numbers. It is a second implementation of ``pushlog.execution.robot.Robot`` (the
first is the simulator's), run against the real planner and OMPL.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlog.execution.monitor import (
    deviation2,
    expected_outcome,
    prediction_threshold,
    relaxed,
    within,
)
from pushlog.execution.params import CHI2_3_95, ExecuteParams
from pushlog.execution.policy import execute_policy
from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import World
from pushlog.types import EventKind
from pushlog.types.library import Library
from pushlog.types.plan import Plan, Status
from tests.conftest import reachable_goal

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


class KinematicRobot:
    """A robot whose pushes move the object by the sequence's mean outcome, exactly.

    ``offsets[k]`` (dx, dy, dθ in the object's frame after the push) is added to push k.
    """

    def __init__(self, lib: Library, obj: np.ndarray, offsets: dict[int, np.ndarray]) -> None:
        self.by_commands = {q.sequence.command.tobytes(): q for q in lib.kept}
        self.obj = np.asarray(obj, dtype=float)
        self.me = se2.compose(self.obj, np.array([-1.0, 0.0, 0.0]))
        self.offsets = offsets
        self.pushes = 0
        self.events: list[tuple[int, int, str, int]] = []
        self.t = 0.0

    exact = True

    def pose(self) -> np.ndarray:
        return self.me.copy()

    def observe(self) -> np.ndarray | None:
        return self.obj.copy()

    def expect(self, pose: np.ndarray) -> None:
        del pose

    def follow(self, path: np.ndarray, speed: float) -> None:
        self.t += float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()) / speed
        self.me = np.asarray(path[-1], dtype=float)

    def stop(self, seconds: float) -> None:
        self.t += seconds

    def play(self, commands: np.ndarray) -> None:
        q = self.by_commands[np.ascontiguousarray(commands).tobytes()]
        after = se2.compose(self.obj, q.stats.mean)
        self.obj = se2.compose(after, self.offsets.get(self.pushes, np.zeros(3)))
        self.me = se2.compose(after, q.sequence.robot_in_object[-1])
        self.pushes += 1
        self.t += len(commands) / 30.0

    def wait_at_rest(self) -> bool:
        return True

    def event(self, kind: int, step: int, detail: str = "", sequence: int = -1) -> None:
        self.events.append((kind, step, detail, sequence))

    def collisions(self) -> list:
        return []

    def elapsed_s(self) -> float:
        return self.t

    def true_object_pose(self) -> np.ndarray | None:
        return self.obj.copy()

    def observation_cov(self) -> np.ndarray:
        return np.zeros((3, 3))

    def goal_margin(self) -> tuple[float, float]:
        return (0.0, 0.0)

    def execution_std(self) -> tuple[float, float, float] | None:
        return None


def _run(
    library: Library,
    offsets: dict[int, np.ndarray],
    max_pushes: int = 12,
    monitor: str = "predictive",
):
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(reachable_goal(library, start), library.kept[0].stats.mean)
    first = plan(world, library, start, goal, PlanParams(), seed=0)
    assert first.status is Status.EXACT
    robot = KinematicRobot(library, start, offsets)
    result = execute_policy(
        robot,
        world,
        library,
        start,
        goal,
        first,
        ExecuteParams(max_pushes=max_pushes, monitor=monitor),
        PlanParams(),
        seed=0,
    )
    return result, robot, first


def test_pushes_that_land_where_expected_follow_the_plan(library: Library) -> None:
    result, robot, first = _run(library, {})
    assert result.success, result.reason
    assert result.replans == 0 and result.pushes == len(first.steps)
    assert [s.sequence_id for s in result.steps] == [s.sequence_id for s in first.steps]
    assert all(s.d2 < 1e-9 and not s.deviated for s in result.steps)
    kinds = [k for k, _, _, _ in robot.events]
    assert kinds.count(EventKind.PUSH_START) == result.pushes == kinds.count(EventKind.AT_REST)
    # a push's events carry its sequence (and its index); the plan's events neither
    pushed = [(st, q) for k, st, _, q in robot.events if k == EventKind.PUSH_START]
    assert pushed == [(i, s.sequence_id) for i, s in enumerate(first.steps)]
    assert all(st == -1 == q for k, st, _, q in robot.events if k == EventKind.TRIAL_START)


def test_a_push_outside_its_ellipse_replans_and_one_inside_does_not(library: Library) -> None:
    q = library.kept[0]
    sd = q.stats.std
    inside = np.array([0.5 * max(sd[0], 0.01), 0.0, 0.0])  # d² ≈ 0.25 < 7.81
    result, _, first = _run(library, {0: inside})
    assert not result.steps[0].deviated and result.steps[0].d2 < CHI2_3_95
    outside = np.array([0.6, 0.0, 0.0])  # 60 cm off: far outside any 3σ ellipse here
    result2, robot2, _ = _run(library, {0: outside}, max_pushes=40)
    assert result2.steps[0].deviated and result2.steps[0].d2 > CHI2_3_95
    assert result2.replans >= 1
    # the next push starts from where the object was seen, not from where the plan said
    assert np.allclose(result2.steps[1].start, result2.steps[0].observed)
    assert any(k == EventKind.TRIAL_START and "replan 1" in d for k, _, d, _ in robot2.events)
    assert result2.success, result2.reason
    assert len(first.steps) >= 1


def test_monitor_on_worked_numbers() -> None:
    # observed 3 cm to the side of the expected pose, σ = 1 cm each way, floor 1 cm:
    # Σ + F = diag(2e-4, 2e-4, (1°)² + (1°)²) → d² = 0.03² / 2e-4 = 4.5
    cov = np.diag([1e-4, 1e-4, math.radians(1.0) ** 2])
    d2 = deviation2(np.array([1.0, 1.03, 0.0]), np.array([1.0, 1.0, 0.0]), cov)
    assert d2 == pytest.approx(4.5)
    # the heading difference is wrapped: 359° off is 1° off
    d2_wrap = deviation2(
        np.array([0.0, 0.0, math.radians(179.5)]), np.array([0.0, 0.0, math.radians(-179.5)]), cov
    )
    assert d2_wrap == pytest.approx(0.5, rel=1e-6)
    # Eqs. 8–9: 5 m from the goal in a map with dmax = 20 m
    p = relaxed(PlanParams(), np.array([5.0, 0.0, 0.0]), np.zeros(3), 20.0, 0.2, math.pi / 9)
    assert p.delta == pytest.approx(5 / 20 + 0.2)
    assert p.omega == pytest.approx(math.pi * 5 / 20 + math.pi / 9)
    assert within(np.array([0.1, 0.1, 0.3]), np.zeros(3), 0.2, math.pi / 9)
    assert not within(np.array([0.1, 0.1, 0.4]), np.zeros(3), 0.2, math.pi / 9)
    assert pytest.approx(7.8147, abs=1e-4) == CHI2_3_95


def test_the_covariance_is_rotated_into_the_map_by_the_start_heading() -> None:
    # spread along the object's own x only; the object faces 45° in the map, so the spread
    # lies along the map's (1, 1) diagonal (a flipped rotation puts it along (1, -1))
    cov = np.diag([0.04, 1e-6, 1e-6])
    start = np.array([0.0, 0.0, math.pi / 4])
    mean, cov_map = expected_outcome(start, np.zeros(3), cov)
    assert np.allclose(mean, start)
    assert cov_map[0, 1] == pytest.approx(0.02, rel=1e-3)
    step = 0.1 / math.sqrt(2)
    along = deviation2(np.array([step, step, math.pi / 4]), mean, cov_map)
    across = deviation2(np.array([step, -step, math.pi / 4]), mean, cov_map)
    assert along < 1.0 < CHI2_3_95 < across


def test_prediction_threshold_on_worked_numbers() -> None:
    # n = 8, p = 3: (9/8) · 3·7/5 · F(0.95; 3, 5), F from the tables = 5.409
    assert prediction_threshold(8) == pytest.approx(9 / 8 * 21 / 5 * 5.409, rel=1e-3)
    assert prediction_threshold(8) == pytest.approx(25.56, abs=0.01)
    # n = 20: (21/20) · 3·19/17 · F(0.95; 3, 17) = 3.197
    assert prediction_threshold(20) == pytest.approx(21 / 20 * 57 / 17 * 3.197, rel=1e-3)
    assert prediction_threshold(3) == prediction_threshold(2) == CHI2_3_95  # not estimable
    ns = [5, 6, 8, 12, 24, 100, 10_000]
    values = [prediction_threshold(n) for n in ns]
    assert values == sorted(values, reverse=True)  # more trials, a tighter region
    assert values[-1] == pytest.approx(CHI2_3_95, rel=2e-3)


def test_prediction_threshold_covers_95_percent_of_new_outcomes() -> None:
    """Seeded Monte Carlo: 8 Gaussian trials give μ̂, Σ̂; a 9th outcome is tested."""
    rng = np.random.default_rng(7)
    n, reps = 8, 40_000
    cov = np.array([[4e-3, 1e-3, 0.0], [1e-3, 2e-3, 5e-4], [0.0, 5e-4, 3e-3]])
    chol = np.linalg.cholesky(cov)
    trials = rng.standard_normal((reps, n, 3)) @ chol.T
    new = rng.standard_normal((reps, 3)) @ chol.T
    mean = trials.mean(axis=1)
    dev = trials - mean[:, None, :]
    s = np.einsum("rni,rnj->rij", dev, dev) / (n - 1)
    e = new - mean
    d2 = np.einsum("ri,rij,rj->r", e, np.linalg.inv(s), e)
    covered = float((d2 <= prediction_threshold(n)).mean())
    assert covered == pytest.approx(0.95, abs=0.005)  # SE 0.0011
    assert float((d2 <= CHI2_3_95).mean()) < 0.75  # the χ² test, on an 8-trial estimate


@pytest.fixture(scope="module")
def library8(tmp_path_factory: pytest.TempPathFactory) -> Library:
    """Scripted pushes with 8 trials each, so the prediction region is wider than χ²."""
    import dataclasses

    from pushlog.apps.ingest import IngestParams, ingest
    from pushlog.apps.samples import SyntheticPush, write_session
    from pushlog.io.topicmap import TopicMap
    from pushlog.library.build import BuildParams, build_library

    configs = [
        SyntheticPush(-1, (-0.9, 0.0, 0.0), 0.4, d, w) for d in (1.0, 2.0) for w in (-0.3, 0.0, 0.3)
    ]
    pushes = [
        dataclasses.replace(p, deceleration=0.6 * (1 + 0.04 * k)) for k in range(8) for p in configs
    ]
    log = tmp_path_factory.mktemp("lib8") / "lib8.bag"
    write_session(log, pushes=pushes, events=False)
    lib = build_library(ingest([log], TopicMap(), IngestParams()), BuildParams())
    assert all(q.stats.n >= 6 for q in lib.kept)
    return lib


def test_an_outcome_between_chi2_and_the_prediction_region_replans_only_under_chi2(
    library8: Library,
) -> None:
    world = load_world(MAPS / "empty_15x15.yaml")
    start = np.array([7.5, 7.5, 0.0])
    first = plan(world, library8, start, reachable_goal(library8, start), PlanParams(), seed=0)
    q = {s.sequence_id: s for s in library8.kept}[first.steps[0].sequence_id]
    # an offset along x whose d² is midway between 7.81 and the sequence's threshold
    after = se2.compose(start, q.stats.mean)
    _, cov_map = expected_outcome(start, q.stats.mean, q.stats.covariance)
    unit = np.array([0.01, 0.0, 0.0])
    d2_unit = deviation2(se2.compose(after, unit), after, cov_map)
    target = (CHI2_3_95 + prediction_threshold(q.stats.n)) / 2
    offset = unit * math.sqrt(target / d2_unit)
    lax, _, _ = _run(library8, {0: offset}, max_pushes=30)
    strict, _, _ = _run(library8, {0: offset}, max_pushes=30, monitor="chi2")
    for r in (lax, strict):
        assert r.steps[0].d2 == pytest.approx(target, rel=0.05)
    assert not lax.steps[0].deviated and lax.steps[0].threshold == prediction_threshold(q.stats.n)
    assert strict.steps[0].deviated and strict.steps[0].threshold == CHI2_3_95
    assert strict.replan_causes[0] == "deviation"
    assert "deviation" not in lax.replan_causes[:1]


def test_the_policy_does_not_import_the_simulator() -> None:
    code = "import pushlog.execution.policy, sys; print('pybullet' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "False"


@pytest.mark.parametrize(
    ("replan_goal", "margin", "strict"),
    [
        ("relaxed", (0.0, 0.0), False),
        ("strict", (0.0, 0.0), True),
        ("strict", (0.05, 0.1), True),  # a camera's goal margin: plan to where it stops
        ("auto", (0.0, 0.0), True),  # exact observation
        ("auto", (0.05, 0.1), False),  # through a camera: the paper's, until measured
    ],
)
def test_a_replan_plans_to_relaxed_or_strict_goal_tolerances(
    library: Library, replan_goal: str, margin: tuple[float, float], strict: bool
) -> None:
    """Eqs. 8–9 relax a replan's goal with the distance still to go; "strict" keeps δ, ω
    (less the camera's margin), "auto" is strict only for a robot that observes exactly."""
    from pushlog.execution.policy import replan

    world = load_world(MAPS / "empty_15x15.yaml")
    observed = np.array([4.0, 7.5, 0.0])
    goal = np.array([9.0, 7.5, 0.0])  # 5 m to go
    params = ExecuteParams(replan_goal=replan_goal, aim=1.0)  # the tolerances themselves
    robot = se2.compose(observed, np.array([-1.0, 0.0, 0.0]))
    out = replan(world, library, observed, goal, PlanParams(), params, 0, robot, margin)
    assert out.status is Status.EXACT
    asked = out.params["plan"]
    expected = relaxed(PlanParams(), observed, goal, world.dmax, 0.2, math.pi / 9)
    if strict:
        tolerance = (0.2 - margin[0], math.pi / 9 - margin[1])
        assert (asked["delta"], asked["omega"]) == pytest.approx(tolerance)
        assert within(out.steps[-1].expected, goal, *tolerance)
    else:
        assert asked["delta"] == pytest.approx(expected.delta) and expected.delta > 0.4
        assert asked["omega"] == pytest.approx(expected.omega)


@pytest.mark.parametrize(
    ("observed", "margin", "tolerance"),
    [
        # inside the relaxed region (its ω grows to 0.364) but 0.36 rad off: plan to δ, ω
        # (not less the margin: outside δ, ω the strict region is already a step further)
        ((8.9, 7.5, 0.36), (0.05, 0.1), (0.2, math.pi / 9)),
        # inside δ, ω too, but not by a camera's margin: plan to δ − 0.05, ω − 0.1
        ((8.82, 7.5, 0.0), (0.05, 0.1), (0.15, math.pi / 9 - 0.1)),
    ],
)
def test_a_replan_inside_its_relaxed_goal_plans_to_the_region_it_is_outside_of(
    library: Library,
    observed: tuple[float, float, float],
    margin: tuple[float, float],
    tolerance: tuple[float, float],
) -> None:
    """A relaxed replan from where the relaxed goal already holds would plan no push: it
    plans to the strict tolerances, and inside those to the camera's margin."""
    from pushlog.execution.policy import replan

    world = load_world(MAPS / "empty_15x15.yaml")
    obs, goal = np.array(observed), np.array([9.0, 7.5, 0.0])
    wide = relaxed(PlanParams(), obs, goal, world.dmax, 0.2, math.pi / 9)
    assert within(obs, goal, wide.delta, wide.omega)  # the case: the relaxed goal holds
    assert not within(obs, goal, *tolerance)  # and the one planned to does not
    params = ExecuteParams(replan_goal="relaxed", aim=1.0)
    robot = se2.compose(obs, np.array([-1.0, 0.0, 0.0]))
    out = replan(world, library, obs, goal, PlanParams(), params, 0, robot, margin)
    asked = out.params["plan"]
    assert (asked["delta"], asked["omega"]) == pytest.approx(tolerance)


@pytest.mark.parametrize("replan_goal", ["strict", "relaxed"])
def test_plans_and_replans_aim_inside_the_goal_by_the_aim_fraction(
    library: Library, replan_goal: str
) -> None:
    """With aim a, the loop's plans end within a·δ and a·ω of the goal (the strict or the
    relaxed region scaled), the first plan too; the baseline's first plan is the paper's."""
    from pushlog.execution.policy import first_plan, replan

    world = load_world(MAPS / "empty_15x15.yaml")
    observed, goal = np.array([4.0, 7.5, 0.0]), np.array([9.0, 7.5, 0.0])
    robot = se2.compose(observed, np.array([-1.0, 0.0, 0.0]))
    wide = relaxed(PlanParams(), observed, goal, world.dmax, 0.2, math.pi / 9)
    region = (0.2, math.pi / 9) if replan_goal == "strict" else (wide.delta, wide.omega)
    for aim in (0.5, 0.3):
        params = ExecuteParams(replan_goal=replan_goal, aim=aim)
        out = replan(world, library, observed, goal, PlanParams(), params, 0, robot)
        assert out.status is Status.EXACT
        asked = out.params["plan"]
        assert (asked["delta"], asked["omega"]) == pytest.approx((aim * region[0], aim * region[1]))
        assert within(out.steps[-1].expected, goal, aim * region[0], aim * region[1])
        first = first_plan(world, library, observed, goal, PlanParams(), params, 0)
        told = first.params["plan"]
        assert (told["delta"], told["omega"]) == pytest.approx((0.2 * aim, math.pi / 9 * aim))
    paper = ExecuteParams(planner="baseline", aim=0.5)
    base = first_plan(world, library, observed, goal, PlanParams(), paper, 0)
    assert (base.params["plan"]["delta"], base.params["plan"]["omega"]) == pytest.approx(
        (0.2, math.pi / 9)
    )


def test_an_aim_that_is_no_fraction_is_a_one_line_error() -> None:
    from pushlog.errors import ConfigError

    for bad in (0.0, -0.5, 1.5, math.nan):
        with pytest.raises(ConfigError, match="--aim"):
            ExecuteParams(aim=bad)
    assert ExecuteParams(aim=1.0).aim == 1.0


# ---- the monitor and the re-test, each against numbers computed here (scipy, shapely) ----


def _with_spread(lib: Library, n: int, std: tuple[float, float, float]) -> Library:
    """``lib`` with every sequence's outcome spread set to ``std`` from ``n`` trials."""
    import dataclasses

    from pushlog.types import OutcomeStats

    cov = np.diag(np.square(std))
    return dataclasses.replace(
        lib,
        sequences=tuple(
            dataclasses.replace(s, stats=OutcomeStats(n, s.stats.mean, cov * (n - 1)))
            for s in lib.sequences
        ),
    )


class _Unrested(KinematicRobot):
    """A kinematic robot whose object is still moving when the wait for rest gives up."""

    def wait_at_rest(self) -> bool:
        return False


def _execute(
    lib: Library,
    robot: KinematicRobot,
    start: np.ndarray,
    goal: np.ndarray,
    world_name: str = "empty_15x15.yaml",
    world: World | None = None,
    **params: object,
):
    world = world if world is not None else load_world(MAPS / world_name)
    first = plan(world, lib, start, goal, PlanParams(), seed=0)
    assert first.status is Status.EXACT, first.message
    return execute_policy(
        robot, world, lib, start, goal, first, ExecuteParams(**params), PlanParams(), seed=0
    ), first


def _oracle_threshold(n: int) -> float:
    """The 95 % region of a new outcome given n trials; χ²₃ when n ≤ 3 (from scipy, here)."""
    from scipy import stats

    if n <= 3:
        return float(stats.chi2.ppf(0.95, 3))
    return (n + 1) / n * 3 * (n - 1) / (n - 3) * float(stats.f.ppf(0.95, 3, n - 3))


@pytest.mark.parametrize("n", [3, 4, 8, 100])
@pytest.mark.parametrize("side", [-1, 1])
def test_the_monitor_flags_exactly_above_its_threshold(library: Library, n: int, side: int) -> None:
    """A push that lands d² = T · (1 ± 1 %) from its mean: a deviation only above T."""
    sigma = 0.05
    lib = _with_spread(library, n, (sigma, sigma, sigma))
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(se2.compose(start, lib.kept[2].stats.mean), lib.kept[2].stats.mean)
    t = _oracle_threshold(n)
    d2 = t * (1 + side * 0.01)
    # isotropic in x, y: d² = dx² / (σ² + floor²) for a shift dx along the object's x axis
    dx = math.sqrt(d2 * (sigma**2 + 0.01**2))
    robot = KinematicRobot(lib, start, {0: np.array([dx, 0.0, 0.0])})
    result, _ = _execute(lib, robot, start, goal, max_pushes=1)
    step = result.steps[0]
    assert step.threshold == pytest.approx(t, rel=1e-9)
    assert step.d2 == pytest.approx(d2, rel=1e-6)
    assert step.deviated is (side > 0)


def test_the_paper_monitor_uses_chi2_whatever_the_trials(library: Library) -> None:
    lib = _with_spread(library, 8, (0.05, 0.05, 0.05))
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(se2.compose(start, lib.kept[2].stats.mean), lib.kept[2].stats.mean)
    dx = math.sqrt(_oracle_threshold(3) * 1.01 * (0.05**2 + 0.01**2))
    robot = KinematicRobot(lib, start, {0: np.array([dx, 0.0, 0.0])})
    result, _ = _execute(lib, robot, start, goal, max_pushes=1, monitor="chi2")
    assert result.steps[0].threshold == pytest.approx(_oracle_threshold(3), rel=1e-9)
    assert result.steps[0].deviated


def test_an_object_that_never_comes_to_rest_is_a_deviation(library: Library) -> None:
    """Exactly where the plan expected it (d² = 0), but still moving: replan, not go on."""
    start = np.array([7.5, 7.5, 0.0])
    mean = library.kept[2].stats.mean
    goal = se2.compose(se2.compose(se2.compose(start, mean), mean), mean)
    for robot, deviated in (
        (KinematicRobot(library, start, {}), False),
        (_Unrested(library, start, {}), True),
    ):
        result, _ = _execute(library, robot, start, goal, max_pushes=2)
        assert result.steps[0].d2 == pytest.approx(0.0, abs=1e-9)
        assert result.steps[0].deviated is deviated
        assert (result.replan_causes[:1] == ["deviation"]) is deviated


def test_a_push_inside_its_region_that_makes_the_next_step_collide_replans(
    library: Library,
) -> None:
    """Push 0 lands 0.3 m off towards a wall, inside its prediction region; from there the
    next push's 3σ outcome overlaps the wall (exact geometry): the re-test must replan with
    cause "not achievable" instead of pushing it."""
    import dataclasses

    from pushlog.planning.world import polygon_at, scene_world

    std = (0.05, 0.1, 0.05)
    straight = [
        s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6
    ]
    lib = _with_spread(library, 8, std)
    keep = {s.sequence_id for s in straight}
    lib = dataclasses.replace(
        lib,
        sequences=tuple(dataclasses.replace(s, kept=s.sequence_id in keep) for s in lib.sequences),
    )
    half = float(lib.object_footprint[:, 1].max())
    start = np.array([3.0, 5.0, 0.0])
    wall = 5.0 + half + 0.45  # the planned pushes pass 0.45 m from the wall
    world = scene_world(
        {
            "size": [10.0, 10.0],
            "obstacles": [{"box": {"center": [5.0, wall + 0.25], "size": [8.0, 0.5]}}],
        },
        Path("wall"),
    )
    far = max(straight, key=lambda s: s.stats.mean[0]).stats.mean
    goal = se2.compose(se2.compose(start, far), far)
    robot = KinematicRobot(lib, start, {0: np.array([0.0, 0.3, 0.0])})
    result, first = _execute(lib, robot, start, goal, world=world, max_pushes=3)
    assert len(first.steps) >= 2
    # the oracle: push 0 inside its region, and the next step's +3σ_y outcome from where the
    # object rests overlaps the wall
    assert not result.steps[0].deviated
    observed = np.array(result.steps[0].observed)
    nxt = {s.sequence_id: s for s in lib.sequences}[first.steps[1].sequence_id]
    edge = se2.compose(observed, nxt.stats.mean + np.array([0.0, 3 * std[1], 0.0]))
    assert not world.exact_free(polygon_at(lib.object_footprint, edge))
    aborted = [e for e in robot.events if e[0] == EventKind.TRIAL_ABORTED]
    assert aborted and "not achievable" in aborted[0][2]
    assert aborted[0][1] == -1  # the plan given up, not a trial of it
    assert aborted[0][2].endswith("(before push 1): replan")
    assert result.replan_causes[:1] == ["not achievable"]


def test_relaxed_goal_tolerances_on_worked_numbers() -> None:
    """Eqs. 8–9 by hand: 5 m still to go in a 15 m × 15 m map (dmax = 21.21 m)."""
    dmax = math.hypot(15.0, 15.0)
    out = relaxed(
        PlanParams(), np.array([4.0, 7.5, 0.3]), np.array([9.0, 7.5, -0.2]), dmax, 0.2, math.pi / 9
    )
    assert out.delta == pytest.approx(5.0 / 21.2132 + 0.2, rel=1e-5)  # 0.4357 m
    assert out.omega == pytest.approx(math.pi * 5.0 / 21.2132 + math.pi / 9, rel=1e-5)


def test_within_the_goal_includes_its_boundary() -> None:
    """ "Within 0.2 m and π/9": a pose exactly that far away is placed."""
    goal = np.array([0.0, 0.0, 0.0])
    at_edge = np.array([0.2, 0.0, 0.25])
    off = float(abs(se2.wrap(at_edge[2] - goal[2])))  # 0.25 up to the wrap's rounding
    assert within(at_edge, goal, 0.2, off)
    assert not within(at_edge, goal, 0.199, off) and not within(at_edge, goal, 0.2, off - 1e-3)


class _Stuck(KinematicRobot):
    """A kinematic robot for which the pushes of ``dead`` sequences do not move the object
    (the robot drives its commands, the object stays where it was)."""

    def __init__(self, lib: Library, obj: np.ndarray, dead: set[int]) -> None:
        super().__init__(lib, obj, {})
        self.dead = dead

    def play(self, commands: np.ndarray) -> None:
        q = self.by_commands[np.ascontiguousarray(commands).tobytes()]
        if q.sequence_id not in self.dead:
            super().play(commands)
            return
        self.me = se2.compose(self.obj, q.sequence.robot_in_object[0])
        self.pushes += 1
        self.t += len(commands) / 30.0


def _repeats(steps: list, tolerance: tuple[float, float] = (0.05, math.radians(5))) -> int:
    """Count the pushes of a sequence from (nearly) where the same sequence already failed."""
    count = 0
    for j, later in enumerate(steps):
        for earlier in steps[:j]:
            moved = not within(np.array(earlier.observed), np.array(earlier.start), *tolerance)
            if (
                earlier.sequence_id == later.sequence_id
                and not moved
                and within(np.array(later.start), np.array(earlier.start), *tolerance)
            ):
                count += 1
                break
    return count


@pytest.mark.parametrize("monitor", ["predictive", "chi2"])
def test_a_push_that_does_not_move_the_object_is_not_repeated_from_there(
    library: Library, monitor: str
) -> None:
    """The longest straight push does nothing when executed; the first plan uses it. Each
    replan from the same pose must choose something else, and the run still places."""
    straight = max(
        (s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(se2.compose(start, straight.stats.mean), straight.stats.mean)
    robot = _Stuck(library, start, {straight.sequence_id})
    result, first = _execute(library, robot, start, goal, max_pushes=20, monitor=monitor)
    assert straight.sequence_id in [s.sequence_id for s in first.steps]
    assert any(s.sequence_id == straight.sequence_id for s in result.steps)  # it was tried
    assert _repeats(result.steps) == 0, [(s.sequence_id, s.start) for s in result.steps]
    assert result.success, result.reason


def test_when_only_a_failed_push_is_left_the_run_stops_after_a_few_tries(
    library: Library,
) -> None:
    """The one kept sequence does not move the object: tried max_repeats (3) times from the
    same pose, then the run ends as stuck instead of replanning it up to the replan limit."""
    import dataclasses

    straight = max(
        (s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )
    lib = dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(s, kept=s.sequence_id == straight.sequence_id)
            for s in library.sequences
        ),
    )
    start = np.array([7.5, 7.5, 0.0])
    goal = se2.compose(se2.compose(start, straight.stats.mean), straight.stats.mean)
    robot = _Stuck(lib, start, {straight.sequence_id})
    # without learning: with it, the first no-motion push moves the sequence's mean and
    # spread so far that no plan is left (test_a_push_that_did_nothing_is_learned_…)
    result, _ = _execute(lib, robot, start, goal, max_pushes=30, learn=False)
    assert result.reason.startswith("stuck"), result.reason
    assert result.pushes == ExecuteParams().max_repeats and result.replans < result.pushes


class _LookingRobot:
    """A robot that sees the object only after ``blind`` looks; records where it went."""

    def __init__(self, blind: int) -> None:
        self.blind = blind
        self.looks = 0
        self.went: list[np.ndarray] = []
        self.froms: list[np.ndarray] = []
        self.speeds: list[float] = []

    def pose(self) -> np.ndarray:
        return np.array([0.0, 0.0, 2.0])

    def follow(self, path: np.ndarray, speed: float) -> None:
        self.went.append(np.asarray(path)[-1].copy())
        self.froms.append(np.asarray(path)[0].copy())
        self.speeds.append(speed)

    def observe(self) -> np.ndarray | None:
        self.looks += 1
        return np.array([1.2, 0.1, 0.3]) if self.looks > self.blind else None


def test_looking_again_backs_off_and_turns_to_either_side() -> None:
    """Lost from view at (1, 0): back off to 0.3 m farther than the robot was (-0.3, 0),
    face the last position, then 30°, 60° and 90° to either side — worked by hand."""
    from pushlog.execution.policy import look_again

    robot = _LookingRobot(blind=3)
    seen = look_again(robot, np.array([1.0, 0.0, 0.0]))  # type: ignore[arg-type]
    assert seen is not None and np.allclose(seen, [1.2, 0.1, 0.3])
    headings = [0.0, 30.0, -30.0, 60.0]
    assert len(robot.went) == 4
    for went, h in zip(robot.went, headings, strict=True):
        np.testing.assert_allclose(went, [-0.3, 0.0, math.radians(h)], atol=1e-12)
    assert robot.speeds == [0.3] * 4
    never = _LookingRobot(blind=100)
    assert look_again(never, np.array([1.0, 0.0, 0.0])) is None  # type: ignore[arg-type]
    assert [round(math.degrees(p[2])) for p in never.went] == [0, 30, -30, 60, -60, 90, -90]
    # from where the object was (no direction to back off in): 0.3 m along +x
    here = _LookingRobot(blind=0)
    here.pose = lambda: np.array([1.0, 0.0, 0.0])  # type: ignore[method-assign]
    look_again(here, np.array([1.0, 0.0, 0.0]))  # type: ignore[arg-type]
    np.testing.assert_allclose(here.went[0][:2], [1.0, 0.0], atol=1e-12)


def test_the_json_summary_holds_every_field_but_the_bulky_ones_and_the_version(
    library: Library,
) -> None:
    import dataclasses
    import json

    import pushlog

    result, _, _ = _run(library, {})
    d = result.to_json()
    fields = {f.name for f in dataclasses.fields(result)} - {"expected", "plans", "library"}
    assert set(d) == fields | {"pushlog_version"}
    assert d["pushlog_version"] == pushlog.__version__
    assert d["pushes"] == result.pushes and d["success"] == result.success
    json.dumps(d)  # plain JSON
    assert result.plans, "to_json must not empty the result itself"


def test_the_first_plan_is_the_planners_with_its_seed_and_tries(library: Library) -> None:
    """With a start the planner accepts, the first plan is exactly plan_shortest's with the
    same seed and tries (seeds that give different plans, so that either is noticed)."""
    from pushlog.execution.policy import first_plan
    from pushlog.planning.planner import plan_shortest

    world = load_world(MAPS / "cluttered_room.yaml")
    start, goal = np.array([4.5, 5.2, 0.0]), np.array([8.5, 4.8, 0.0])
    p, e = PlanParams(), ExecuteParams(aim=1.0)  # the tolerances themselves (aim: its test)

    def key(q: Plan) -> list[int]:
        return [s.sequence_id for s in q.steps]

    ours = {
        (seed, tries): key(first_plan(world, library, start, goal, p, e, seed, tries))
        for seed, tries in ((0, 1), (2, 1), (0, 2))
    }
    theirs = {
        (seed, tries): key(plan_shortest(world, library, start, goal, p, seed, tries=tries))
        for seed, tries in ((0, 1), (2, 1), (0, 2))
    }
    assert ours == theirs
    # the seeds and the tries matter here: 6 pushes with one try of seed 0, 5 with two
    assert theirs[(0, 1)] != theirs[(2, 1)] and theirs[(0, 1)] != theirs[(0, 2)]
    assert key(first_plan(world, library, start, goal, p, e, 0)) == theirs[(0, 1)]


def test_looking_again_from_anywhere_backs_off_along_the_line_and_faces_the_object() -> None:
    """Off-axis: the look-out spot lies on the ray from the object's last position through
    the robot, 0.3 m farther than the robot; every heading is taken facing the object
    (geometry checked without the formula), and the first move starts where the robot is."""
    from pushlog.execution.policy import look_again

    robot = _LookingRobot(blind=100)
    here, last = np.array([0.5, 2.0, 1.0]), np.array([2.0, 1.0, 0.0])
    robot.pose = here.copy  # type: ignore[method-assign]
    look_again(robot, last)  # type: ignore[arg-type]
    spot = robot.went[0][:2]
    out, back = here[:2] - last[:2], spot - last[:2]
    assert np.linalg.norm(back) == pytest.approx(np.linalg.norm(out) + 0.3)
    assert abs(out[0] * back[1] - out[1] * back[0]) < 1e-9 and out @ back > 0
    to_object = (last[:2] - spot) / np.linalg.norm(last[:2] - spot)
    facing = robot.went[0][2]
    np.testing.assert_allclose([math.cos(facing), math.sin(facing)], to_object, atol=1e-12)
    np.testing.assert_allclose(robot.froms[0], here, atol=1e-12)
    for went in robot.went:
        np.testing.assert_allclose(went[:2], spot, atol=1e-12)  # turning on the spot


def test_a_start_inside_the_margin_but_free_is_planned_from_a_touching_one_is_not(
    library: Library,
) -> None:
    """The object is where it is: 2 cm from a box (inside the planner's 6 cm safety margin,
    free on the exact polygons) the planner refuses the start and the first plan plans from
    it anyway; overlapping the box by 1 cm (shapely says so) it stays refused."""
    from pushlog.execution.policy import first_plan
    from pushlog.planning.planner import plan_shortest
    from pushlog.planning.world import polygon_at

    world = load_world(MAPS / "cluttered_room.yaml")  # a box spans y 2.5–3.5 at x 2–4
    half = float(library.object_footprint[:, 1].max())
    goal = np.array([6.0, 5.5, 0.0])
    for gap, free in ((0.02, True), (-0.01, False)):
        start = np.array([3.0, 3.5 + half + gap, 0.0])
        assert world.exact_free(polygon_at(library.object_footprint, start)) is free
        refused = plan_shortest(world, library, start, goal, PlanParams(), 0)
        assert refused.status is Status.INVALID_START
        first = first_plan(world, library, start, goal, PlanParams(), ExecuteParams(aim=1.0), 0)
        if free:
            assert first.status is Status.EXACT and first.steps
            np.testing.assert_allclose(first.start, start)
            # planned with the run's seed and tries (other ones plan otherwise here)
            mine = first_plan(
                world, library, start, goal, PlanParams(), ExecuteParams(aim=1.0), 5, 3
            )
            want = plan_shortest(
                world, library, start, goal, PlanParams(), 5, tries=3, check_start=False
            )
            ids = [s.sequence_id for s in want.steps]
            assert [s.sequence_id for s in mine.steps] == ids
            for seed, tries in ((0, 3), (5, 1)):
                other = plan_shortest(
                    world, library, start, goal, PlanParams(), seed, tries=tries,
                    check_start=False,
                )  # fmt: skip
                assert [s.sequence_id for s in other.steps] != ids
        else:
            assert first.status is Status.INVALID_START


@pytest.mark.parametrize(
    ("zeta", "clearance", "ladder"),
    [
        (3.0, 0.1, ((3.0, 0.1), (3.0, 0.0), (1.0, 0.0), (0.0, 0.0))),
        (3.0, 0.0, ((3.0, 0.0), (1.0, 0.0), (0.0, 0.0))),  # no clearance to drop: no repeat
        (1.0, 0.0, ((1.0, 0.0), (0.0, 0.0))),
    ],
)
def test_a_hemmed_in_replan_drops_the_clearance_then_zeta_to_1_then_0(
    zeta: float, clearance: float, ladder: tuple[tuple[float, float], ...]
) -> None:
    """docs/method.md: less margin one step at a time, each (ζ, clearance) tried once."""
    from pushlog.execution.policy import _rungs

    assert _rungs(PlanParams(zeta=zeta, clearance=clearance)) == ladder


def _used_finals(q: object) -> np.ndarray:
    return np.array([t.final for t in q.trials if t.used])  # type: ignore[attr-defined]


def test_each_executed_push_is_merged_into_the_runs_working_library(library: Library) -> None:
    """After the run each sequence's statistics are those of its recorded trials and the
    run's pushes of it (mean and covariance by numpy, not the Welford code), the monitor of
    a sequence's second push uses n + 1 trials, and learn=False leaves the library as is."""
    start = np.array([3.0, 7.5, 0.0])
    goal = np.array([11.0, 8.0, 0.5])
    offsets = {k: np.array([0.02 * (-1) ** k, 0.015, 0.01 * k]) for k in range(12)}
    result, _ = _execute(library, KinematicRobot(library, start, offsets), start, goal)
    assert result.pushes >= 3
    learned = {q.sequence_id: q for q in result.library.sequences}
    recorded = {q.sequence_id: q for q in library.sequences}
    outcomes: dict[int, list[np.ndarray]] = {}
    for st in result.steps:
        assert st.learned  # at rest, no contact, not an outlier: every push is a trial
        x = se2.relative(np.array(st.start), np.array(st.observed))
        outcomes.setdefault(st.sequence_id, []).append(x)
        seen_before = len(outcomes[st.sequence_id]) - 1
        n = recorded[st.sequence_id].stats.n + seen_before
        assert st.threshold == pytest.approx(_oracle_threshold(n))
    assert any(len(v) > 1 for v in outcomes.values())  # a sequence pushed twice
    for sid, q in learned.items():
        xs = np.vstack([_used_finals(recorded[sid]), *outcomes.get(sid, [])])
        assert q.stats.n == len(xs)
        np.testing.assert_allclose(q.stats.mean, xs.mean(axis=0), atol=1e-9)
        np.testing.assert_allclose(q.stats.covariance, np.cov(xs.T, ddof=1), atol=1e-9)
        assert q.kept == recorded[sid].kept
    plain, _ = _execute(library, KinematicRobot(library, start, offsets), start, goal, learn=False)
    assert plain.library is library and not any(st.learned for st in plain.steps)


def test_a_botched_push_is_recorded_but_not_merged(library: Library) -> None:
    """A push that lands 1 m off (robust z among the sequence's ≥ 5 trials) is not a trial;
    one 10 cm off is."""
    from pushlog.library.build import BuildParams, merge_executed_push

    q = max(library.kept, key=lambda s: s.stats.mean[0])
    assert q.stats.n == 3
    for dx in (0.01, -0.01):
        q = merge_executed_push(q, q.stats.mean + np.array([dx, 0.0, 0.0]), BuildParams())
        assert q.trials[-1].used and q.trials[-1].origin == "executed"
    assert q.stats.n == 5
    near = merge_executed_push(q, q.stats.mean + np.array([0.1, 0.0, 0.0]), BuildParams())
    assert near.stats.n == 6 and near.trials[-1].used
    bad = merge_executed_push(q, q.stats.mean + np.array([1.0, 0.0, 0.0]), BuildParams())
    assert bad.stats.n == q.stats.n and not bad.trials[-1].used
    np.testing.assert_array_equal(bad.stats.mean, q.stats.mean)
    assert "outlier" in bad.trials[-1].reason


def test_a_push_that_did_nothing_is_learned_and_not_planned_again(library: Library) -> None:
    """The longest straight push does not move the object here. Learned, its mean falls
    towards zero; the replan from the same pose picks something else at once (never the
    dead push twice from one pose), and the run's library shows the dead push's trials."""
    start = np.array([7.5, 7.5, 0.0])
    straight = max(
        (s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )
    goal = se2.compose(se2.compose(start, straight.stats.mean), straight.stats.mean)
    robot = _Stuck(library, start, {straight.sequence_id})
    result, first = _execute(library, robot, start, goal, max_pushes=30)
    assert first.steps[0].sequence_id == straight.sequence_id
    dead = [st for st in result.steps if st.sequence_id == straight.sequence_id]
    assert dead and all(st.learned for st in dead)
    q = next(s for s in result.library.sequences if s.sequence_id == straight.sequence_id)
    assert q.stats.n == straight.stats.n + len(dead)
    assert q.stats.mean[0] < straight.stats.mean[0] * straight.stats.n / q.stats.n + 1e-9
    assert _repeats(result.steps) == 0
    # spread beyond the reliability filter's 0.2 m, and still kept: whether a push is kept
    # stays the recording's decision (the run must not lose its one way out)
    assert q.stats.std[0] > 0.2 and q.kept


def _only(library: Library, sid: int) -> Library:
    import dataclasses

    return dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(s, kept=s.sequence_id == sid) for s in library.sequences
        ),
    )


def _vague(library: Library, sid: int, mean: tuple[float, ...], std: float) -> Library:
    """``library`` with sequence ``sid``'s outcome made vague: a mean within a few σ of
    standing still (as a recorded nudge: 8 cm, σ 6–10 cm), so that no motion at all lies
    inside its prediction region."""
    import dataclasses

    from pushlog.types import OutcomeStats

    n = 8
    stats = OutcomeStats(n, np.array(mean), np.diag([std**2, std**2, 0.05**2]) * (n - 1))
    return dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(s, stats=stats) if s.sequence_id == sid else s
            for s in library.sequences
        ),
    )


def test_a_push_that_leaves_the_object_where_it_was_is_not_pushed_again_from_there(
    library: Library,
) -> None:
    """A plan of the same vague push twice: the first does not move the object, and its
    no-motion d² passes the monitor. Pushing the plan's next step from the same pose would
    do the same; the run must replan (cause "no motion") without it instead."""
    from pushlog.execution.monitor import deviation2, expected_outcome

    straight = max(
        (s for s in library.kept if abs(s.stats.mean[1]) < 1e-6 and abs(s.stats.mean[2]) < 1e-6),
        key=lambda s: s.stats.mean[0],
    )
    lib = _vague(library, straight.sequence_id, tuple(straight.stats.mean), 0.25)
    q = next(s for s in lib.sequences if s.sequence_id == straight.sequence_id)
    start = np.array([7.5, 7.5, 0.0])
    exp, cov = expected_outcome(start, q.stats.mean, q.stats.covariance)
    assert deviation2(start, exp, cov) < _oracle_threshold(8)  # standing still looks fine
    goal = se2.compose(se2.compose(start, q.stats.mean), q.stats.mean)
    # the first plan made with that push alone: it twice
    only = _only(lib, straight.sequence_id)
    world = load_world(MAPS / "empty_15x15.yaml")
    first = plan(world, only, start, goal, PlanParams(), seed=0)
    assert [s.sequence_id for s in first.steps] == [straight.sequence_id] * 2, first.message
    robot = _Stuck(lib, start, {straight.sequence_id})
    params = ExecuteParams(max_pushes=20, learn=False)
    result = execute_policy(robot, world, lib, start, goal, first, params, PlanParams(), seed=0)
    assert result.steps[0].sequence_id == straight.sequence_id and not result.steps[0].deviated
    assert _repeats(result.steps) == 0, [(s.sequence_id, s.start) for s in result.steps]
    assert result.replan_causes[0] == "no motion"
    assert result.success, result.reason


class _Bumping(KinematicRobot):
    """A kinematic robot that reports a contact of each body on every approach and push."""

    def __init__(self, lib: Library, obj: np.ndarray) -> None:
        super().__init__(lib, obj, {})
        self.contacts: list[object] = []
        self.paths: list[list[np.ndarray]] = [[]]  # the approach paths of each push

    def follow(self, path: np.ndarray, speed: float) -> None:
        from pushlog.execution.robot import Contact

        super().follow(path, speed)
        self.paths[-1].append(np.asarray(path, dtype=float))
        self.contacts += [Contact(self.t, b, "wall", 0.0, 0.0) for b in ("robot", "object")]

    def play(self, commands: np.ndarray) -> None:
        from pushlog.execution.robot import Contact

        super().play(commands)
        self.paths.append([])
        self.contacts += [Contact(self.t, b, "obstacle 0", 0.0, 0.0) for b in ("robot", "object")]

    def collisions(self) -> list:
        return list(self.contacts)


def _shapely_clearance(world: World, outline: np.ndarray, poses: np.ndarray) -> float:
    """The oracle: the least distance from the outline placed at ``poses`` to the walls and
    obstacles, by shapely, placing the outline by hand (not through pushlog's geometry)."""
    import shapely

    x0, y0, x1, y1 = world.bounds
    walls = shapely.box(x0, y0, x1, y1).exterior
    out = math.inf
    for x, y, th in np.atleast_2d(poses):
        c, s = math.cos(th), math.sin(th)
        ring = [(x + c * u - s * v, y + s * u + c * v) for u, v in outline]
        poly = shapely.Polygon(ring)
        out = min(out, walls.distance(poly), *(poly.distance(o) for o in world.obstacles))
    return out


def test_each_contact_gets_its_step_phase_body_and_the_clearance_the_plan_left(
    library: Library,
) -> None:
    """docs/method.md (collisions): a contact onset in an approach is measured against the
    robot's planned path (the robot) or the object at rest (the object); one in a push
    against the step's keyframes (the object's, and the robot's in them). Clearances by
    shapely in the test; every contact attributed once, in order."""
    world = load_world(MAPS / "small_room.yaml")
    assert world.obstacles  # exact polygons: the clearances are shapely's
    start = np.array([3.0, 2.6, math.pi / 2])  # facing the table at (3, 4.5)
    goal = reachable_goal(library, start)
    robot = _Bumping(library, start)
    result, _ = _execute(library, robot, start, goal, world=world, max_pushes=3)
    assert result.pushes >= 1
    log = result.collision_log
    assert len(log) == len(robot.contacts) == result.collisions
    by_id = {q.sequence_id: q for q in library.sequences}
    obj_fp, rob_fp = np.asarray(library.object_footprint), np.asarray(library.robot_footprint)
    for k, st in enumerate(result.steps):
        q = by_id[st.sequence_id]
        mine = [c for c in log if c.step == k]
        at = np.asarray(st.start)
        keys = q.sequence.keyframes
        obj = se2.compose(at, q.sequence.object_in_start[keys])
        rob = se2.compose(obj, q.sequence.robot_in_object[keys])
        want = {
            ("approach", "robot"): _shapely_clearance(world, rob_fp, np.vstack(robot.paths[k])),
            ("approach", "object"): _shapely_clearance(world, obj_fp, at),
            ("push", "robot"): _shapely_clearance(world, rob_fp, rob),
            ("push", "object"): _shapely_clearance(world, obj_fp, obj),
        }
        # the push heads for the table: its keyframes come closer than the object at rest
        assert want[("push", "object")] < want[("approach", "object")] - 0.1
        for phase in ("approach", "push"):  # the two bodies' numbers cannot stand in for each other
            assert want[(phase, "robot")] != pytest.approx(want[(phase, "object")], abs=1e-3)
        got = {(c.phase, c.body): c for c in mine}
        assert set(got) == set(want)
        assert len(mine) == 2 * len(robot.paths[k]) + 2
        assert (st.approach_collisions, st.push_collisions) == (2 * len(robot.paths[k]), 2)
        for key, c in got.items():
            assert c.obstacle == ("wall" if key[0] == "approach" else "obstacle 0")
            assert c.planned_clearance_m == pytest.approx(want[key], abs=1e-9), key


@pytest.mark.parametrize("limit", [1, 3])
def test_the_replan_limit_allows_exactly_that_many_replans(library: Library, limit: int) -> None:
    """Every push lands 0.4 m off (a deviation each time): the run replans after each, and
    ends with exactly ``limit`` replans, ``limit`` + 1 plans and the limit's reason."""
    start = np.array([4.0, 7.5, 0.0])
    goal = np.array([11.0, 7.5, 0.0])
    offsets = {k: np.array([0.0, 0.4, 0.0]) for k in range(40)}
    robot = KinematicRobot(library, start, offsets)
    result, _ = _execute(
        library, robot, start, goal, max_pushes=40, max_replans=limit, learn=False
    )  # learning would widen the regions until 0.4 m passes
    assert result.reason == f"replan limit {limit} reached"
    assert result.replans == limit and len(result.plans) == limit + 1
    assert all(st.deviated for st in result.steps)
    assert result.pushes == limit + 1  # one push per plan, each deviating


class _Camera:
    """A robot behind a camera (not exact) whose second look sees the object at ``seen``."""

    exact = False

    def __init__(self, seen: np.ndarray | None) -> None:
        self.seen = seen
        self.looks = 0

    def observe(self) -> np.ndarray | None:
        self.looks += 1
        return None if self.seen is None else self.seen.copy()


@pytest.mark.parametrize(
    ("x", "shift", "trusted"),
    [
        (0.0, (0.03, 0.04, 0.2), True),
        (3.0, (0.03, 0.04, 0.2), True),
        (0.0, (0.0, 0.1, -0.3), True),
        (0.0, (0.08, 0.061, 0.0), False),
    ],
)
def test_a_look_before_pushing_moves_the_push_start_with_the_object_it_sees(
    x: float, shift: tuple[float, float, float], trusted: bool
) -> None:
    """Camera sensing: the push start keeps its pose relative to the object as the second
    look sees it (worked with rotation matrices here), unless that look is over 10 cm from
    the first (0.1 m exactly is still trusted; 0.1006 m is not)."""
    from pushlog.execution.policy import _look_before_pushing

    observed = np.array([x, x / 2, 0.4])  # at the origin seen − observed is exact
    target = observed + np.array([-0.7, -0.2, -0.3])
    seen = observed + np.array(shift)
    final, used = _look_before_pushing(_Camera(seen), observed, target)  # type: ignore[arg-type]
    if not trusted:
        assert used is None and np.array_equal(final, target)
        return
    assert used is not None and np.array_equal(used, seen)

    def matrix(p: np.ndarray) -> np.ndarray:
        c, s = math.cos(p[2]), math.sin(p[2])
        return np.array([[c, -s, p[0]], [s, c, p[1]], [0.0, 0.0, 1.0]])

    want = matrix(seen) @ np.linalg.inv(matrix(observed)) @ matrix(target)
    np.testing.assert_allclose(final[:2], want[:2, 2], atol=1e-12)
    assert se2.wrap(final[2] - math.atan2(want[1, 0], want[0, 0])) == pytest.approx(0, abs=1e-12)


def test_no_second_look_for_an_exact_robot_or_an_object_out_of_sight() -> None:
    from pushlog.execution.policy import _look_before_pushing

    observed, target = np.array([2.0, 1.0, 0.4]), np.array([1.3, 0.8, 0.1])
    lost = _Camera(None)
    final, used = _look_before_pushing(lost, observed, target)  # type: ignore[arg-type]
    assert used is None and np.array_equal(final, target) and lost.looks == 1
    exact = _Camera(observed + 0.05)
    exact.exact = True  # type: ignore[misc]
    final, used = _look_before_pushing(exact, observed, target)  # type: ignore[arg-type]
    assert used is None and np.array_equal(final, target) and exact.looks == 0


def test_the_baseline_replans_with_its_own_planner_to_the_same_goal_region(
    library: Library,
) -> None:
    """ExecuteParams(planner="baseline"): a replan is the baseline planner's answer from the
    observed pose, with the strict goal tolerances and the replan's seed."""
    from dataclasses import replace

    from pushlog.execution.policy import replan
    from pushlog.planning.baseline import baseline_plan

    world = load_world(MAPS / "empty_15x15.yaml")
    observed = np.array([4.0, 7.5, 0.0])
    goal = np.array([8.0, 8.0, 0.5])
    params = ExecuteParams(planner="baseline")
    got = replan(world, library, observed, goal, PlanParams(), params, 5, observed)
    strict = replace(PlanParams(), delta=params.delta, omega=params.omega)
    want = baseline_plan(world, library, observed, goal, strict, 5)
    assert got.status is want.status and got.seed == want.seed == 5
    assert [s.sequence_id for s in got.steps] == [s.sequence_id for s in want.steps]
    assert got.steps and got.params.get("planner") == want.params.get("planner")
    mine = replan(world, library, observed, goal, PlanParams(), ExecuteParams(), 5, observed)
    assert mine.params.get("planner") != want.params.get("planner")


class _Driver:
    """An exact robot that records the paths it is sent along."""

    exact = True

    def __init__(self, at: np.ndarray) -> None:
        self.at = at.copy()
        self.paths: list[np.ndarray] = []

    def pose(self) -> np.ndarray:
        return self.at.copy()

    def follow(self, path: np.ndarray, speed: float) -> None:
        del speed
        self.paths.append(np.asarray(path, dtype=float))
        self.at = self.paths[-1][-1].copy()


def test_the_approach_reaches_a_pose_behind_the_push_start_then_drives_straight_up(
    library: Library,
) -> None:
    """As the sequence was recorded: OMPL's path (not the raster search's: a choice the
    generalization suite made) to 0.4 m behind the start along its heading, then the
    straight line to it; with a wall behind, straight to the start itself."""
    from pushlog.execution.policy import approach, approach_planners

    world = load_world(MAPS / "small_room.yaml")
    planners = approach_planners(world, library)
    careful, plain = planners
    assert careful.robot.radius > plain.robot.radius  # grown by the tracking margin
    observed = np.array([3.0, 2.0, 0.3])
    target = se2.compose(observed, library.kept[0].sequence.robot_in_object[0])
    robot = _Driver(np.array([3.0, 5.4, 0.0]))  # beyond the table: no straight way
    paths = approach(robot, planners, observed, target, 0.3)  # type: ignore[arg-type]
    assert paths is not None and len(paths) == 2 and len(robot.paths) == 2
    c, s = math.cos(target[2]), math.sin(target[2])
    pre = target + np.array([-0.4 * c, -0.4 * s, 0.0])  # 0.4 m back along the heading
    np.testing.assert_allclose(paths[0][-1], pre, atol=1e-6)
    np.testing.assert_allclose(paths[1], np.array([pre, target]), atol=1e-6)
    np.testing.assert_allclose(paths[0][0], [3.0, 5.4, 0.0], atol=1e-9)
    assert sum(p.raster_queries for p in planners) == 0
    assert sum(p.ompl_queries for p in planners) >= 1
    # the robot's push start 15 cm from the west wall, facing east: no room behind it
    near = np.array([plain.robot.radius + 0.15, 3.0, 0.0])
    robot = _Driver(np.array([2.5, 2.0, 0.0]))
    obj = se2.compose(near, se2.inverse(library.kept[0].sequence.robot_in_object[0]))
    paths = approach(robot, planners, obj, near, 0.3)  # type: ignore[arg-type]
    assert paths is not None and len(paths) == 1
    np.testing.assert_allclose(paths[0][-1], near, atol=1e-6)


def test_where_the_approach_planners_find_nothing_the_plans_own_path_is_driven(
    library: Library,
) -> None:
    """The planner checked a plan's first approach from where the robot stands (its raster
    and lattice search); OMPL, asked again by the executor, can find nothing within its
    count of checks, and the run gave up on the push. Here the executor's planners are
    limited to straight lines (no OMPL), the table is in the way: the plan's path is driven
    — only if it starts where the robot is and ends at the push start."""
    from pushlog.execution.policy import approach
    from pushlog.planning.collision import Footprint
    from pushlog.planning.robot import RobotPlanner

    world = load_world(MAPS / "small_room.yaml")
    straight = RobotPlanner(
        world,
        Footprint.of(library.robot_footprint),
        library.object_footprint,
        raster=False,
        ompl=False,
    )
    raster = RobotPlanner(world, Footprint.of(library.robot_footprint), library.object_footprint)
    observed = np.array([3.0, 2.0, 0.3])
    target = se2.compose(observed, library.kept[0].sequence.robot_in_object[0])
    here = np.array([3.0, 5.4, 0.0])  # beyond the table: no straight way
    planned = raster.path(here, target, observed)
    assert planned is not None and len(planned) > 2
    assert approach(_Driver(here), (straight,), observed, target, 0.3) is None  # type: ignore[arg-type]
    robot = _Driver(here)
    paths = approach(robot, (straight,), observed, target, 0.3, planned)  # type: ignore[arg-type]
    assert paths is not None and len(paths) == 1
    np.testing.assert_allclose(robot.paths[0], planned)
    np.testing.assert_allclose(robot.at, target, atol=1e-9)
    # a path from 3 cm away, or to 3 cm off the push start, is not the robot's to drive
    short = planned.copy()
    short[-1, 0] += 0.03
    for at, path in ((here + np.array([0.03, 0.0, 0.0]), planned), (here, short)):
        robot = _Driver(at)
        assert approach(robot, (straight,), observed, target, 0.3, path) is None  # type: ignore[arg-type]
        assert robot.paths == []


def test_a_run_whose_robot_has_no_path_of_its_own_drives_the_replans_path(
    library: Library, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The executor's planners limited to straight lines (the real RobotPlanner without
    OMPL), the robot beyond the table: the first plan's approach (made without the
    robot's pose) cannot be driven, the run replans from where the robot stands, and the
    replan's first approach — the planner's, around the table — is driven."""
    from pushlog.execution import policy
    from pushlog.planning.collision import Footprint
    from pushlog.planning.robot import RobotPlanner

    world = load_world(MAPS / "small_room.yaml")

    def straight_only(w: World, lib: Library) -> tuple[RobotPlanner, RobotPlanner]:
        fp = Footprint.of(lib.robot_footprint)
        line = RobotPlanner(w, fp, lib.object_footprint, raster=False, ompl=False)
        return line, line

    monkeypatch.setattr(policy, "approach_planners", straight_only)
    start = np.array([3.0, 2.0, 0.0])
    goal = reachable_goal(library, start)
    first = plan(world, library, start, goal, PlanParams(), seed=0)
    assert first.status is Status.EXACT
    robot = KinematicRobot(library, start, {})
    robot.me = np.array([3.0, 5.4, 0.0])  # beyond the table
    result = execute_policy(
        robot, world, library, start, goal, first, ExecuteParams(), PlanParams(), seed=0
    )
    assert result.replan_causes[:1] == ["unreachable"]
    assert result.pushes >= 1 and "cannot reach" not in result.reason


def test_the_recheck_asks_the_planners_test_with_the_plans_own_parameters(
    library: Library,
) -> None:
    """Before step k > 0 the push is tested from the observed pose with the ζ, clearance and
    execution noise the plan was made with (read from the plan), for that sequence; the
    answers are the planner's achievable_from with those parameters. Poses are chosen
    near a wall where the parameter sets disagree, so a parameter read wrong shows."""
    from pushlog.execution.policy import _Loop, _Recheck
    from pushlog.planning.collision import Footprint
    from pushlog.planning.index import build_index
    from pushlog.planning.rrt import achievable_from

    world = load_world(MAPS / "small_room.yaml")
    ob, rb = Footprint.of(library.object_footprint), Footprint.of(library.robot_footprint)
    q = max(library.kept, key=lambda s: s.stats.mean[0])
    noisy = [0.1, 0.1, 0.0]
    sets = [
        {"zeta": 0.0, "clearance": 0.0, "extra_std": noisy},
        {"zeta": 3.0, "clearance": 0.0, "extra_std": noisy},  # ζ differs from the first
        {"zeta": 0.0, "clearance": 0.25, "extra_std": noisy},  # the clearance differs
        {"zeta": 3.0, "clearance": 0.0, "extra_std": [0.0, 0.0, 0.0]},  # the noise differs
    ]
    pairs = [(0, 1), (0, 2), (1, 3)]  # each pair differs in one parameter

    def oracle(pose: np.ndarray, p: dict) -> bool:
        index = build_index(library, p["zeta"], None, tuple(p["extra_std"]))
        at = int(np.flatnonzero(index.ids == q.sequence_id)[0])
        return bool(achievable_from(world, ob, rb, index, pose, p["clearance"])[at])

    # pushing east towards the east wall from farther and farther away
    poses = [np.array([x, 3.0, 0.0]) for x in np.arange(1.0, 5.2, 0.05)]
    answers = {i: [oracle(x, p) for p in sets] for i, x in enumerate(poses)}
    for i, k in pairs:  # somewhere the one parameter changes the answer
        assert any(a[i] != a[k] for a in answers.values()), (sets[i], sets[k])
    checks = _Recheck(world, library)  # one for all: its index cache must key on ζ and noise
    for i, pose in enumerate(poses):
        for p, want in zip(sets, answers[i], strict=True):
            made = Plan(Status.EXACT, (), pose, pose, 0, 0, 0.0, 0, {"plan": p})
            loop = _Loop(made, pose, checks, library, k_step=1)
            got = loop.checks.still_achievable(loop, q, pose, ExecuteParams())
            assert got == want, (pose, p)
            first = _Loop(made, pose, _Recheck(world, library), library, k_step=0)
            assert first.checks.still_achievable(first, q, pose, ExecuteParams())
            baseline = ExecuteParams(planner="baseline")
            assert loop.checks.still_achievable(loop, q, pose, baseline)


class _Clock:
    """A robot that only answers the stop rule: its camera margin and its clock."""

    def __init__(self, margin: tuple[float, float], elapsed: float) -> None:
        self.margin, self.elapsed = margin, elapsed

    def goal_margin(self) -> tuple[float, float]:
        return self.margin

    def elapsed_s(self) -> float:
        return self.elapsed


def test_the_stop_rule_on_worked_numbers() -> None:
    """The estimate must be inside the goal by the camera's margin (0.05 m, 0.02 rad here:
    distinct, so x and θ cannot be swapped); success is then judged on the object's true
    errors, boundaries included; then the push and simulated-time limits."""
    from pushlog.execution.policy import Execution, _stop_reason

    p = ExecuteParams(max_pushes=5, max_sim_s=100.0)
    goal = np.array([5.0, 5.0, 0.0])
    robot = _Clock((0.05, 0.02), 10.0)
    eps = 1e-6

    def stop(dx: float, dth: float, pos: float = 0.0, head: float = 0.0, pushes: int = 0):
        r = Execution(pushes=pushes, position_error_m=pos, heading_error_rad=head)
        why = _stop_reason(robot, r, goal + np.array([dx, 0.0, dth]), goal, p)  # type: ignore[arg-type]
        return why, r.success

    inside_xy, inside_th = p.delta - 0.05, p.omega - 0.02
    assert stop(inside_xy - eps, inside_th - eps) == (
        "object within 0.2 m and π/9 of the goal",
        True,
    )
    assert stop(inside_xy + eps, 0.0) == (None, False)  # inside the goal, not by the margin
    assert stop(0.0, inside_th + eps) == (None, False)
    # at the goal by the estimate; the truth decides, its boundary included
    assert stop(0.0, 0.0, pos=p.delta, head=p.omega)[1] is True
    assert stop(0.0, 0.0, pos=p.delta + eps, head=0.0)[1] is False
    assert stop(0.0, 0.0, pos=0.0, head=p.omega + eps)[1] is False
    assert stop(0.0, 0.0, pos=0.35)[0] == (
        "the robot's estimate was at the goal, the object was not (0.35 m off)"
    )
    far = 1.0
    assert stop(far, 0.0, pushes=4) == (None, False)
    assert stop(far, 0.0, pushes=5) == ("push limit 5 reached", False)
    robot.elapsed = 100.0
    assert stop(far, 0.0)[0] is None  # the limit itself is not beyond it
    robot.elapsed = 100.0 + eps
    assert stop(far, 0.0)[0] == "simulated-time limit 100.0 s reached"
    # the placed message states the tolerances the run had, not the defaults
    p = ExecuteParams(delta=0.3, omega=math.radians(30.0))
    robot.elapsed = 0.0
    assert stop(0.0, 0.0) == ("object within 0.3 m and 30° of the goal", True)


class _Truth:
    def __init__(self, truth: np.ndarray | None) -> None:
        self.truth = truth

    def true_object_pose(self) -> np.ndarray | None:
        return self.truth


def test_the_result_records_the_true_pose_where_known_else_the_estimate() -> None:
    from pushlog.execution.policy import Execution, _record_truth

    goal = np.array([5.0, 5.0, 0.0])
    seen = np.array([5.1, 5.0, 0.1])
    truth = np.array([5.3, 5.4, -0.2])
    r = Execution()
    _record_truth(_Truth(truth), r, goal, seen)  # type: ignore[arg-type]
    assert r.final_pose == truth.tolist()
    assert r.position_error_m == pytest.approx(0.5) and r.heading_error_rad == pytest.approx(0.2)
    r = Execution()
    _record_truth(_Truth(None), r, goal, seen)  # type: ignore[arg-type]
    assert r.final_pose == seen.tolist() and r.position_error_m == pytest.approx(0.1)
    r = Execution()
    _record_truth(_Truth(None), r, goal, None)  # type: ignore[arg-type]
    assert r.final_pose == [] and math.isnan(r.position_error_m)


def test_a_hemmed_in_first_plan_goes_down_the_ladder_with_its_seed_and_tries(
    library: Library,
) -> None:
    """Facing the east wall 1 m off, no push passes a 0.3 m clearance: the first plan is the
    next rung's (the clearance dropped, ζ kept), planned with the run's seed and tries; the
    baseline gets its planner's answer as it is."""
    from dataclasses import replace

    from pushlog.execution.policy import first_plan
    from pushlog.planning.planner import plan_shortest

    world = load_world(MAPS / "small_room.yaml")
    start, goal = np.array([5.0, 1.2, 0.0]), np.array([5.3, 3.0, 1.5])
    base = PlanParams(clearance=0.3)
    stuck = plan_shortest(world, library, start, goal, base, 3, tries=2)
    assert stuck.status is Status.NO_PLAN and stuck.hemmed_in
    got = first_plan(world, library, start, goal, base, ExecuteParams(aim=1.0), 3, tries=2)
    want = plan_shortest(world, library, start, goal, replace(base, clearance=0.0), 3, tries=2)
    assert got.status is want.status is Status.EXACT
    assert got.params["plan"]["clearance"] == 0.0 and got.params["plan"]["zeta"] == base.zeta
    assert [s.sequence_id for s in got.steps] == [s.sequence_id for s in want.steps]
    np.testing.assert_allclose(got.steps[-1].expected, want.steps[-1].expected)
    for seed, tries in ((0, 2), (3, 1)):  # another seed or one try plans otherwise here
        other = plan_shortest(
            world, library, start, goal, replace(base, clearance=0.0), seed, tries=tries
        )
        assert [s.sequence_id for s in other.steps] != [s.sequence_id for s in want.steps]
    baseline = first_plan(
        world, library, start, goal, base, ExecuteParams(planner="baseline"), 3, tries=2
    )
    assert baseline.status is Status.NO_PLAN and baseline.hemmed_in


class _Seen(KinematicRobot):
    """A kinematic robot whose observations carry a covariance (as a camera's do)."""

    def observation_cov(self) -> np.ndarray:
        return np.diag([0.03**2, 0.02**2, 0.01**2])


def test_each_push_logs_its_events_and_is_tested_with_the_observation_noise_added(
    library: Library,
) -> None:
    """Per push, in order: PUSH_START with the sequence, PUSH_END, AT_REST with its d² and
    threshold, all stamped with the push's index; d² is computed in the test with
    Σ_push + Σ_observation + the (1 cm, 1°)² floor (numpy's inverse), the pushes 3 cm off."""
    start = np.array([4.0, 7.5, 0.0])
    goal = np.array([9.0, 8.0, 0.3])
    offsets = {k: np.array([0.03, -0.02, 0.01]) for k in range(12)}
    robot = _Seen(library, start, offsets)
    result, _ = _execute(library, robot, start, goal, max_pushes=4, learn=False)
    assert result.pushes >= 2
    pushes = [e for e in robot.events if e[0] in (EventKind.PUSH_START, EventKind.PUSH_END,
                                                  EventKind.AT_REST)]  # fmt: skip
    assert len(pushes) == 3 * result.pushes
    obs = robot.observation_cov()
    by_id = {q.sequence_id: q for q in library.sequences}
    for k, st in enumerate(result.steps):
        start_ev, end_ev, rest_ev = pushes[3 * k : 3 * k + 3]
        sid = st.sequence_id
        assert start_ev == (EventKind.PUSH_START, k, f"sequence {sid}", sid)
        assert end_ev == (EventKind.PUSH_END, k, "", sid)
        assert rest_ev == (
            EventKind.AT_REST, k, f"d2={st.d2:.3f} threshold={st.threshold:.3f}", sid,
        )  # fmt: skip
        q = by_id[sid]
        c, s = math.cos(st.start[2]), math.sin(st.start[2])
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        floor = np.diag([0.01**2, 0.01**2, math.radians(1.0) ** 2])  # the monitor's floor
        cov = rot @ q.stats.covariance @ rot.T + obs + floor
        err = np.array(st.observed) - np.array(st.expected)
        err[2] = se2.wrap(err[2])
        assert st.d2 == pytest.approx(float(err @ np.linalg.inv(cov) @ err), rel=1e-9)


def test_a_replan_starts_where_the_robot_is_and_from_a_pose_inside_the_margin(
    library: Library,
) -> None:
    """The replan's first approach starts at the robot's pose, the plan is the shortest of
    ExecuteParams.plan_tries, and an object resting inside the planner's safety margin (but
    free) is planned from rather than refused as an invalid start."""
    from dataclasses import replace

    from pushlog.execution.policy import replan
    from pushlog.planning.planner import plan_shortest

    world = load_world(MAPS / "small_room.yaml")
    goal = np.array([3.0, 2.5, 0.5])
    robot = np.array([1.0, 4.5, -1.0])
    params = ExecuteParams(aim=1.0)  # the tolerances themselves
    at = np.array([4.5, 1.5, 0.0])
    got = replan(world, library, at, goal, PlanParams(), params, 7, robot)
    strict = replace(PlanParams(), delta=params.delta, omega=params.omega)
    want = plan_shortest(
        world, library, at, goal, strict, 7, tries=params.plan_tries, robot_start=robot
    )
    assert got.status is Status.EXACT and params.plan_tries > 1
    assert [s.sequence_id for s in got.steps] == [s.sequence_id for s in want.steps]
    np.testing.assert_allclose(got.steps[0].approach[0], robot)
    fp = library.object_footprint
    near = np.array([6.0 + fp[:, 0].min() - 0.02, 3.0, np.pi])  # its back 2 cm from a wall
    refused = plan_shortest(world, library, near, goal, strict, 7)
    assert refused.status is Status.INVALID_START  # the planner's own answer
    assert replan(world, library, near, goal, PlanParams(), params, 7, robot).status is not (
        Status.INVALID_START
    )


class _CameraDriver(_Driver):
    """A robot behind a camera: from the pose behind the push start it sees the object
    ``shift`` away from where the first look put it."""

    exact = False

    def __init__(self, at: np.ndarray, seen: np.ndarray) -> None:
        super().__init__(at)
        self.seen = seen

    def observe(self) -> np.ndarray:
        return self.seen.copy()


def test_with_a_camera_the_last_stretch_goes_to_the_start_the_second_look_puts_it_at(
    library: Library,
) -> None:
    """Behind the push start the robot looks again; the object seen 4 cm and 0.05 rad off,
    the last stretch is planned from where the robot stands to the push start relative to
    the object as now seen (homogeneous matrices in the test), not to the old start."""
    from pushlog.execution.policy import approach, approach_planners

    world = load_world(MAPS / "small_room.yaml")
    planners = approach_planners(world, library)
    observed = np.array([3.0, 2.0, 0.3])
    seen = observed + np.array([0.03, -0.02, 0.05])
    target = se2.compose(observed, library.kept[0].sequence.robot_in_object[0])
    robot = _CameraDriver(np.array([1.0, 1.0, 0.0]), seen)
    paths = approach(robot, planners, observed, target, 0.3)  # type: ignore[arg-type]
    assert paths is not None and len(paths) == 2

    def matrix(p: np.ndarray) -> np.ndarray:
        c, s = math.cos(p[2]), math.sin(p[2])
        return np.array([[c, -s, p[0]], [s, c, p[1]], [0.0, 0.0, 1.0]])

    want = matrix(seen) @ np.linalg.inv(matrix(observed)) @ matrix(target)
    pre = target + np.array([-0.4 * math.cos(target[2]), -0.4 * math.sin(target[2]), 0.0])
    np.testing.assert_allclose(paths[0][-1], pre, atol=1e-6)
    np.testing.assert_allclose(paths[1][0], pre, atol=1e-6)  # from where the robot stands
    np.testing.assert_allclose(paths[1][-1][:2], want[:2, 2], atol=1e-6)
    assert se2.wrap(paths[1][-1][2] - math.atan2(want[1, 0], want[0, 0])) == pytest.approx(
        0.0, abs=1e-6
    )
    assert [p.tolist() for p in robot.paths] == [p.tolist() for p in paths]  # driven as said


def test_when_only_the_failed_push_is_achievable_it_is_retried_then_the_run_stops(
    library: Library,
) -> None:
    """Two kept sequences, 0.8 m from a wall: the long straight push (dead here: the object
    does not move) and a hard right turn that the wall leaves unachievable. Without the
    straight push no plan exists, so the replan falls back to the whole library and pushes
    it again, max_repeats (3) times from the same pose in all, then stops as stuck (not
    with "no plan" after the first try, and not past the repeat limit)."""
    import dataclasses

    straight = next(q for q in library.kept if q.sequence_id == 7)
    right = next(q for q in library.kept if q.sequence_id == 5)
    assert straight.stats.mean[0] > 0.9 and right.stats.mean[1] < -1.0
    lib = dataclasses.replace(
        library,
        sequences=tuple(
            dataclasses.replace(s, kept=s.sequence_id in (5, 7)) for s in library.sequences
        ),
    )
    start = np.array([3.0, 0.8, 0.0])
    goal = se2.compose(se2.compose(start, straight.stats.mean), straight.stats.mean)
    robot = _Stuck(lib, start, {7})
    result, first = _execute(lib, robot, start, goal, max_pushes=10, learn=False)
    assert [s.sequence_id for s in first.steps] == [7, 7]
    assert [s.sequence_id for s in result.steps] == [7] * ExecuteParams().max_repeats
    assert result.reason == (
        "stuck: from here only sequence 7 is achievable, and it left the object short of its "
        f"plan {ExecuteParams().max_repeats} times from this pose"
    )


class _Calls(KinematicRobot):
    """A kinematic robot that records the order of what it is asked to do."""

    def __init__(self, lib: Library, obj: np.ndarray) -> None:
        super().__init__(lib, obj, {})
        self.calls: list[tuple[str, float]] = []

    def stop(self, seconds: float) -> None:
        self.calls.append(("stop", seconds))
        super().stop(seconds)

    def play(self, commands: np.ndarray) -> None:
        self.calls.append(("play", float(len(commands))))
        super().play(commands)

    def follow(self, path: np.ndarray, speed: float) -> None:
        self.calls.append(("follow", speed))
        super().follow(path, speed)


def test_the_robot_drives_up_then_stands_half_a_second_before_each_push(
    library: Library,
) -> None:
    """As the sequences were recorded: the approach at its speed, a 0.5 s stop, then the
    commands; never a push straight out of motion."""
    start = np.array([4.0, 7.5, 0.0])
    robot = _Calls(library, start)
    result, _ = _execute(library, robot, start, np.array([9.0, 8.0, 0.3]), max_pushes=4)
    plays = [k for k, (what, _) in enumerate(robot.calls) if what == "play"]
    assert len(plays) == result.pushes >= 2
    for k in plays:
        assert robot.calls[k - 1] == ("stop", 0.5)
        assert robot.calls[k - 2] == ("follow", ExecuteParams().approach_speed)


def test_the_recheck_switches_to_the_runs_working_library(library: Library) -> None:
    """After a learned push the re-test must use the merged statistics: the same push from
    the same pose near a wall passes with the recorded spread and fails once the working
    library's spread of that sequence has grown (its cached index is rebuilt)."""
    from pushlog.execution.policy import _Loop, _Recheck

    world = load_world(MAPS / "small_room.yaml")
    q = max(library.kept, key=lambda s: s.stats.mean[0])
    wide = _vague(library, q.sequence_id, tuple(q.stats.mean), 0.3)
    plan_params = {"zeta": 3.0, "clearance": 0.0, "extra_std": [0.0, 0.0, 0.0]}
    checks = _Recheck(world, library)
    poses = [np.array([x, 3.0, 0.0]) for x in np.arange(1.0, 5.2, 0.05)]

    def answers(lib: Library) -> list[bool]:
        got = []
        for pose in poses:
            made = Plan(Status.EXACT, (), pose, pose, 0, 0, 0.0, 0, {"plan": plan_params})
            loop = _Loop(made, pose, checks, lib, k_step=1)
            sq = next(s for s in lib.sequences if s.sequence_id == q.sequence_id)
            got.append(loop.checks.still_achievable(loop, sq, pose, ExecuteParams()))
        return got

    recorded = answers(library)
    checks.use(wide)
    widened = answers(wide)
    assert sum(widened) < sum(recorded)  # some poses pass only with the recorded spread
    assert all(r or not w for r, w in zip(recorded, widened, strict=True))  # never the reverse
    checks.use(library)
    assert answers(library) == recorded


def test_the_written_out_chi2_quantile_is_scipys() -> None:
    """`CHI2_3_95` is written out (scipy.stats is slow to import); scipy is the oracle."""
    from scipy.stats import chi2

    from pushlog.execution.params import CHI2_3_95

    assert float(chi2.ppf(0.95, 3)) == CHI2_3_95  # exactly: it is recorded in every run log


def test_a_run_that_ends_hemmed_in_says_so_by_its_flag(library: Library) -> None:
    """The object rests in a closed pocket: no push is achievable from it and the way out
    fails too, so the run stops with ``hemmed_in`` set (the bench counts such runs by the
    flag, not by the planner's words); a run stopped for another reason leaves it unset."""
    from pushlog.planning.world import scene_world

    pocket = {
        "size": [10.0, 10.0],
        "obstacles": [
            {"box": {"center": [5.0, 3.9], "size": [2.0, 0.2]}},
            {"box": {"center": [5.0, 6.1], "size": [2.0, 0.2]}},
            {"box": {"center": [3.9, 5.0], "size": [0.2, 2.4]}},
            {"box": {"center": [6.1, 5.0], "size": [0.2, 2.4]}},
        ],
    }
    world = scene_world(pocket, Path("pocket"))
    start, goal = np.array([5.0, 5.0, 0.0]), np.array([8.5, 8.5, 0.0])
    used_up = Plan(Status.EXACT, (), start, goal, 0, 0, 0.0, 0)  # replans at once
    robot = KinematicRobot(library, start, {})
    result = execute_policy(
        robot, world, library, start, goal, used_up, ExecuteParams(), PlanParams(), seed=0
    )
    assert not result.success and result.pushes == 0
    assert result.reason.startswith("no plan from the observed pose") and result.hemmed_in
    limited = execute_policy(
        KinematicRobot(library, start, {}),
        world,
        library,
        start,
        goal,
        used_up,
        ExecuteParams(max_replans=0),
        PlanParams(),
        seed=0,
    )
    assert limited.reason == "replan limit 0 reached" and not limited.hemmed_in
