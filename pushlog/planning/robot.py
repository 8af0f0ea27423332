"""Robot repositioning between pushes: an ordinary RRT for the robot's own footprint.

OMPL's geometric RRTConnect in SE(2), with path simplification, plans from the robot's
pose after a push (backed off straight first, since it ends in contact) to the next push's
start pose, around the map's obstacles and the object at rest there.

Determinism: every query sequence starts with :func:`seed_ompl`, which re-seeds OMPL's
global seed generator (each planner OMPL builds draws its seed from it), so a plan or an
execution depends on its own seed only, not on what the process planned before: the same
task gives the same approach paths in any worker of any executor. The object-level plan
does not depend on OMPL at all.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import numpy.typing as npt
import shapely

from pushlog.geometry import se2
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.world import World, polygon_at

FloatArray = npt.NDArray[np.float64]

# Every OMPL query stops after this many state validity checks, a count, so that its answer
# depends on its seed only, never on the machine's load (issue: results that do not depend
# on the clock). Measured on four 15 m maps (148 approach queries): a solved query takes
# 4 400 checks median, 15 000 at p99, 86 000 at most; 200 000 is about what the former 1 s
# limit allowed on an idle machine (5–8 µs a check).
ROBOT_MAX_CHECKS: Final = 200_000
# A wall-clock limit stays only as a safety net against a pathological query; a query that
# reaches it is counted (``RobotPlanner.timeouts``) and reported as TIMEOUT by the planner.
SAFETY_TIME_LIMIT_S: Final = 60.0


def ompl_modules() -> tuple[Any, Any, Any]:
    """Return OMPL's base, geometric and util modules, with OMPL's logging off."""
    from ompl import base as ob  # noqa: PLC0415 - heavy import, only when planning
    from ompl import geometric as og  # noqa: PLC0415
    from ompl import util as ou  # noqa: PLC0415

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    return ob, og, ou


def seed_ompl(seed: int) -> int:
    """Re-seed OMPL's global RNG (OMPL wants a seed > 0); return the OMPL seed."""
    _, _, ou = ompl_modules()
    value = int(seed) % (2**31 - 1) + 1
    ou.RNG.setSeed(value)
    return value


class RobotPlanner:
    """Plan the robot's own collision-free path, with the object at rest as an obstacle."""

    def __init__(
        self,
        world: World,
        robot: Footprint,
        object_outline: FloatArray,
        max_checks: int = ROBOT_MAX_CHECKS,
        time_limit_s: float = SAFETY_TIME_LIMIT_S,
    ) -> None:
        """Prepare; each :meth:`path` call is one OMPL query of at most ``max_checks``."""
        self.world = world
        self.checker = Checker(world.grid)
        self.robot = robot
        self.object_outline = object_outline
        self.max_checks = max_checks
        self.time_limit_s = time_limit_s
        self.timeouts = 0  # queries stopped by the wall-clock safety net, not the budget
        centroid = shapely.Polygon(object_outline).centroid
        reach = float(np.hypot(object_outline[:, 0], object_outline[:, 1]).max())
        self._object_radius = reach + math.hypot(centroid.x, centroid.y)

    def valid(self, pose: npt.ArrayLike, obj: shapely.Polygon) -> bool:
        """Return whether the robot at ``pose`` is clear of the map and of the object.

        Called thousands of times per OMPL query, so the common cases are answered with
        scalar arithmetic: a clear circle around the robot in the distance field, and a
        robot too far from the object to touch it.
        """
        x, y, th = (float(v) for v in np.asarray(pose, dtype=np.float64)[:3])
        g = self.checker.grid
        h, w = g.dist.shape
        j = min(max(int((x - g.origin[0]) / g.resolution), 0), w - 1)
        i = min(max(int((y - g.origin[1]) / g.resolution), 0), h - 1)
        if g.dist[i, j] - self.checker.margin <= self.robot.radius and not bool(
            self.checker.free(self.robot, np.array([x, y, th]))
        ):
            return False
        cx, cy = obj.centroid.x, obj.centroid.y
        if math.hypot(x - cx, y - cy) > self.robot.radius + self._object_radius + 0.01:
            return True
        return not polygon_at(self.robot.outline, (x, y, th)).intersects(obj)

    def all_valid(self, poses: FloatArray, obj: shapely.Polygon) -> npt.NDArray[np.bool_]:
        """Return :meth:`valid` for many poses (N, 3) at once."""
        ok = self.checker.free(self.robot, poses)
        if ok.any():
            outline = np.column_stack([self.robot.outline, np.zeros(len(self.robot.outline))])
            placed = se2.compose(poses[ok][:, None, :], outline[None, :, :])[..., :2]
            ok[ok] = ~shapely.intersects(shapely.polygons(placed), obj)
        return ok

    def segment_valid(
        self, a: FloatArray, b: FloatArray, obj: shapely.Polygon, step: float = 0.02
    ) -> bool:
        """Return whether the straight motion a → b is valid at ``step`` resolution."""
        n = max(2, math.ceil(float(np.hypot(*(b[:2] - a[:2]))) / step) + 1)
        return bool(self.all_valid(se2.interpolate(a, b, np.linspace(0.0, 1.0, n)), obj).all())

    def _clear_of(self, pose: FloatArray, obj: shapely.Polygon) -> FloatArray | None:
        """Back off straight from ``pose`` until the robot is clear (≤ 0.5 m)."""
        backs = np.array([[-d, 0.0, 0.0] for d in (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)])
        candidates = se2.compose(pose, backs)
        ok = self.all_valid(candidates, obj)
        return candidates[int(np.argmax(ok))] if ok.any() else None

    def path(
        self, start: npt.ArrayLike, goal: npt.ArrayLike, object_pose: npt.ArrayLike
    ) -> FloatArray | None:
        """Return robot poses (N, 3) from ``start`` to ``goal``, or None if none is found."""
        a, b = np.asarray(start, dtype=np.float64), np.asarray(goal, dtype=np.float64)
        obj = polygon_at(self.object_outline, object_pose)
        a_clear = self._clear_of(a, obj)
        b_clear = self._clear_of(b, obj)
        if a_clear is None or b_clear is None:
            return None
        head = [a] if not np.allclose(a, a_clear) else []
        tail = [b] if not np.allclose(b, b_clear) else []
        if np.allclose(a_clear, b_clear) or self.segment_valid(a_clear, b_clear, obj):
            middle = [a_clear, b_clear]
        else:
            found = self._ompl_path(a_clear, b_clear, obj)
            if found is None:
                return None
            middle = list(found)
        return np.array([*head, *middle, *tail])

    def _ompl_path(self, a: FloatArray, b: FloatArray, obj: shapely.Polygon) -> FloatArray | None:
        query = SE2Query(self.max_checks, self.time_limit_s)
        found = se2_path(
            self.world.bounds, lambda x, y, th: self.valid((x, y, th), obj), a, b, query
        )
        self.timeouts += query.timed_out
        return found


