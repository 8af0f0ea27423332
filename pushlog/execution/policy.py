"""The execution policy (paper §3.4): approach, push, test, replan — for any :class:`Robot`.

For each step the robot plans its own path (OMPL, around the obstacles and the object where
it was seen) to the push's start pose relative to the object's *observed* pose, drives
there, replays the sequence's commands and waits for the object to rest. Then the monitor
(:mod:`~pushlog.execution.monitor`) tests the observed pose against the expected one; a
significant deviation, or a plan used up short of the goal, triggers a new plan from the
observed pose: to the goal's own tolerances when the robot observes the object exactly,
else to the paper's, relaxed with the distance still to go (``replan_goal``).

It stops on success (0.2 m and π/9 of the goal; a robot seeing through a camera stops when
its estimate is two observation σ inside that), on ``max_pushes``, ``max_replans`` or
``max_sim_s``, or when no plan exists. docs/method.md lists where this deviates from the
paper (the ζ fallback on replans, the replans' goal tolerances, the look before pushing).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.execution.monitor import (
    deviation2,
    expected_outcome,
    prediction_threshold,
    relaxed,
    within,
)
from pushlog.execution.params import ExecuteParams
from pushlog.execution.robot import Contact, Robot
from pushlog.geometry import se2
from pushlog.library.build import BuildParams, merge_executed_push
from pushlog.models import APPROACH_DISTANCE
from pushlog.modes import Monitor, Planner, ReplanCause, ReplanGoal, choices
from pushlog.planning.collision import Footprint, inflated
from pushlog.planning.escape import escape_step
from pushlog.planning.index import SequenceIndex, build_index
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan_shortest
from pushlog.planning.robot import RobotPlanner, seed_ompl
from pushlog.planning.rrt import achievable_from
from pushlog.planning.world import World, polygon_at
from pushlog.types import EventKind
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Plan, PlanStep, Status

FloatArray = npt.NDArray[np.float64]

# Why the executor replans: the monitor flagged the push's outcome; the next step failed the
# achievability test from where the object rests; the robot could not reach the next push's
# start; the plan ran out short of the goal; the push left the object where it was though
# its sequence moves it (a vague nudge whose no-motion d² passes the monitor).
REPLAN_CAUSES = choices(ReplanCause)
# The monitor's test: the prediction region of the sequence's n trials, or the paper's χ²₃
MONITORS = choices(Monitor)
REPLAN_GOALS = choices(ReplanGoal)

# The path follower's tracking error: approach paths are planned for a robot this much
# larger first (measured: a robot corner cut 7 cm into an obstacle's 6 cm margin).
TRACKING_MARGIN = 0.08
LOOK_AGAIN_MAX_M = 0.1  # a second look that moved the object farther is not trusted


@dataclass(frozen=True, slots=True)
class StepOutcome:
    """One executed push: what was expected, what happened, the test."""

    index: int
    sequence_id: int
    start: list[float]
    expected: list[float]
    observed: list[float]
    d2: float
    deviated: bool
    threshold: float  # the d² above which the outcome counted as a deviation
    approach_collisions: int = 0  # contact onsets while the robot drove to the push
    push_collisions: int = 0  # contact onsets while pushing and coasting
    approach_planned: bool = True  # False: OMPL found no path and the robot drove straight
    rested: bool = True  # False: the object had not come to rest when the wait ran out
    learned: bool = False  # merged into the run's working library (ExecuteParams.learn)


@dataclass(frozen=True, slots=True)
class CollisionRecord:
    """A contact onset, attributed: which step, in which phase, and what the plan expected.

    ``planned_clearance_m`` is the clearance the plan left for the body that hit: for a
    push, the smallest distance from the object's outline to any obstacle over the step's
    mean-outcome keyframes; for an approach, the smallest over the robot's planned path.
    """

    step: int
    phase: str  # "approach" or "push"
    body: str
    obstacle: str
    x: float
    y: float
    t_s: float
    planned_clearance_m: float


@dataclass
class Execution:
    """The result of ``pushlog execute``."""

    success: bool = False
    reason: str = ""
    # the run stopped because its last plan had no achievable push from the start itself
    hemmed_in: bool = False
    final_pose: list[float] = field(default_factory=list)
    position_error_m: float = math.nan
    heading_error_rad: float = math.nan
    pushes: int = 0
    replans: int = 0
    # why each replan was made, in order: see REPLAN_CAUSES
    replan_causes: list[ReplanCause] = field(default_factory=list)
    collisions: int = 0
    collision_log: list[CollisionRecord] = field(default_factory=list)
    planning_time_s: float = 0.0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    steps: list[StepOutcome] = field(default_factory=list)
    # per step, the expected pose (3,) and its covariance in the map (3, 3), for the log
    expected: list[tuple[FloatArray, FloatArray]] = field(default_factory=list, repr=False)
    # the first plan and every replan, each with the push count before it, for the log
    plans: list[tuple[int, Plan]] = field(default_factory=list, repr=False)
    # the run's working library: the recorded one with the learned pushes merged in
    library: Library | None = field(default=None, repr=False)

    def to_json(self) -> dict[str, Any]:
        """Return the summary of ``pushlog execute --json``."""
        d = asdict(replace(self, expected=[], plans=[], library=None))
        del d["expected"], d["plans"], d["library"]
        d["pushlog_version"] = pushlog.__version__
        return d


def approach_planners(world: World, lib: Library) -> tuple[RobotPlanner, RobotPlanner]:
    """Return the robot's planners in the order they are tried.

    First for a robot grown by the tracking error (its paths keep clear of obstacles when
    followed), then for the robot itself.
    """
    # OMPL alone, not the raster search first: on the generalization suite the executions
    # whose approach paths came from the raster search placed the object in 128 of 144 runs
    # against 135 with OMPL's (paired: 9 placed only with OMPL's, 2 only with the raster's;
    # McNemar p = 0.065): not proven worse, but not to be driven until it is understood
    robots = RobotPlanner(
        world, Footprint.of(lib.robot_footprint), lib.object_footprint, raster=False
    )
    careful = RobotPlanner(
        world,
        Footprint.of(inflated(lib.robot_footprint, TRACKING_MARGIN)),
        lib.object_footprint,
        raster=False,
    )
    return careful, robots


def look_again(robot: Robot, last: FloatArray) -> FloatArray | None:
    """Back off 0.3 m from the object's last known position and look around for it.

    Turns to face that position, then 30°, 60° and 90° to either side, observing at
    each heading; returns the first sighting (None if the object stays out of view).
    """
    here = robot.pose()
    away = here[:2] - last[:2]
    dist = float(np.hypot(*away)) or 1.0
    spot = last[:2] + away / dist * (dist + 0.3)
    face = math.atan2(last[1] - spot[1], last[0] - spot[0])
    pose = np.array([here[0], here[1], here[2]])
    for turn in (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0):
        nxt = np.array([spot[0], spot[1], float(se2.wrap(face + math.radians(turn)))])
        robot.follow(np.array([pose, nxt]), 0.3)
        pose = nxt
        seen = robot.observe()
        if seen is not None:
            return seen
    return None


def _look_before_pushing(
    robot: Robot, observed: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray | None]:
    """Return the push start, placed from a fresh look at the object (camera sensing).

    The object was observed at rest before the approach, seconds ago; the robot's
    localization error has drifted since (it is correlated over about 2 s). Observing
    again from the pre-push pose measures object and robot through the same error, so the
    push starts where the sequence was recorded relative to the object. A look that
    disagrees with the first by more than 10 cm is not trusted. Returns the push start and
    the object pose it rests on (None: the first observation's).
    """
    if robot.exact:
        return target, None
    seen = robot.observe()
    if seen is None or math.hypot(*(seen[:2] - observed[:2])) > LOOK_AGAIN_MAX_M:
        return target, None
    return se2.compose(seen, se2.relative(observed, target)), seen


def approach(
    robot: Robot,
    planners: tuple[RobotPlanner, ...],
    observed: FloatArray,
    target: FloatArray,
    speed: float,
    planned: FloatArray | None = None,
) -> list[FloatArray] | None:
    """Drive the robot to a push's start pose; return the paths it followed (None: it can't).

    As when the sequence was recorded: reach a pose 0.4 m behind the start, then drive
    straight up to it. With no room behind (the robot there would touch an obstacle or
    the object), plan to the start pose itself. ``planners`` are
    tried in order (:func:`approach_planners`). When none finds a path, the plan's own
    approach ``planned`` (the path the planner checked the step with) is driven if it leads
    from where the robot stands to ``target``. Returns None without moving when there is
    no path at all.
    """
    pre = se2.compose(target, np.array([-APPROACH_DISTANCE, 0.0, 0.0]))
    here = robot.pose()
    obj = polygon_at(planners[-1].object_outline, observed)
    # the pose behind the start only where the robot is clear there (a planner would
    # otherwise end its path at it unchecked, as it does at a push start next to the object)
    goals = (pre, target) if planners[-1].valid(pre, obj) else (target,)
    for goal in goals:
        for planner in planners:
            path = planner.path(here, goal, observed)
            if path is not None:
                robot.follow(path, speed)
                followed = [path]
                if goal is pre:
                    final, seen = _look_before_pushing(robot, observed, target)
                    now = robot.pose()
                    # the corrected start only if the robot itself can get there from here
                    last = planners[-1].path(now, final, seen) if seen is not None else None
                    followed.append(last if last is not None else np.array([pre, target]))
                    robot.follow(followed[-1], speed)
                return followed
    if planned is not None and _drivable(planned, robot.pose(), target):
        # OMPL found nothing within its count of checks where the planner's raster and
        # lattice search did (the bench's "robot cannot reach any push start" stops: the
        # same plan made again and again from where the robot stood): drive the plan's path
        robot.follow(planned, speed)
        return [planned]
    return None  # the robot cannot get there from here: the caller replans


def _drivable(path: FloatArray, here: FloatArray, target: FloatArray) -> bool:
    """Return whether ``path`` starts where the robot is and ends at ``target`` (1 cm, 1°)."""
    ends = np.asarray(path, dtype=np.float64)
    return (
        ends.ndim == 2
        and len(ends) >= 2
        and within(ends[0], here, 0.01, math.radians(1.0))
        and within(ends[-1], target, 0.01, math.radians(1.0))
    )


def first_plan(
    world: World,
    lib: Library,
    start: FloatArray,
    goal: FloatArray,
    plan_params: PlanParams,
    params: ExecuteParams,
    seed: int,
    tries: int = 1,
) -> Plan:
    """Return an execution's first plan: the planner's, else out of a hemmed-in start.

    The object is where it is: a start inside the planner's safety margin that is free on
    the scene's exact polygons is planned from as a replan would (not refused), and a
    start from which no sequence passes the conservative checks gets :func:`replan`'s
    ladder: ζ = 1, then ζ = 0, then one push out checked on exact geometry (to the strict
    goal tolerance). The baseline gets its planner's answer as it is.
    """
    if params.planner != Planner.PUSHLOG:
        return plan_shortest(world, lib, start, goal, plan_params, seed, tries=tries)
    plan_params = aimed(plan_params, params.aim)
    result = plan_shortest(world, lib, start, goal, plan_params, seed, tries=tries)
    check_start = not (
        result.status is Status.INVALID_START
        and world.obstacles
        and world.exact_free(polygon_at(lib.object_footprint, start))
    )
    if not check_start:
        result = plan_shortest(
            world, lib, start, goal, plan_params, seed, tries=tries, check_start=False
        )
    if not _hemmed_in(result):
        return result
    out = _way_out(
        world,
        lib,
        start,
        goal,
        plan_params,
        seed,
        tries=tries,
        robot=None,
        check_start=check_start,
        rungs=_rungs(plan_params)[1:],  # the first rung is the plan just made
    )
    return out if out.status is Status.EXACT else result


def aimed(base: PlanParams, aim: float) -> PlanParams:
    """Return ``base`` with its goal tolerances scaled by ``aim`` (:attr:`ExecuteParams.aim`).

    The loop replans only from outside the goal region it stops in, so never from inside
    the scaled one.
    """
    return replace(base, delta=base.delta * aim, omega=base.omega * aim)


def without_sequences(lib: Library, ids: list[int]) -> Library:
    """Return ``lib`` with the sequences ``ids`` not kept.

    ``lib`` itself if ``ids`` is empty or dropping them would leave no sequence kept.
    """
    drop = set(ids)
    if not drop or all(s.sequence_id in drop for s in lib.kept):
        return lib
    return replace(
        lib,
        sequences=tuple(
            replace(s, kept=False) if s.sequence_id in drop else s for s in lib.sequences
        ),
    )


def _hemmed_in(result: Plan) -> bool:
    """Return whether planning found no achievable push from the start itself."""
    return result.hemmed_in


def _rungs(base: PlanParams) -> tuple[tuple[float, float], ...]:
    """Return the (ζ, clearance) of each try when no plan is found.

    The planning clearance dropped, then ζ = 1, then ζ = 0 (the mean only).
    """
    ladder = ((base.zeta, base.clearance), (base.zeta, 0.0), (1.0, 0.0), (0.0, 0.0))
    return tuple(dict.fromkeys(ladder))


def _way_out(
    world: World,
    lib: Library,
    start: FloatArray,
    goal: FloatArray,
    base: PlanParams,
    seed: int,
    *,
    tries: int,
    robot: FloatArray | None,
    check_start: bool,
    rungs: tuple[tuple[float, float], ...],
) -> Plan:
    """Plan down the ladder ``rungs``, then one push out if still hemmed in.

    The push out is checked on exact geometry (:func:`pushlog.planning.escape.escape_step`).
    Returns the first EXACT plan, else the last rung's answer.
    """
    result = None
    for zeta, clearance in rungs:
        result = plan_shortest(
            world,
            lib,
            start,
            goal,
            replace(base, zeta=zeta, clearance=clearance),
            seed,
            tries=tries,
            robot_start=robot,
            check_start=check_start,
        )
        if result.status is Status.EXACT:
            return result
    assert result is not None
    if _hemmed_in(result):
        # no plan under the conservative checks: one push out, checked on exact geometry
        robots = RobotPlanner(world, Footprint.of(lib.robot_footprint), lib.object_footprint)
        escape = escape_step(world, lib, start, goal, robot, robots)
        if escape.status is Status.EXACT:
            return escape
    return result


def replan(
    world: World,
    lib: Library,
    observed: FloatArray,
    goal: FloatArray,
    plan_params: PlanParams,
    params: ExecuteParams,
    seed: int,
    robot: FloatArray,
    margin: tuple[float, float] = (0.0, 0.0),
) -> Plan:
    """Plan from the observed pose to the goal (``params.replan_goal``); if hemmed in, less margin.

    ``margin``: how far inside the goal region an observation must be to count (a robot
    that sees through a camera stops only when its estimate is that much inside).

    Near obstacles every sequence can fail the 3σ sigma-point test, leaving the object stuck
    where the last push put it. The paper is silent on this; pushlog then drops the planning
    clearance, then tries ζ = 1 and ζ = 0 (the mean only), and when even that leaves the
    start hemmed in, one push out checked on the scene's exact geometry
    (:func:`pushlog.planning.escape.escape_step`).
    """
    strict = params.replan_goal == ReplanGoal.STRICT or (
        params.replan_goal == ReplanGoal.AUTO and margin == (0.0, 0.0)
    )
    if strict:
        # the region where the robot stops: inside the goal by the observation's margin
        base = replace(plan_params, delta=params.delta - margin[0], omega=params.omega - margin[1])
    else:
        base = relaxed(plan_params, observed, goal, world.dmax, params.delta, params.omega)
    if within(observed, goal, base.delta, base.omega):
        # inside the relaxed goal region but not the strict one (the loop checked that):
        # a relaxed plan would have no step, so plan to the strict tolerances
        base = replace(base, delta=params.delta, omega=params.omega)
    if within(observed, goal, base.delta, base.omega):
        # inside the goal region, but not by the observation's margin: plan to that
        base = replace(base, delta=params.delta - margin[0], omega=params.omega - margin[1])
    if params.planner == Planner.BASELINE:
        from pushlog.planning.baseline import baseline_plan  # noqa: PLC0415

        return baseline_plan(world, lib, observed, goal, base, seed)
    return _way_out(
        world,
        lib,
        observed,
        goal,
        aimed(base, params.aim),
        seed,
        tries=params.plan_tries,
        robot=robot,
        check_start=False,
        rungs=_rungs(base),
    )


@dataclass
class _Loop:
    """The state of one execution: the plan in use, where in it, what was seen."""

    current: Plan
    belief: FloatArray | None
    checks: _Recheck
    lib: Library  # the working library: the recorded one, learning from this run's pushes
    by_id: dict[int, LibrarySequence] = field(default_factory=dict)  # lib's sequences
    k_step: int = 0
    unreachable: int = 0
    cause: ReplanCause = ReplanCause.PLAN_USED_UP  # why the next replan is made
    # (sequence, start pose) of each push that left the object short of where its plan
    # needed it: a replan from (nearly) that pose plans without that sequence
    failed: list[tuple[int, FloatArray]] = field(default_factory=list)


class _Recheck:
    """The planner's achievability test, asked again before a push from the observed pose.

    A plan's step k > 0 was checked from the pose the plan expected the object at; the
    monitor accepts any rest inside the χ² region around it, and from there the same push
    can graze an obstacle (measured on generated scenes: most push collisions had 0 m of
    clearance from the observed pose, though the plan had left 0.1–0.3 m). So each step
    after a plan's first is tested from where the object rests, with the planner's own
    parameters (ζ, clearance, execution noise) recorded in the plan; failing, the
    execution replans from there. The baseline's plans are not tested (it is the
    achievability-unaware planner).
    """

    def __init__(self, world: World, lib: Library) -> None:
        self.world, self.lib = world, lib
        self.object_fp = Footprint.of(lib.object_footprint)
        self.robot_fp = Footprint.of(lib.robot_footprint)
        self.indexes: dict[tuple[float, tuple[float, ...]], SequenceIndex] = {}

    def use(self, lib: Library) -> None:
        """Test with ``lib`` from now on (the working library after a learned push)."""
        if lib is not self.lib:
            self.lib = lib
            self.indexes.clear()

    def still_achievable(
        self, loop: _Loop, q: LibrarySequence, observed: FloatArray, params: ExecuteParams
    ) -> bool:
        planned = PlanParams.from_record(loop.current.params.get("plan"))
        if loop.k_step == 0 or params.planner != Planner.PUSHLOG or planned is None:
            return True
        key = (planned.zeta, planned.extra_std)
        if key not in self.indexes:
            self.indexes[key] = build_index(self.lib, planned.zeta, None, planned.extra_std)
        index = self.indexes[key]
        at = np.flatnonzero(index.ids == q.sequence_id)
        if at.size == 0:
            return True
        ok = achievable_from(
            self.world,
            self.object_fp,
            self.robot_fp,
            index,
            observed,
            planned.clearance,
        )
        return bool(ok[at[0]])


def _record_truth(
    robot: Robot, result: Execution, goal: FloatArray, seen: FloatArray | None
) -> None:
    """Record where the object is: its true pose where known, else the robot's estimate."""
    truth = robot.true_object_pose()
    truth = seen if truth is None else truth
    if truth is None:
        return
    result.final_pose = truth.tolist()
    result.position_error_m = math.hypot(*(truth[:2] - goal[:2]))
    result.heading_error_rad = abs(float(se2.wrap(truth[2] - goal[2])))


