"""``pushlog execute`` in pybullet: the execution policy driving a simulated robot.

:class:`SimRobot` implements :class:`pushlog.execution.robot.Robot` on a headless pybullet
world: it follows paths with a simple path-tracking controller, replays commands at 30 Hz
(:class:`~pushlog.sim.ticks.Ticker`, as the recorder does), sees the object through an
:class:`~pushlog.sim.sensing.Observer` (ideal, tags or depth) and counts collisions from
pybullet's contact points (each new contact between the robot or the object and an
obstacle). :func:`execute` builds the world from the planning map, puts the robot at the
first push, runs :func:`pushlog.execution.policy.execute_policy` and writes the log.
"""

from __future__ import annotations

import itertools
import json
import math
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.ops import triangulate

from pushlog.execution.params import ExecuteParams
from pushlog.execution.policy import Execution, approach_planners, execute_policy
from pushlog.execution.robot import Contact
from pushlog.geometry import se2
from pushlog.io import topics
from pushlog.io.live import LiveLog, canonical_channels
from pushlog.io.messages import MarkerSpec
from pushlog.io.store.plan import scene_markers, write_occupancy_grid, write_plan_steps
from pushlog.io.writer import TrialLogWriter
from pushlog.models import OBJECTS, ROBOT
from pushlog.modes import Sensing
from pushlog.planning.params import PlanParams
from pushlog.planning.robot import RobotPlanner, free_robot_start
from pushlog.planning.world import World as PlanWorld
from pushlog.sim._pybullet import pb
from pushlog.sim.sensing import Observer, execution_std, mean_pose
from pushlog.sim.ticks import LOG_RATE_HZ, T0_NS, Ticker, TickPublisher, write_ticks
from pushlog.sim.world import World, WorldParams
from pushlog.types import EventKind, TrialEvent
from pushlog.types.library import Library
from pushlog.types.plan import Plan

FloatArray = npt.NDArray[np.float64]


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


class _Record:
    """What an execution logged: ticks at 30 Hz and events."""

    def __init__(self) -> None:
        self.t_ns: list[int] = []
        self.robot: list[list[float]] = []
        self.obj: list[list[float]] = []
        self.command: list[list[float]] = []
        self.events: list[TrialEvent] = []


