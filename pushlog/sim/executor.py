"""``pushlog execute``: replay a plan in pybullet with monitoring and replanning (paper §3.4).

For each step: the robot plans its own path (OMPL, around the obstacles and the object
where it actually is) to the push's start pose relative to the object's *actual* pose,
follows it with a simple path-tracking controller, replays the sequence's commands at
30 Hz, and waits for the object to rest. Then the observed pose x_o is tested against the
expected one, μ = the step's start (observed) ⊕ the sequence's mean, with Σ rotated into the
map (J Σ Jᵀ)::

    d² = (x_o − μ)ᵀ Σ⁻¹ (x_o − μ) ≤ χ²₃(0.95) ≈ 7.81

A significant deviation, or a plan used up short of the goal, triggers a new plan from x_o
with the tolerances relaxed by the distance to the goal (DESIGN.md Eqs. 8–9)::

    δ = dist(x_o, goal) / dmax + δmax        ω = π · dist(x_o, goal) / dmax + ωmax

It stops on success (0.2 m and π/9 of the goal; a robot seeing through a camera stops when
its estimate is two observation σ inside that), on ``max_pushes``, ``max_replans`` or
``max_sim_s``, or when no plan exists. Collisions are counted from pybullet's contact
points: each new contact between the robot or the object and an obstacle.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.ops import triangulate

import pushlog
from pushlog.geometry import se2
from pushlog.io import topics
from pushlog.io.messages import MarkerSpec
from pushlog.io.writer import TrialLogWriter
from pushlog.library.model import Library
from pushlog.planning.collision import Footprint
from pushlog.planning.planner import Plan, plan_shortest
from pushlog.planning.robot import RobotPlanner, seed_ompl
from pushlog.planning.rrt import PlanParams, Status
from pushlog.planning.world import World as PlanWorld
from pushlog.planning.world import polygon_at
from pushlog.sim._pybullet import pb
from pushlog.sim.models import OBJECTS, ROBOT
from pushlog.sim.recorder import APPROACH_DISTANCE, LOG_RATE_HZ, T0_NS, wait_at_rest
from pushlog.sim.sensing import Observer, execution_std, mean_pose
from pushlog.sim.world import World, WorldParams
from pushlog.types import EventKind, TrialEvent

# The path follower's tracking error: approach paths are planned for a robot this much
# larger first (measured: a robot corner cut 7 cm into an obstacle's 6 cm margin).
TRACKING_MARGIN = 0.08

FloatArray = npt.NDArray[np.float64]
CHI2_3_95 = 7.814727903251178
MIN_STD_XY = 0.01
MIN_STD_THETA = math.radians(1.0)


@dataclass(frozen=True, slots=True)
class ExecuteParams:
    """Limits and tests of an execution."""

    chi2: float = CHI2_3_95
    delta: float = 0.2
    omega: float = math.pi / 9
    max_pushes: int = 60
    max_replans: int = 20
    max_sim_s: float = 1800.0
    floor: str = "hard"
    approach_speed: float = 0.3
    plan_tries: int = 8  # replans keep the shortest of this many plans
    planner: str = "pushlog"  # or "baseline": the achievability-unaware planner
    sensing: str = "ideal"  # or "tags" / "depth": the robot sees the object through its camera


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
    approach_collisions: int = 0  # contact onsets while the robot drove to the push
    push_collisions: int = 0  # contact onsets while pushing and coasting
    approach_planned: bool = True  # False: OMPL found no path and the robot drove straight


@dataclass
class Execution:
    """The result of ``pushlog execute``."""

    success: bool = False
    reason: str = ""
    final_pose: list[float] = field(default_factory=list)
    position_error_m: float = math.nan
    heading_error_rad: float = math.nan
    pushes: int = 0
    replans: int = 0
    collisions: int = 0
    planning_time_s: float = 0.0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    steps: list[StepOutcome] = field(default_factory=list)

    def to_json(self) -> dict[str, Any]:
        """Return the summary of ``pushlog execute --json``."""
        d = asdict(self)
        d["pushlog_version"] = pushlog.__version__
        return d


def prisms_of(world: PlanWorld) -> tuple[tuple[tuple[float, float], ...], ...]:
    """Turn a planning world's obstacles into convex prisms for pybullet.

    Exact polygons are used when the world has them (concave ones split into triangles);
    a raster world's occupied cells are merged into rectangles (runs along rows, then equal
    runs of consecutive rows).
    """
    out: list[tuple[tuple[float, float], ...]] = []
    if world.obstacles:
        for poly in world.obstacles:
            pieces = (
                [poly]
                if poly.convex_hull.area - poly.area < 1e-9
                else [t for t in triangulate(poly) if poly.contains(t.representative_point())]
            )
            out.extend(
                tuple((float(x), float(y)) for x, y in np.asarray(piece.exterior.coords)[:-1])
                for piece in pieces
            )
        return tuple(out)
    g = world.grid
    occ = g.occupied
    res, (ox, oy) = g.resolution, g.origin
    open_runs: dict[tuple[int, int], int] = {}
    for i in range(occ.shape[0] + 1):
        runs: set[tuple[int, int]] = set()
        if i < occ.shape[0]:
            row = np.concatenate([[False], occ[i], [False]])
            edges = np.flatnonzero(np.diff(row.astype(np.int8)))
            runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
        for run in list(open_runs):
            if run not in runs:
                i0 = open_runs.pop(run)
                x0, x1, y0, y1 = ox + run[0] * res, ox + run[1] * res, oy + i0 * res, oy + i * res
                out.append(((x0, y0), (x1, y0), (x1, y1), (x0, y1)))
        for run in runs:
            open_runs.setdefault(run, i)
    return tuple(out)


def _walls(world: PlanWorld) -> tuple[tuple[tuple[float, float], tuple[float, float], float], ...]:
    x0, y0, x1, y1 = world.bounds
    w, h, t = x1 - x0, y1 - y0, 0.2
    return (
        (((x0 + x1) / 2, y0 - t / 2), (w + 2 * t, t), 0.0),
        (((x0 + x1) / 2, y1 + t / 2), (w + 2 * t, t), 0.0),
        ((x0 - t / 2, (y0 + y1) / 2), (t, h), 0.0),
        ((x1 + t / 2, (y0 + y1) / 2), (t, h), 0.0),
    )


def densify(path: FloatArray, step: float = 0.05, turn: float = math.radians(5.0)) -> FloatArray:
    """Resample a path (N, 3) so that consecutive poses are ≤ ``step`` m and ≤ ``turn`` apart."""
    out = [path[0]]
    for a, b in itertools.pairwise(path):
        d = se2.relative(a, b)
        n = max(
            1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / step), math.ceil(abs(d[2]) / turn)
        )
        out.extend(se2.interpolate(a, b, np.linspace(0.0, 1.0, n + 1)[1:]))
    return np.array(out)


class _Run:
    """The simulation of one execution, with its 30 Hz log."""

    def __init__(self, sim: World, name: str, observer: Observer) -> None:
        self.sim = sim
        self.name = name
        self.observer = observer
        self.t_ns = T0_NS
        self.ticks: list[tuple[int, list[float], list[float], list[float]]] = []
        self.events: list[TrialEvent] = []
        self.contacts: set[tuple[int, int]] = set()
        self.collisions = 0
        self.steps_per_tick = sim.params.rate_hz // LOG_RATE_HZ

    def tick(self, command: npt.ArrayLike) -> None:
        self.sim.set_command(command)
        for _ in range(self.steps_per_tick):
            self.sim.step()
        self.t_ns += 1_000_000_000 // LOG_RATE_HZ
        self.observer.advance(1.0 / LOG_RATE_HZ)
        self.ticks.append(
            (
                self.t_ns,
                self.sim.robot_pose().tolist(),
                self.sim.object_pose().tolist(),
                [float(v) for v in np.asarray(command)],
            )
        )
        self._count_contacts()

    def _count_contacts(self) -> None:
        now: set[tuple[int, int]] = set()
        for body in (self.sim.robot_id, self.sim.object_id):
            for obstacle in self.sim.obstacle_ids:
                if pb.getContactPoints(body, obstacle, physicsClientId=self.sim.cid):
                    now.add((body, obstacle))
        self.collisions += len(now - self.contacts)
        self.contacts = now

    def event(self, kind: int, step: int, detail: str = "") -> None:
        self.events.append(TrialEvent(self.t_ns, kind, self.name, -1, step, detail))

    def follow(self, path: FloatArray, speed: float) -> None:
        """Track a path on the omnidirectional base, keeping its interpolated headings.

        The path is resampled every 5 cm and 5° (as the planner checked it) and driven
        through waypoint by waypoint at ``min(speed, 1.5 × the path length left)``: full
        speed along the way, slowing down proportionally over the last 0.2 m (as the
        recorder's approach does), so that the robot arrives at a push start without
        bumping the object, and its heading stays with the path's instead of turning early
        on a long segment and sweeping its corners out of the checked corridor.
        """
        dense = densify(path)
        steps = np.hypot(*np.diff(dense[:, :2], axis=0).T)
        left_after = np.concatenate([np.cumsum(steps[::-1])[::-1][1:], [0.0]])
        for k, believed in enumerate(dense[1:]):
            final = k == len(dense) - 2
            target = self.observer.true_of(believed)  # drives in its estimated frame
            tol_xy, tol_th = (0.01, math.radians(1.0)) if final else (0.03, math.radians(8.0))
            for _ in range(20 * LOG_RATE_HZ):
                err = se2.relative(self.sim.robot_pose(), target)
                dist = math.hypot(err[0], err[1])
                if dist < tol_xy and abs(err[2]) < tol_th:
                    break
                v = min(speed, 1.5 * (dist + float(left_after[k])))
                along = v / dist if dist > 1e-6 else 0.0
                w = float(np.clip(2.0 * err[2], -1.0, 1.0))
                self.tick((along * err[0], along * err[1], w))
        self.tick((0.0, 0.0, 0.0))

    def wait_at_rest(self) -> bool:
        return wait_at_rest(self.tick, self.sim)

    def believed_robot(self) -> FloatArray:
        return self.observer.robot(self.sim.robot_pose())

    def observe(self) -> FloatArray | None:
        """Return the object's pose as the robot sees it at rest (None: not in view)."""
        if self.observer.ideal:
            return self.sim.object_pose()
        frames = []
        for k in range(round(0.5 * LOG_RATE_HZ)):
            self.tick((0.0, 0.0, 0.0))
            if k % 2 == 0:
                seen = self.observer.object(
                    self.t_ns, self.sim.robot_pose(), self.sim.object_pose()
                )
                if seen is not None:
                    frames.append(seen)
        return mean_pose(np.array(frames)) if frames else None

    def look_again(self, last: FloatArray) -> FloatArray | None:
        """Back off 0.3 m from the object's last known position and look around for it.

        Turns to face that position, then 30°, 60° and 90° to either side, observing at
        each heading; returns the first sighting (None if the object stays out of view).
        """
        here = self.believed_robot()
        away = here[:2] - last[:2]
        dist = float(np.hypot(*away)) or 1.0
        spot = last[:2] + away / dist * (dist + 0.3)
        face = math.atan2(last[1] - spot[1], last[0] - spot[0])
        pose = np.array([here[0], here[1], here[2]])
        for turn in (0.0, 30.0, -30.0, 60.0, -60.0, 90.0, -90.0):
            nxt = np.array([spot[0], spot[1], float(se2.wrap(face + math.radians(turn)))])
            self.follow(np.array([pose, nxt]), 0.3)
            pose = nxt
            seen = self.observe()
            if seen is not None:
                return seen
        return None


def mahalanobis2(observed: FloatArray, expected: FloatArray, cov_map: FloatArray) -> float:
    """Return d² of an observed pose against the expected one (heading difference wrapped).

    A covariance estimated from few trials is singular (three trials span at most a plane
    in (x, y, θ)), so a floor of (1 cm)², (1 cm)², (1°)² is added to its diagonal: the test
    never trusts a spread tighter than the robot can observe.
    """
    d = observed - expected
    d[2] = float(se2.wrap(d[2]))
    floor = np.diag([MIN_STD_XY**2, MIN_STD_XY**2, MIN_STD_THETA**2])
    return float(d @ np.linalg.solve(cov_map + floor, d))


def relaxed(
    params: PlanParams, observed: FloatArray, goal: FloatArray, dmax: float, base: ExecuteParams
) -> PlanParams:
    """Return plan parameters with the goal tolerances of Eqs. 8–9."""
    dist = math.hypot(*(observed[:2] - goal[:2]))
    return replace(params, delta=dist / dmax + base.delta, omega=math.pi * dist / dmax + base.omega)


def _within(pose: FloatArray, goal: FloatArray, delta: float, omega: float) -> bool:
    return (
        math.hypot(*(pose[:2] - goal[:2])) <= delta
        and abs(float(se2.wrap(pose[2] - goal[2]))) <= omega
    )


def inflated(outline: npt.ArrayLike, distance: float) -> FloatArray:
    """Return a footprint outline grown by ``distance`` (square corners stay square)."""
    poly = shapely.Polygon(np.asarray(outline, dtype=np.float64)).buffer(
        distance, join_style="mitre"
    )
    return np.asarray(poly.exterior.coords[:-1], dtype=np.float64)


LOOK_AGAIN_MAX_M = 0.1


def _approach(
    run: _Run,
    planners: tuple[RobotPlanner, ...],
    observed: FloatArray,
    target: FloatArray,
    speed: float,
) -> bool:
    """Drive the robot to a push's start pose; return False (without moving) if it can't.

    As when the sequence was recorded: reach a pose 0.4 m behind the start, then drive
    straight up to it. With no room behind, plan to the start pose itself. ``planners`` are
    tried in order (the first plans for a robot grown by the path follower's tracking error,
    so that its paths keep clear of obstacles when followed; the last for the robot itself).
    """
    pre = se2.compose(target, np.array([-APPROACH_DISTANCE, 0.0, 0.0]))
    robot = run.believed_robot()
    for goal in (pre, target):
        for planner in planners:
            path = planner.path(robot, goal, observed)
            if path is not None:
                run.follow(path, speed)
                if goal is pre:
                    final, seen = _look_before_pushing(run, observed, target)
                    here = run.believed_robot()
                    # the corrected start only if the robot itself can get there from here
                    last = planners[-1].path(here, final, seen) if seen is not None else None
                    run.follow(last if last is not None else np.array([pre, target]), speed)
                return True
    return False  # the robot cannot get there from here: the caller replans


def _look_before_pushing(
    run: _Run, observed: FloatArray, target: FloatArray
) -> tuple[FloatArray, FloatArray | None]:
    """Return the push start, placed from a fresh look at the object (camera sensing).

    The object was observed at rest before the approach, seconds ago; the robot's
    localization error has drifted since (it is correlated over about 2 s). Observing
    again from the pre-push pose measures object and robot through the same error, so the
    push starts where the sequence was recorded relative to the object. A look that
    disagrees with the first by more than 10 cm is not trusted. Returns the push start and
    the object pose it rests on (None: the first observation's).
    """
    if run.observer.ideal:
        return target, None
    seen = run.observe()
    if seen is None or math.hypot(*(seen[:2] - observed[:2])) > LOOK_AGAIN_MAX_M:
        return target, None
    return se2.compose(seen, se2.relative(observed, target)), seen


def _robot_start(robots: RobotPlanner, obj: FloatArray, push_start: FloatArray) -> FloatArray:
    """Return a free pose to put the robot at first: behind the first push, or near it."""
    poly = polygon_at(robots.object_outline, obj)
    candidates = [se2.compose(push_start, np.array([-d, 0.0, 0.0])) for d in (0.4, 0.2, 0.0)]
    for r in (1.0, 1.5, 2.0):
        for a in np.linspace(-np.pi, np.pi, 16, endpoint=False):
            xy = obj[:2] + r * np.array([np.cos(a), np.sin(a)])
            candidates.append(np.array([xy[0], xy[1], float(se2.wrap(a + np.pi))]))
    for c in candidates:
        if robots.valid(c, poly):
            return c
    return candidates[0]


def _replan(
    world: PlanWorld,
    lib: Library,
    observed: FloatArray,
    goal: FloatArray,
    plan_params: PlanParams,
    params: ExecuteParams,
    seed: int,
    robot: FloatArray,
    margin: tuple[float, float] = (0.0, 0.0),
) -> Plan:
    """Plan from the observed pose with relaxed tolerances; if hemmed in, with less margin.

    ``margin``: how far inside the goal region an observation must be to count (a robot
    that sees through a camera stops only when its estimate is that much inside).

    Near obstacles every sequence can fail the 3σ sigma-point test, leaving the object stuck
    where the last push put it. The paper is silent on this; pushlog then tries ζ = 1 and
    ζ = 0 (the mean only) before giving up, so that a push away from the obstacle is found.
    """
    base = relaxed(plan_params, observed, goal, world.dmax, params)
    if _within(observed, goal, base.delta, base.omega):
        # inside the relaxed goal region but not the strict one (the loop checked that):
        # a relaxed plan would have no step, so plan to the strict tolerances
        base = replace(base, delta=params.delta, omega=params.omega)
    if _within(observed, goal, base.delta, base.omega):
        # inside the goal region, but not by the observation's margin: plan to that
        base = replace(base, delta=params.delta - margin[0], omega=params.omega - margin[1])
    if params.planner == "baseline":
        from pushlog.planning.baseline import baseline_plan  # noqa: PLC0415

        return baseline_plan(world, lib, observed, goal, base, seed)
    result = None
    for zeta in dict.fromkeys((base.zeta, 1.0, 0.0)):
        result = plan_shortest(
            world,
            lib,
            observed,
            goal,
            replace(base, zeta=zeta),
            seed,
            tries=params.plan_tries,
            robot_start=robot,
            check_start=False,
        )
        if result.status is Status.EXACT:
            return result
    assert result is not None
    return result


def execute(  # noqa: C901, PLR0912, PLR0915 - one loop that reads like §3.4, step by step
    world: PlanWorld,
    lib: Library,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    first_plan: Plan,
    params: ExecuteParams,
    plan_params: PlanParams,
    seed: int = 0,
    log_path: Path | None = None,
    *,
    overwrite: bool = False,
    perturb: tuple[int, tuple[float, float, float]] | None = None,
    sim_world: PlanWorld | None = None,
) -> Execution:
    """Execute ``first_plan`` from ``start`` in a simulated copy of ``world``.

    ``perturb`` = (step, (dx, dy, dθ)) moves the object by that much after that step's push
    (a test of monitoring: the deviation must trigger a replan). ``sim_world`` simulates
    another world than the one planned in (a test of collision counting).
    """
    t_wall = time.perf_counter()
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    sim = World(
        WorldParams(
            object_name=lib.object_name,
            floor=params.floor,
            obstacles=_walls(sim_world or world),
            prisms=prisms_of(sim_world or world),
        )
    )
    result = Execution(planning_time_s=first_plan.planning_time_s)
    by_id = {q.sequence_id: q for q in lib.sequences}
    robot_fp = Footprint.of(lib.robot_footprint)
    robots = RobotPlanner(world, robot_fp, lib.object_footprint)
    careful = RobotPlanner(
        world, Footprint.of(inflated(lib.robot_footprint, TRACKING_MARGIN)), lib.object_footprint
    )
    approach = (careful, robots)
    seed_ompl(seed)
    observer = Observer(
        params.sensing, OBJECTS[lib.object_name], ROBOT, np.random.default_rng([seed, 104729])
    )
    scene = World(sim.params) if params.sensing == "depth" else None  # renders depth images
    if scene is not None:
        observer.attach(scene)
    observer.prior = s
    run = _Run(sim, lib.object_name, observer)
    if not observer.ideal:
        plan_params = replace(plan_params, extra_std=execution_std(params.sensing))
    margin = observer.goal_margin()
    markers: list[MarkerSpec] = []
    try:
        sim.place_object(s)
        sim.settle(0.5)
        current = first_plan
        k_step = 0
        unreachable = 0
        first = by_id[current.steps[0].sequence_id].sequence if current.steps else None
        robot0 = (
            se2.compose(sim.object_pose(), first.robot_in_object[0]) if first is not None else s
        )
        sim.place_robot(_robot_start(robots, sim.object_pose(), robot0))
        run.event(EventKind.TRIAL_START, 0, "plan")
        belief = run.observe()
        while True:
            truth = sim.object_pose()
            result.final_pose = truth.tolist()
            result.position_error_m = math.hypot(*(truth[:2] - g[:2]))
            result.heading_error_rad = abs(float(se2.wrap(truth[2] - g[2])))
            if belief is None:  # not in view at the start: look where it was placed
                belief = run.look_again(s)
                if belief is None:
                    result.reason = "the camera lost sight of the object"
                    break
            observed = belief
            err = math.hypot(*(observed[:2] - g[:2]))
            if err <= params.delta - margin[0] and abs(float(se2.wrap(observed[2] - g[2]))) <= (
                params.omega - margin[1]
            ):
                result.success = (
                    result.position_error_m <= params.delta
                    and result.heading_error_rad <= params.omega
                )
                result.reason = (
                    "object within 0.2 m and π/9 of the goal"
                    if result.success
                    else "the robot's estimate was at the goal, the object was not "
                    f"({result.position_error_m:.2f} m off)"
                )
                break
            if result.pushes >= params.max_pushes:
                result.reason = f"push limit {params.max_pushes} reached"
                break
            if sim.sim_time > params.max_sim_s:
                result.reason = f"simulated-time limit {params.max_sim_s} s reached"
                break
            if k_step >= len(current.steps):
                if result.replans >= params.max_replans:
                    result.reason = f"replan limit {params.max_replans} reached"
                    break
                current = _replan(
                    world,
                    lib,
                    observed,
                    g,
                    plan_params,
                    params,
                    seed + result.replans + 1,
                    run.believed_robot(),
                    margin,
                )
                result.replans += 1
                result.planning_time_s += current.planning_time_s
                run.event(
                    EventKind.TRIAL_START,
                    result.pushes,
                    f"replan {result.replans}: {current.status.value}",
                )
                k_step = 0
                if current.status is not Status.EXACT or not current.steps:
                    why = f"{current.status.value}: {current.message}"
                    result.reason = f"no plan from the observed pose ({why})"
                    break
            step = current.steps[k_step]
            q = by_id[step.sequence_id]
            seq = q.sequence
            target = se2.compose(observed, seq.robot_in_object[0])
            # as when the sequence was recorded: reach a pose 0.4 m behind the start, drive
            # straight up to it, stop for 0.5 s, then replay
            c0 = run.collisions
            if not _approach(run, approach, observed, target, params.approach_speed):
                unreachable += 1
                if unreachable > 3:
                    result.reason = "the robot cannot reach any push start from where it is"
                    break
                run.event(EventKind.TRIAL_ABORTED, result.pushes, "push start unreachable: replan")
                k_step = len(current.steps)
                continue
            unreachable = 0
            planned = True
            for _ in range(round(0.5 * LOG_RATE_HZ)):
                run.tick((0.0, 0.0, 0.0))
            run.event(EventKind.PUSH_START, result.pushes, f"sequence {step.sequence_id}")
            c1 = run.collisions
            for cmd in seq.command:
                run.tick(cmd)
            run.tick((0.0, 0.0, 0.0))
            run.event(EventKind.PUSH_END, result.pushes)
            rested = run.wait_at_rest()
            result.pushes += 1
            if perturb is not None and perturb[0] == result.pushes - 1:
                sim.place_object(se2.compose(sim.object_pose(), np.array(perturb[1])))
                sim.settle(0.3)
            observer.prior = se2.compose(observed, q.stats.mean)  # depth: register from there
            seen = run.observe()
            if seen is None:
                seen = run.look_again(se2.compose(observed, q.stats.mean))
            if seen is None:
                result.reason = "the camera lost sight of the object"
                break
            final = belief = seen
            expected = se2.compose(observed, q.stats.mean)
            cov = se2.rotate_covariance(q.stats.covariance, observed[2])
            d2 = mahalanobis2(final, expected, cov + observer.test_noise())
            deviated = (not rested) or d2 > params.chi2
            run.event(EventKind.AT_REST, result.pushes - 1, f"d2={d2:.3f}")
            result.steps.append(
                StepOutcome(
                    result.pushes - 1,
                    step.sequence_id,
                    observed.tolist(),
                    expected.tolist(),
                    final.tolist(),
                    d2,
                    deviated,
                    c1 - c0,
                    run.collisions - c1,
                    planned,
                )
            )
            markers.append(
                MarkerSpec(
                    "expected",
                    result.pushes - 1,
                    topics.MAP_FRAME,
                    tuple((float(x), float(y)) for x, y in se2.covariance_ellipse(expected, cov)),
                    (1.0, 0.2, 0.2, 1.0),
                    0.02,
                )
            )
            if deviated:
                k_step = len(current.steps)  # replan from where the object is
            else:
                k_step += 1
        result.collisions = run.collisions
        result.sim_time_s = sim.sim_time
    finally:
        sim.close()
        if scene is not None:
            scene.close()
    result.wall_time_s = time.perf_counter() - t_wall
    if log_path is not None:
        _write_log(log_path, run, lib, result, markers, overwrite=overwrite)
    return result


def _write_log(
    path: Path,
    run: _Run,
    lib: Library,
    result: Execution,
    markers: list[MarkerSpec],
    *,
    overwrite: bool,
) -> None:
    name = lib.object_name
    with TrialLogWriter(path, overwrite=overwrite) as log:
        log.set_metadata(
            "pushlog.execute",
            {k: v if isinstance(v, str) else json.dumps(v) for k, v in result.to_json().items()},
        )
        events = sorted(run.events, key=lambda e: e.t_ns)
        i_ev = 0
        outline = tuple((float(x), float(y)) for x, y in lib.object_footprint)
        robot = tuple((float(x), float(y)) for x, y in lib.robot_footprint)
        for j, (t, rob, obj, cmd) in enumerate(run.ticks):
            while i_ev < len(events) and events[i_ev].t_ns <= t:
                log.write_event(events[i_ev])
                i_ev += 1
            log.write_tf(
                t, [(topics.MAP_FRAME, topics.BASE_FRAME, rob), (topics.MAP_FRAME, name, obj)]
            )
            log.write_command(t, cmd)
            log.write_pose(topics.ROBOT_POSE, t, rob)
            log.write_pose(topics.object_pose_topic(name), t, obj)
            if j % LOG_RATE_HZ == 0:
                log.write_markers(
                    t,
                    [
                        MarkerSpec("footprint", 0, name, outline, (1.0, 0.55, 0.1, 1.0)),
                        MarkerSpec("footprint", 1, topics.BASE_FRAME, robot, (0.2, 0.6, 1.0, 1.0)),
                    ],
                )
        for e in events[i_ev:]:
            log.write_event(e)
        if markers and run.ticks:
            log.write_markers(run.ticks[-1][0], markers, topic="/pushlog/execute/expected")
        store = log.store
        rests = [e.t_ns for e in events if e.kind == EventKind.AT_REST]
        for t, st in zip(rests, result.steps, strict=False):
            msg = store.types["std_msgs/msg/Float64"](data=float(st.d2))
            log.write_message("/pushlog/execute/d2", "std_msgs/msg/Float64", t, msg)