def _tolerance_text(p: ExecuteParams) -> str:
    """Return the goal tolerances in words: "0.2 m and π/9" (the defaults), else in degrees."""
    turn = "π/9" if math.isclose(p.omega, math.pi / 9) else f"{math.degrees(p.omega):g}°"
    return f"{p.delta:g} m and {turn}"


def _stop_reason(
    robot: Robot, result: Execution, observed: FloatArray, goal: FloatArray, p: ExecuteParams
) -> str | None:
    """Return why the execution stops before the next push (None: it goes on)."""
    margin = robot.goal_margin()
    if within(observed, goal, p.delta - margin[0], p.omega - margin[1]):
        result.success = result.position_error_m <= p.delta and result.heading_error_rad <= p.omega
        return (
            f"object within {_tolerance_text(p)} of the goal"
            if result.success
            else "the robot's estimate was at the goal, the object was not "
            f"({result.position_error_m:.2f} m off)"
        )
    if result.pushes >= p.max_pushes:
        return f"push limit {p.max_pushes} reached"
    if robot.elapsed_s() > p.max_sim_s:
        return f"simulated-time limit {p.max_sim_s} s reached"
    return None


def _push(
    robot: Robot,
    q: LibrarySequence,
    step: PlanStep,
    observed: FloatArray,
    result: Execution,
    approach_collisions: int,
    params: ExecuteParams,
) -> FloatArray | None:
    """Push, wait for rest, observe and test one step; return the observed pose."""
    robot.stop(0.5)
    seq = step.sequence_id
    robot.event(EventKind.PUSH_START, result.pushes, f"sequence {seq}", seq)
    c1 = len(robot.collisions())
    robot.play(q.sequence.command)
    robot.event(EventKind.PUSH_END, result.pushes, "", seq)
    rested = robot.wait_at_rest()
    result.pushes += 1
    expected, cov = expected_outcome(observed, q.stats.mean, q.stats.covariance)
    robot.expect(expected)  # depth: register from there
    seen = robot.observe()
    if seen is None:
        seen = look_again(robot, expected)
    if seen is None:
        return None
    d2 = deviation2(seen, expected, cov + robot.observation_cov())
    threshold = monitor_threshold(params, q.stats.n)
    deviated = (not rested) or d2 > threshold
    robot.event(EventKind.AT_REST, result.pushes - 1, f"d2={d2:.3f} threshold={threshold:.3f}", seq)
    result.steps.append(
        StepOutcome(
            result.pushes - 1,
            step.sequence_id,
            observed.tolist(),
            expected.tolist(),
            seen.tolist(),
            d2,
            deviated,
            threshold,
            approach_collisions,
            len(robot.collisions()) - c1,
            True,
            rested,
        )
    )
    result.expected.append((expected, cov))
    return seen