class SimRobot:
    """The robot of :class:`pushlog.execution.robot.Robot` in a pybullet world, with its log.

    ``perturb`` = (step, (dx, dy, dθ)) moves the object by that much once that step's push
    has come to rest (a test of monitoring: the deviation must trigger a replan).
    """

    def __init__(
        self,
        sim: World,
        name: str,
        observer: Observer,
        sensing: str,
        perturb: tuple[int, tuple[float, float, float]] | None = None,
        world: PlanWorld | None = None,
    ) -> None:
        """Drive ``sim``'s robot, seeing through ``observer``, logging as object ``name``.

        ``world``: the planning world ``sim`` was built from, to name what a contact hit.
        """
        self.sim = sim
        self.world = world
        self.name = name
        self.observer = observer
        self.sensing = sensing
        self.perturb = perturb
        self.record = _Record()
        self.contacts: set[tuple[int, int]] = set()
        self.onsets: list[Contact] = []
        self.pushes = 0
        self.live: TickPublisher | None = None  # the live view (execute --live)
        self.ticker = Ticker(sim, self.record, T0_NS, self._after_tick)

    # -- the Robot interface ------------------------------------------------------------

    @property
    def exact(self) -> bool:
        """Return whether observations are the simulator's true poses."""
        return self.observer.ideal

    def pose(self) -> FloatArray:
        """Return the robot's pose through its localization."""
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
                    self.ticker.t_ns, self.sim.robot_pose(), self.sim.object_pose()
                )
                if seen is not None:
                    frames.append(seen)
        return mean_pose(np.array(frames)) if frames else None

    def expect(self, pose: FloatArray) -> None:
        """Register the next depth cloud from ``pose``."""
        self.observer.prior = pose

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

    def stop(self, seconds: float) -> None:
        """Stand still for ``seconds``."""
        for _ in range(round(seconds * LOG_RATE_HZ)):
            self.tick((0.0, 0.0, 0.0))

    def play(self, commands: FloatArray) -> None:
        """Replay commands at the log rate, then one tick of zero command."""
        for cmd in commands:
            self.tick(cmd)
        self.tick((0.0, 0.0, 0.0))

    def wait_at_rest(self) -> bool:
        """Wait for the object to rest (then apply a test's perturbation of this push)."""
        rested = self.ticker.wait_at_rest()
        if self.perturb is not None and self.perturb[0] == self.pushes:
            self.sim.place_object(se2.compose(self.sim.object_pose(), np.array(self.perturb[1])))
            self.sim.settle(0.3)
        self.pushes += 1
        return rested

    def event(self, kind: int, step: int, detail: str = "", sequence: int = -1) -> None:
        """Record an event at the current stamp (configuration: the sequence pushed)."""
        self.record.events.append(
            TrialEvent(self.ticker.t_ns, kind, self.name, sequence, step, detail)
        )

    def collisions(self) -> list[Contact]:
        """Return the contact onsets so far."""
        return list(self.onsets)

    def elapsed_s(self) -> float:
        """Return the simulated time."""
        return self.sim.sim_time

    def true_object_pose(self) -> FloatArray | None:
        """Return the simulator's object pose."""
        return self.sim.object_pose()

    def observation_cov(self) -> FloatArray:
        """Return the observer's noise covariance at rest."""
        return self.observer.test_noise()

    def goal_margin(self) -> tuple[float, float]:
        """Return the observer's goal margin."""
        return self.observer.goal_margin()

    def execution_std(self) -> tuple[float, float, float] | None:
        """Return the σ of push starts through the camera (None: ideal sensing)."""
        return None if self.observer.ideal else execution_std(self.sensing)

    # -- the simulation -----------------------------------------------------------------

    def tick(self, command: npt.ArrayLike) -> None:
        """Apply a command for one log period."""
        self.ticker.tick(command)

    def _after_tick(self) -> None:
        self.observer.advance(1.0 / LOG_RATE_HZ)
        if self.live is not None:
            self.live.publish()
        now: set[tuple[int, int]] = set()
        for body in (self.sim.robot_id, self.sim.object_id):
            for obstacle in self.sim.obstacle_ids:
                points = pb.getContactPoints(body, obstacle, physicsClientId=self.sim.cid)
                if points:
                    now.add((body, obstacle))
                    if (body, obstacle) not in self.contacts:
                        x, y = float(points[0][6][0]), float(points[0][6][1])
                        self.onsets.append(
                            Contact(
                                self.sim.sim_time,
                                "robot" if body == self.sim.robot_id else "object",
                                self._obstacle_name(obstacle, x, y),
                                x,
                                y,
                            )
                        )
        self.contacts = now

    def _obstacle_name(self, body: int, x: float, y: float) -> str:
        """Name a pybullet obstacle body: a wall, or the planning world's nearest obstacle."""
        if self.sim.obstacle_ids.index(body) < len(self.sim.params.obstacles):
            return "wall"
        world = self.world
        if world is None or not world.obstacles:
            return "obstacle"
        point = shapely.Point(x, y)
        k = int(np.argmin([poly.distance(point) for poly in world.obstacles]))
        n_scene = len(world.obstacles) - len(world.objects)
        if k >= n_scene:
            return f"parked {world.objects[k - n_scene]['type']} {k - n_scene}"
        return f"obstacle {k}"


def _first_robot_pose(
    sim: World, planners: tuple[RobotPlanner, ...], lib: Library, plan: Plan, start: FloatArray
) -> FloatArray:
    """Return where to put the robot: free, behind the plan's first push."""
    by_id = {q.sequence_id: q for q in lib.sequences}
    first = by_id[plan.steps[0].sequence_id].sequence if plan.steps else None
    obj = sim.object_pose()
    robot0 = se2.compose(obj, first.robot_in_object[0]) if first is not None else start
    return free_robot_start(planners[-1], obj, robot0)


