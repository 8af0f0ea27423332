"""One push out of a pose where the conservative checks leave no plan (hemmed in).

The sequence-RRT's checks keep a safety margin of about 6 cm (docs/method.md, "Planning"):
near a wall every sequence can fail them, even with ζ = 0, and the object would stay where
the last push left it. From such a pose :func:`escape_step` checks each reliable sequence
on the scene's exact polygons instead (shapely, a 1 cm clearance): the robot's start and
every keyframe of the robot, and the object at its mean final pose, must keep the
clearance; the object's keyframes too, or — when it rests against an obstacle — overlap it
no more than it does at rest. Of the pushes
that pass and that the robot can reach, it takes the one whose outcome lies farthest from
the obstacles (the raster's distance field), ties broken by the distance to the goal. The
executor pushes once and plans again from where the object then rests.

Only scene worlds have exact polygons; in a raster map (a ROS map) there is no escape.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from pushlog.geometry import se2
from pushlog.planning.robot import RobotPlanner
from pushlog.planning.world import World, polygon_at
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Plan, PlanStep, Status

FloatArray = npt.NDArray[np.float64]
ESCAPE_CLEARANCE_M = 0.01


def _exactly_free(
    world: World, obstacles: BaseGeometry | None, polys: list[shapely.Polygon], clearance: float
) -> bool:
    x0, y0, x1, y1 = world.bounds
    inner = shapely.box(x0 + clearance, y0 + clearance, x1 - clearance, y1 - clearance)
    if not all(inner.contains(p) for p in polys):
        return False
    if obstacles is None:
        return True
    return bool(min(shapely.distance(obstacles, polys)) > clearance)


def _object_clear(
    obstacles: BaseGeometry | None,
    start: shapely.Polygon,
    polys: list[shapely.Polygon],
    clearance: float,
) -> bool:
    """Return whether the object's keyframes keep clear, or at least get no deeper.

    An object resting against an obstacle (as a push can leave it) touches it at the
    start; its first keyframes may touch it too, as long as they overlap it no more than the
    start does (the push moves it off, not into it).
    """
    if obstacles is None:
        return True
    if float(shapely.distance(obstacles, start)) > clearance:
        return bool(min(shapely.distance(obstacles, polys)) > clearance)
    allowed = float(shapely.intersection(obstacles, start).area) + 1e-6
    return all(float(shapely.intersection(obstacles, p).area) <= allowed for p in polys)


def _candidate(
    world: World,
    lib: Library,
    obstacles: BaseGeometry | None,
    q: LibrarySequence,
    start: FloatArray,
    clearance: float,
) -> tuple[FloatArray, FloatArray] | None:
    """Return (expected outcome, robot start) if the push is exactly free from ``start``."""
    seq = q.sequence
    kf = seq.keyframes
    obj = se2.compose(start, seq.object_in_start[kf])
    rob = se2.compose(obj, seq.robot_in_object[kf])
    final = se2.compose(start, q.stats.mean)
    robot_polys = [polygon_at(lib.robot_footprint, p) for p in rob]
    end = polygon_at(lib.object_footprint, final)
    if not _exactly_free(world, obstacles, [*robot_polys, end], clearance):
        return None
    object_polys = [polygon_at(lib.object_footprint, p) for p in obj[1:]]  # [0] is the start
    here = polygon_at(lib.object_footprint, start)
    if not _object_clear(obstacles, here, object_polys, clearance):
        return None
    return final, se2.compose(start, seq.robot_in_object[0])


def escape_step(
    world: World,
    lib: Library,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    robot_pose: npt.ArrayLike | None,
    robots: RobotPlanner,
    clearance: float = ESCAPE_CLEARANCE_M,
) -> Plan:
    """Return a one-push plan out of ``start`` checked on exact geometry, or NO_PLAN.

    ``robot_pose`` None: the robot is not anywhere yet (an execution's first plan) and
    starts at the push.
    """
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    here = None if robot_pose is None else np.asarray(robot_pose, dtype=np.float64)

    def done(status: Status, steps: tuple[PlanStep, ...], message: str) -> Plan:
        return Plan(status, steps, s, g, len(steps), 0, 0.0, 0, {"planner": "escape"}, message)

    if not world.obstacles and world.grid.occupied.any():
        return done(Status.NO_PLAN, (), "no exact obstacle polygons (a raster map): no escape")
    obstacles = shapely.union_all(world.obstacles) if world.obstacles else None
    ranked: list[tuple[float, float, int, FloatArray, FloatArray]] = []
    for k, q in enumerate(lib.kept):
        found = _candidate(world, lib, obstacles, q, s, clearance)
        if found is None:
            continue
        final, r1 = found
        room = float(world.grid.field(final[:2].reshape(1, 2))[0])
        ranked.append((-room, math.hypot(*(final[:2] - g[:2])), k, final, r1))
    for _, _, k, final, r1 in sorted(ranked, key=lambda c: (c[0], c[1], c[2])):
        q = lib.kept[k]
        path = np.array([r1]) if here is None else robots.path(here, r1, s)
        if path is None:
            continue
        cov = se2.rotate_covariance(q.stats.covariance, s[2])
        step = PlanStep(0, q.sequence_id, s.copy(), final, cov, r1, path)
        return done(Status.EXACT, (step,), "one push out on exact geometry")
    return done(
        Status.NO_PLAN, (), f"no push is free on exact geometry ({len(ranked)} fit, none reachable)"
    )