def monitor_threshold(params: ExecuteParams, n: int) -> float:
    """Return the monitor's d² threshold for a sequence of ``n`` trials under ``params``."""
    if params.monitor == Monitor.CHI2:
        return params.chi2
    return prediction_threshold(n)


def _attribute(
    onsets: list[Contact],
    since: tuple[int, int],
    step: int,
    world: World,
    lib: Library,
    paths: list[FloatArray] | None,
    q: LibrarySequence,
    at: FloatArray,
) -> list[CollisionRecord]:
    """Attribute the contact onsets of one step (from ``since`` = (approach, push) on).

    Each gets its phase and the clearance the plan left for the body that hit (computed
    only when there is an onset: it needs the exact geometry).
    """
    c0, c1 = since
    if len(onsets) <= c0:
        return []
    planned = _planned_clearance(world, lib, paths, q, at)
    return [
        CollisionRecord(step, phase, c.body, c.obstacle, c.x, c.y, c.t_s, planned[k][c.body])
        for k, (phase, part) in enumerate((("approach", onsets[c0:c1]), ("push", onsets[c1:])))
        for c in part
    ]


def _planned_clearance(
    world: World, lib: Library, paths: list[FloatArray] | None, q: LibrarySequence, at: FloatArray
) -> tuple[dict[str, float], dict[str, float]]:
    """Return the clearance per body the plan left: on the approach paths, and in the push."""
    robot_fp = np.asarray(lib.robot_footprint)
    obj = se2.compose(at, q.sequence.object_in_start[q.sequence.keyframes])
    robot_in_push = se2.compose(obj, q.sequence.robot_in_object[q.sequence.keyframes])
    approach_robot = world.clearance_of(robot_fp, np.vstack(paths)) if paths else float("nan")
    at_rest = world.clearance_of(lib.object_footprint, at)
    push = {
        "robot": world.clearance_of(robot_fp, robot_in_push),
        "object": world.clearance_of(lib.object_footprint, obj),
    }
    return {"robot": approach_robot, "object": at_rest}, push