def execute(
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
    live: LiveLog | None = None,
) -> Execution:
    """Execute ``first_plan`` from ``start`` in a simulated copy of ``world``.

    ``perturb`` = (step, (dx, dy, dθ)) moves the object by that much after that step's push
    (a test of monitoring: the deviation must trigger a replan). ``sim_world`` simulates
    another world than the one planned in (a test of collision counting). ``live``: an open
    writer (:class:`pushlog.io.live.LiveLog`) the run is published to tick by tick — the
    map and scene first, then tf, poses, commands, footprints and events.
    """
    t_wall = time.perf_counter()
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    simulated = sim_world or world
    sim = World(
        WorldParams(
            object_name=lib.object_name, floor=params.floor, obstacles=_walls(simulated),
            prisms=prisms_of(simulated),
        )
    )  # fmt: skip
    observer = Observer(
        params.sensing, OBJECTS[lib.object_name], ROBOT, np.random.default_rng([seed, 104729])
    )
    scene = World(sim.params) if params.sensing == Sensing.DEPTH else None  # renders depth images
    if scene is not None:
        observer.attach(scene)
    observer.prior = s
    robot = SimRobot(sim, lib.object_name, observer, params.sensing, perturb, sim_world or world)
    if live is not None:
        robot.live = _publish_live(live, world, lib, robot, (s, g))
    try:
        sim.place_object(s)
        sim.settle(0.5)
        sim.place_robot(_first_robot_pose(sim, approach_planners(world, lib), lib, first_plan, s))
        result = execute_policy(robot, world, lib, s, g, first_plan, params, plan_params, seed)
        if robot.live is not None:
            robot.live.finish()
    finally:
        sim.close()
        if scene is not None:
            scene.close()
    result.wall_time_s = time.perf_counter() - t_wall
    if log_path is not None:
        settings = {"execute": asdict(params), "plan": asdict(plan_params), "seed": seed}
        _write_log(log_path, robot, lib, result, (world, s, g), settings, overwrite=overwrite)
    return result


def _publish_live(
    live: LiveLog, world: PlanWorld, lib: Library, robot: SimRobot, task: tuple[FloatArray, ...]
) -> TickPublisher:
    """Advertise the run's channels, send the map and the scene, return the tick publisher."""
    start, goal = task
    live.advertise(
        {
            **canonical_channels(lib.object_name),
            topics.MAP: "nav_msgs/msg/OccupancyGrid",
            SCENE_TOPIC: topics.MARKERS_MSGTYPE,
        }
    )
    write_occupancy_grid(live, world, T0_NS)
    live.write_markers(
        T0_NS, scene_markers(world, lib.object_footprint, start, goal), topic=SCENE_TOPIC
    )
    markers = footprint_markers(lib)
    return TickPublisher(live, lib.object_name, robot.record, robot.record.events, markers)


def execution_metadata(
    lib: Library, result: Execution, settings: dict[str, Any] | None = None
) -> dict[str, str]:
    """Return the ``pushlog.execute`` metadata record: the summary and the library used.

    ``settings``: the executor's and the (re)planner's parameters and the seed (``params``).

    ``library_id`` is :meth:`Library.content_id`; ``sequence_starts`` maps each sequence
    the execution pushed to its recorded start ℘R₁ (x, y, θ), so that ``pushlog ingest``
    can tell an executed push that started where its sequence did (a trial of it) from one
    that did not.
    """
    by_id = {q.sequence_id: q for q in lib.sequences}
    used = sorted({st.sequence_id for st in result.steps})
    meta: dict[str, object] = {
        **result.to_json(),
        "library_id": lib.content_id(),
        "object": lib.object_name,
        "sequence_starts": {
            str(i): [float(v) for v in by_id[i].sequence.robot_in_object[0]] for i in used
        },
    }
    if settings is not None:
        meta["params"] = settings
    return {k: v if isinstance(v, str) else json.dumps(v) for k, v in meta.items()}