@dataclass
class SE2Query:
    """The budget of one OMPL query, and how it ended."""

    max_checks: int
    time_limit_s: float = SAFETY_TIME_LIMIT_S
    checks: int = 0
    timed_out: bool = False


def se2_path(
    bounds: tuple[float, float, float, float],
    valid: Callable[[float, float, float], bool],
    start: FloatArray,
    goal: FloatArray,
    query: SE2Query,
    spacing: float | None = None,
) -> FloatArray | None:
    """Solve one SE(2) query with OMPL's RRTConnect and simplify the path.

    ``valid(x, y, θ)`` is the state validity check; motions are checked every 5 cm. The
    search stops after ``query.max_checks`` checks (deterministic given OMPL's seed), or at
    the safety net ``query.time_limit_s`` (then ``query.timed_out``). With ``spacing`` the
    path is interpolated to about that many metres between states. Returns the path (N, 3),
    or None when OMPL finds no exact solution within the budget.
    """
    ob, og, _ = ompl_modules()
    x0, y0, x1, y1 = bounds
    space = ob.SE2StateSpace()
    box = ob.RealVectorBounds(2)
    box.setLow(0, x0)
    box.setLow(1, y0)
    box.setHigh(0, x1)
    box.setHigh(1, y1)
    space.setBounds(box)
    si = ob.SpaceInformation(space)

    def is_valid(state: Any) -> bool:  # noqa: ANN401 - an OMPL state
        query.checks += 1
        return valid(state.getX(), state.getY(), state.getYaw())

    deadline = time.perf_counter() + query.time_limit_s

    def stop() -> bool:
        if query.checks >= query.max_checks:
            return True
        if time.perf_counter() > deadline:
            query.timed_out = True
            return True
        return False

    si.setStateValidityChecker(is_valid)
    si.setStateValidityCheckingResolution(0.05 / max(x1 - x0, y1 - y0))
    si.setup()
    ss = og.SimpleSetup(si)
    s, g = space.allocState(), space.allocState()
    for st, pose in ((s, start), (g, goal)):
        st.setX(float(pose[0]))
        st.setY(float(pose[1]))
        st.setYaw(float(pose[2]))
    ss.setStartAndGoalStates(s, g)
    ss.setPlanner(og.RRTConnect(si))
    # OMPL's Python bindings have no iteration condition; a callable one counts our checks
    solved = ss.solve(ob.PlannerTerminationCondition(stop))
    out: FloatArray | None = None
    if solved and str(solved) == "Exact solution":
        ss.simplifySolution()
        path = ss.getSolutionPath()
        if spacing is not None:
            path.interpolate(max(2, math.ceil(path.length() / spacing)))
        out = np.array([(q.getX(), q.getY(), q.getYaw()) for q in path.getStates()])
        del path
    del ss, si, space, is_valid, stop
    return out