def execute_policy(
    robot: Robot,
    world: World,
    lib: Library,
    start: FloatArray,
    goal: FloatArray,
    first_plan: Plan,
    params: ExecuteParams,
    plan_params: PlanParams,
    seed: int = 0,
) -> Execution:
    """Execute ``first_plan`` with ``robot`` from the object at ``start`` (see the module doc).

    The robot stands where it should start; the object rests near ``start``.
    """
    result = Execution(planning_time_s=first_plan.planning_time_s, plans=[(0, first_plan)])
    planners = approach_planners(world, lib)
    seed_ompl(seed)
    extra = robot.execution_std()
    if extra is not None:
        plan_params = replace(plan_params, extra_std=extra)
    robot.event(EventKind.TRIAL_START, -1, "plan")  # the plan's events: step -1, no sequence
    by_id = {q.sequence_id: q for q in lib.sequences}
    loop = _Loop(first_plan, robot.observe(), _Recheck(world, lib), lib, by_id)
    task = _Task(world, goal, plan_params, params, seed, lib)
    while True:
        reason = _before_push(robot, task, start, result, loop)
        if reason is not None or loop.belief is None:
            result.reason = reason or "the camera lost sight of the object"
            break
        reason = _step(robot, task, planners, loop, result, loop.belief)
        if reason is not None:
            result.reason = reason
            break
    result.collisions = len(robot.collisions())
    result.sim_time_s = robot.elapsed_s()
    result.library = loop.lib
    return result