SCENE_TOPIC = "/pushlog/execute/scene"
PLAN_TOPIC = "/pushlog/execute/plan"  # every plan's steps, at the instant it was made
PLAN_PATH_TOPIC = "/pushlog/execute/plan/path"  # its object route (nav_msgs/Path)
EXPECTED_TOPIC = "/pushlog/execute/expected"
D2_TOPIC = "/pushlog/execute/d2"  # each push's d² against its expected outcome, at rest
THRESHOLD_TOPIC = "/pushlog/execute/d2_threshold"  # the d² above which it was a deviation


def footprint_markers(lib: Library) -> list[MarkerSpec]:
    """Return the object's and the robot's outlines, drawn in their own frames."""
    outline = tuple((float(x), float(y)) for x, y in lib.object_footprint)
    robot_fp = tuple((float(x), float(y)) for x, y in lib.robot_footprint)
    return [
        MarkerSpec("footprint", 0, lib.object_name, outline, (1.0, 0.55, 0.1, 1.0)),
        MarkerSpec("footprint", 1, topics.BASE_FRAME, robot_fp, (0.2, 0.6, 1.0, 1.0)),
    ]


def _write_expected(log: TrialLogWriter, rec: _Record, result: Execution) -> None:
    """Write each push's 3σ ellipse of its expected pose at the instant the push starts."""
    push_starts = [
        e.t_ns for e in sorted(rec.events, key=lambda e: e.t_ns) if e.kind == EventKind.PUSH_START
    ]
    for k, (mean, cov) in enumerate(result.expected):
        marker = MarkerSpec(
            "expected",
            k,
            topics.MAP_FRAME,
            tuple((float(x), float(y)) for x, y in se2.covariance_ellipse(mean, cov)),
            (1.0, 0.2, 0.2, 1.0),
            0.02,
        )
        at = push_starts[k] if k < len(push_starts) else (rec.t_ns[-1] if rec.t_ns else 0)
        log.write_markers(at, [marker], topic=EXPECTED_TOPIC)


def _write_log(
    path: Path,
    robot: SimRobot,
    lib: Library,
    result: Execution,
    task: tuple[PlanWorld, FloatArray, FloatArray],
    settings: dict[str, Any],
    *,
    overwrite: bool,
) -> None:
    """Write the execution log: ticks, events, the map and scene, each step's expectation.

    The log is self-contained: ``/map`` and the obstacles, start and goal
    (``/pushlog/execute/scene``) at the first instant, and each push's 3σ ellipse of the
    expected pose on ``/pushlog/execute/expected`` at the instant that push starts (markers
    persist in Foxglove, so the ellipses accumulate as the execution plays).
    """
    name = lib.object_name
    rec = robot.record
    world, start, goal = task
    with TrialLogWriter(path, overwrite=overwrite) as log:
        log.set_metadata("pushlog.execute", execution_metadata(lib, result, settings))
        write_ticks(log, name, rec, rec.events, footprint_markers(lib))
        t0 = rec.t_ns[0] if rec.t_ns else 0
        write_occupancy_grid(log, world, t0)
        log.write_markers(
            t0, scene_markers(world, lib.object_footprint, start, goal), topic=SCENE_TOPIC
        )
        _write_expected(log, rec, result)
        # the plan's events are step -1 (Robot.event): the first plan, then each replan
        planned = [
            e.t_ns
            for e in sorted(rec.events, key=lambda e: e.t_ns)
            if e.kind == EventKind.TRIAL_START and e.trial == -1
        ]
        for k, (_, plan) in enumerate(result.plans):
            at = t0 if k == 0 else (planned[k] if k < len(planned) else t0)
            write_plan_steps(log, plan, lib, at, PLAN_TOPIC, PLAN_PATH_TOPIC)
        store = log.store
        rests = [
            e.t_ns for e in sorted(rec.events, key=lambda e: e.t_ns) if e.kind == EventKind.AT_REST
        ]
        for t, st in zip(rests, result.steps, strict=False):
            for topic, value in ((D2_TOPIC, st.d2), (THRESHOLD_TOPIC, st.threshold)):
                msg = store.types["std_msgs/msg/Float64"](data=float(value))
                log.write_message(topic, "std_msgs/msg/Float64", t, msg)