def _step(
    robot: Robot,
    task: _Task,
    planners: tuple[RobotPlanner, RobotPlanner],
    loop: _Loop,
    result: Execution,
    observed: FloatArray,
) -> str | None:
    """Re-test, approach and push the plan's next step; return why execution stops, if it does.

    A step no longer achievable from where the object rests, or whose start the robot
    cannot reach, abandons the plan (the loop replans, ``loop.cause`` says why).
    """
    world, lib, params = task.world, task.lib, task.params
    step = loop.current.steps[loop.k_step]
    q = loop.by_id[step.sequence_id]
    if not loop.checks.still_achievable(loop, q, observed, params):
        _abandon(robot, loop, result, f"sequence {q.sequence_id} is not achievable from here")
        loop.cause = ReplanCause.NOT_ACHIEVABLE
        return None
    target = se2.compose(observed, q.sequence.robot_in_object[0])
    c0 = len(robot.collisions())
    paths = approach(robot, planners, observed, target, params.approach_speed, step.approach)
    if paths is None:
        loop.unreachable += 1
        if loop.unreachable > 3:
            return "the robot cannot reach any push start from where it is"
        _abandon(robot, loop, result, "push start unreachable")
        loop.cause = ReplanCause.UNREACHABLE
        return None
    loop.unreachable = 0
    c1 = len(robot.collisions())
    seen = _push(robot, q, step, observed, result, c1 - c0, params)
    result.collision_log += _attribute(
        robot.collisions(), (c0, c1), result.pushes - 1, world, lib, paths, q, observed
    )
    if seen is None:
        return "the camera lost sight of the object"
    _learn(loop, q, observed, seen, result, params)
    loop.belief = seen
    loop.cause = _after_push(result.steps[-1], params)
    loop.k_step = (
        loop.k_step + 1 if loop.cause == ReplanCause.PLAN_USED_UP else len(loop.current.steps)
    )
    return None


def _after_push(step: StepOutcome, params: ExecuteParams) -> ReplanCause:
    """Return the replan cause a push leaves: "plan used up" when the plan goes on.

    A push whose outcome passed the monitor but left the object within ``repeat_distance``
    and ``repeat_turn`` of where it started, while its expected outcome is not, did not do
    what the plan needed: its next step would be pushed from where this one was (and the
    same push again, by a plan of it twice). Replanning from there plans without it.
    """
    if step.deviated:
        return ReplanCause.DEVIATION
    start, seen, expected = (
        np.asarray(v, dtype=np.float64) for v in (step.start, step.observed, step.expected)
    )
    turn = params.repeat_turn
    if within(seen, start, params.repeat_distance, turn) and not within(
        expected, start, params.repeat_distance, turn
    ):
        return ReplanCause.NO_MOTION
    return ReplanCause.PLAN_USED_UP


def _learn(
    loop: _Loop,
    q: LibrarySequence,
    observed: FloatArray,
    seen: FloatArray,
    result: Execution,
    params: ExecuteParams,
) -> None:
    """Merge the push just made into the run's working library (``ExecuteParams.learn``).

    Only a push that came to rest without touching an obstacle is a trial of its sequence
    (the library holds pushes on a free floor); its outcome is where the object rests in
    the frame of where it was seen before the push. Its mean and covariance move; whether
    it is kept stays the recording's decision (the run's pushes make it trusted less
    through its covariance, in the planner's sigma points and the monitor's region, but
    never leave the run without the one push out of where it is).
    """
    last = result.steps[-1]
    if not params.learn or last.push_collisions or not last.rested:
        return
    learned = merge_executed_push(q, se2.relative(observed, seen), BuildParams())
    learned = replace(learned, kept=q.kept, reason=q.reason)
    loop.lib = replace(
        loop.lib,
        sequences=tuple(
            learned if s.sequence_id == q.sequence_id else s for s in loop.lib.sequences
        ),
    )
    loop.by_id[q.sequence_id] = learned
    loop.checks.use(loop.lib)
    result.steps[-1] = replace(last, learned=learned.trials[-1].used)


def _before_push(
    robot: Robot, task: _Task, start: FloatArray, result: Execution, loop: _Loop
) -> str | None:
    """Record where the object is, test for a stop, replan if the plan is used up.

    Returns why the execution stops (None: it goes on with ``loop.current``'s next step).
    """
    _record_truth(robot, result, task.goal, loop.belief)
    if loop.belief is None:  # not in view at the start: look where it was placed
        loop.belief = look_again(robot, start)
        if loop.belief is None:
            return "the camera lost sight of the object"
    observed = loop.belief
    reason = _stop_reason(robot, result, observed, task.goal, task.params)
    if reason is None and loop.k_step >= len(loop.current.steps):
        reason = _replan_step(robot, task, observed, result, loop)
    return reason


def _abandon(robot: Robot, loop: _Loop, result: Execution, why: str) -> None:
    """Give up the plan in use before its next push: the loop replans from here."""
    robot.event(EventKind.TRIAL_ABORTED, -1, f"{why} (before push {result.pushes}): replan")
    loop.k_step = len(loop.current.steps)


@dataclass(frozen=True, slots=True)
class _Task:
    """What an execution is asked to do, and with what: fixed for the whole run."""

    world: World
    goal: FloatArray
    plan_params: PlanParams
    params: ExecuteParams
    seed: int
    lib: Library  # as recorded (the run's working copy learns: _Loop.lib)


def _replan_step(
    robot: Robot, task: _Task, observed: FloatArray, result: Execution, loop: _Loop
) -> str | None:
    """Replace a used-up or abandoned plan; return why execution stops (None: it goes on)."""
    params = task.params
    if result.replans >= params.max_replans:
        return f"replan limit {params.max_replans} reached"
    if result.pushes > result.plans[-1][0]:
        # the push after which this plan fell short, whatever the cause (a push that left
        # the object where its next step is not achievable counts: its replan from the same
        # pose chose it again, up to the replan limit, in the bench's not-achievable storms)
        last = result.steps[-1]
        loop.failed.append((last.sequence_id, np.asarray(last.start, dtype=np.float64)))
    here = [
        seq
        for seq, at in loop.failed
        if within(observed, at, params.repeat_distance, params.repeat_turn)
    ]
    avoid = sorted(set(here))
    seed = task.seed + result.replans + 1
    args = (observed, task.goal, task.plan_params, params, seed, robot.pose(), robot.goal_margin())
    lib = without_sequences(loop.lib, avoid)
    loop.current = replan(task.world, lib, *args)
    if avoid and (lib is loop.lib or loop.current.status is not Status.EXACT):
        # nothing else from here: the failed pushes once more, up to max_repeats times each
        # (a caster may swivel otherwise); then the object is stuck where it rests
        if lib is not loop.lib:
            loop.current = replan(task.world, loop.lib, *args)
        again = [st.sequence_id for st in loop.current.steps[:1]]
        if again and here.count(again[0]) >= params.max_repeats:
            return (
                f"stuck: from here only sequence {again[0]} is achievable, and it left the "
                f"object short of its plan {here.count(again[0])} times from this pose"
            )
        avoid = []
    result.replans += 1
    result.replan_causes.append(loop.cause)
    loop.cause = ReplanCause.PLAN_USED_UP
    result.planning_time_s += loop.current.planning_time_s
    result.plans.append((result.pushes, loop.current))
    without = f", without sequence(s) {avoid} that failed from here" if avoid else ""
    robot.event(
        EventKind.TRIAL_START,
        -1,
        f"replan {result.replans} (before push {result.pushes}): "
        f"{loop.current.status.value}{without}",
    )
    loop.k_step = 0
    if loop.current.status is not Status.EXACT or not loop.current.steps:
        why = f"{loop.current.status.value}: {loop.current.message}"
        result.hemmed_in = loop.current.hemmed_in
        return f"no plan from the observed pose ({why})"
    return None
