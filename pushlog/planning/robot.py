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

import itertools
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
import numpy.typing as npt
import shapely

from pushlog.geometry import se2
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.kernels import grid_astar, se2_astar
from pushlog.planning.world import World, polygon_at

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

# Every OMPL query stops after this many state validity checks, a count, so that its answer
# depends on its seed only, never on the machine's load (issue: results that do not depend
# on the clock). Measured on four 15 m maps (148 approach queries): a solved query takes
# 4 400 checks median, 15 000 at p99, 86 000 at most; 200 000 is about what the former 1 s
# limit allowed on an idle machine (5–8 µs a check).
ROBOT_MAX_CHECKS: Final = 200_000
# A wall-clock limit stays only as a safety net against a pathological query; a query that
# reaches it is counted (``RobotPlanner.timeouts``) and reported as TIMEOUT by the planner.
SAFETY_TIME_LIMIT_S: Final = 60.0
# The raster search first (the robot's circumscribed disk: valid at any heading), then the
# lattice below, OMPL last where both find nothing (the planner asks none: see its
# RobotPlanner): a budget of expanded cells (a 15 m map has 22 500), and how many nearest
# free cells are tried to join a pose that touches the object to the raster.
GRID_MAX_EXPANSIONS: Final = 100_000
COARSE_CELL_M: Final = 0.1  # the search's cell: 150 × 150 on a 15 m map
ENTRY_CANDIDATES: Final = 24
# Where the disk finds nothing, the robot's (x, y, θ) lattice: cells of LATTICE_CELL_M,
# LATTICE_BINS headings, 8 moves and a turn by one bin (costing what the robot's farthest
# point travels), at most LATTICE_MAX_EXPANSIONS states; its states checked as the search
# reaches them, the path it gives checked every 2 cm and every TURN_STEP of turn.
TURN_STEP: Final = math.radians(5.0)
LATTICE_CELL_M: Final = 0.05
LATTICE_BINS: Final = 16
LATTICE_MAX_EXPANSIONS: Final = 200_000


_SEED: list[int] = []  # the OMPL seed asked for before OMPL was imported (seed_ompl)


def ompl_modules() -> tuple[Any, Any, Any]:
    """Return OMPL's base, geometric and util modules, with OMPL's logging off.

    The first call imports OMPL and applies the seed :func:`seed_ompl` kept for it.
    """
    from ompl import base as ob  # noqa: PLC0415 - heavy import, only when planning
    from ompl import geometric as og  # noqa: PLC0415
    from ompl import util as ou  # noqa: PLC0415

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    if _SEED:
        ou.RNG.setSeed(_SEED.pop())
    return ob, og, ou


def seed_ompl(seed: int) -> int:
    """Re-seed OMPL's global RNG (OMPL wants a seed > 0); return the OMPL seed.

    Before OMPL is imported the seed is kept and applied at its import (most plans never
    need OMPL: the robot's raster and lattice searches find their paths): the same state
    at its first use either way, without 0.02 s of import for the plans that do not.
    """
    value = int(seed) % (2**31 - 1) + 1
    _SEED[:] = [value]
    if "ompl.util" in sys.modules:
        ompl_modules()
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
        *,
        raster: bool = True,
        ompl: bool = True,
    ) -> None:
        """Prepare; each :meth:`path` call is one OMPL query of at most ``max_checks``.

        ``raster``: try the raster search and the lattice before OMPL (the planner); the
        executor's approach paths, which the robot drives, come from OMPL alone (see
        ``execution.policy``). ``ompl``: ask OMPL where the raster and the lattice found
        nothing (else the query has no path).
        """
        self.raster = raster
        self.ompl = ompl
        self.world = world
        self.checker = Checker(world.grid)
        self.robot = robot
        self.object_outline = object_outline
        self.max_checks = max_checks
        self.time_limit_s = time_limit_s
        self.timeouts = 0  # queries stopped by the wall-clock safety net, not the budget
        self.raster_queries = 0  # queries the raster search answered
        self.ompl_queries = 0  # queries the raster search left to OMPL
        self.pruned_queries = 0  # queries proved unsolvable on the raster, OMPL not asked
        self.lattice_queries = 0  # queries the (x, y, θ) lattice answered (the rasters not)
        self.ompl_log: list[tuple[int, bool]] = []  # per OMPL query: checks used, solved
        self._some_free: BoolArray | None = None
        robot_poly = shapely.Polygon(robot.outline)
        self._inscribed = float(robot_poly.exterior.distance(shapely.Point(0.0, 0.0)))
        self._static_free: BoolArray | None = None
        self._coarse = max(1, round(COARSE_CELL_M / world.grid.resolution))
        self._coarse_res = self._coarse * world.grid.resolution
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
        """Return whether the motion a → b is valid every ``step`` m and every TURN_STEP of turn."""
        n = max(
            2,
            math.ceil(float(np.hypot(*(b[:2] - a[:2]))) / step) + 1,
            math.ceil(abs(float(se2.wrap(b[2] - a[2]))) / TURN_STEP) + 1,
        )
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
            found = self._grid_path(a_clear, b_clear, obj) if self.raster else None
            self.raster_queries += found is not None
            if found is None and self.raster and not self._connected_at_all(a_clear, b_clear, obj):
                self.pruned_queries += 1  # no path for the robot's inscribed disk: none at all
                return None
            if found is None and self.raster:
                found = self._lattice_path(a_clear, b_clear, obj)
                self.lattice_queries += found is not None
            if found is None and self.ompl:
                found = self._ompl_path(a_clear, b_clear, obj)
                self.ompl_queries += 1
            if found is None:
                return None
            middle = list(found)
        return np.array([*head, *middle, *tail])

    def _disk_free(self, obj: shapely.Polygon) -> BoolArray:
        """Return the coarse cells where the robot fits at any heading (its circumscribed disk).

        A coarse cell (``COARSE_CELL_M``) is free when every raster cell in it is, so any
        point in it keeps the disk clear of the map; computed once. The object at rest blocks
        the cells whose centre lies within the robot's radius (plus half a cell diagonal) of
        its outline.
        """
        g, k, res = self.checker.grid, self._coarse, self._coarse_res
        if self._static_free is None:
            fine = g.dist - self.checker.margin > self.robot.radius
            h, w = (-(-n // k) for n in fine.shape)
            padded = np.zeros((h * k, w * k), dtype=np.bool_)
            padded[: fine.shape[0], : fine.shape[1]] = fine
            self._static_free = np.asarray(padded.reshape(h, k, w, k).all(axis=(1, 3)))
        free: BoolArray = self._static_free.copy()
        _close_near(free, g.origin, res, obj, self.robot.radius + res * 0.75)
        return free

    def _connected_at_all(self, a: FloatArray, b: FloatArray, obj: shapely.Polygon) -> bool:
        """Return False only if no robot path a → b can exist: a necessary condition.

        Every robot pose contains the robot's inscribed disk about its origin (radius r). The
        object is checked exactly, so a valid pose keeps its origin at least r from it. The
        map is checked at footprint samples whose cover radius is c, on a raster of cell
        size s: an occupied cell centre closer than r − c to the origin has a sample within
        c of it and fails, so the distance field at the origin's cell exceeds r − c − s√2.
        A raster cell is open if it is that far from the map and not wholly closer than r
        to the object; the 8-connected open cells then contain every real path, and no path
        between a's and b's cells proves there is none (on the fine raster, not the coarse
        one: the coarse cells' rounding would open gaps the robot cannot pass). Used to
        spare OMPL a query it could only exhaust its budget on (an object parked in the only
        doorway).
        """
        g = self.checker.grid
        res = g.resolution
        if self._some_free is None:
            need = max(self._inscribed - self.robot.cover - res * math.sqrt(2.0), 0.0)
            self._some_free = np.asarray(g.dist > need)
        open_: BoolArray = self._some_free.copy()
        too_close = self._inscribed - res * math.sqrt(2.0) / 2
        if too_close > 0:
            _close_near(open_, g.origin, res, obj, too_close, inclusive=False)
        (si, sj), (gi, gj) = (_cell_of(p, g.origin, res, open_.shape) for p in (a, b))
        open_[si, sj] = open_[gi, gj] = True  # both are valid poses
        return len(grid_astar(open_, si, sj, gi, gj, open_.size)) > 0

    def _cell(self, pose: FloatArray, shape: tuple[int, ...]) -> tuple[int, int]:
        """Return the coarse cell (row, column) holding ``pose``, clipped to the raster."""
        return _cell_of(pose, self.checker.grid.origin, self._coarse_res, shape)

    def _entry(
        self, pose: FloatArray, free: BoolArray, obj: shapely.Polygon, *, into: bool
    ) -> FloatArray | None:
        """Return the nearest disk-free cell centre joined to ``pose`` by a valid straight move.

        Within 1 m, nearest first; the joint keeps ``pose``'s heading. ``into``: the move
        runs from the cell to ``pose`` (the approach's end), else from ``pose`` to the cell.
        """
        g, res = self.checker.grid, self._coarse_res
        i, j = self._cell(pose, free.shape)
        r = math.ceil(1.0 / res)
        h, w = free.shape
        i0, i1, j0, j1 = max(i - r, 0), min(i + r + 1, h), max(j - r, 0), min(j + r + 1, w)
        ii, jj = np.nonzero(free[i0:i1, j0:j1])
        if ii.size == 0:
            return None
        cx = g.origin[0] + (jj + j0 + 0.5) * res
        cy = g.origin[1] + (ii + i0 + 0.5) * res
        order = np.argsort(np.hypot(cx - pose[0], cy - pose[1]), kind="stable")
        for k in order[:ENTRY_CANDIDATES]:
            cell = np.array([cx[k], cy[k], pose[2]])
            a, b = (cell, pose) if into else (pose, cell)
            if self.segment_valid(a, b, obj):
                return cell
        return None

    def _grid_path(self, a: FloatArray, b: FloatArray, obj: shapely.Polygon) -> FloatArray | None:
        """Return a path a → b through cells where the robot fits at any heading, or None.

        A* on the raster (deterministic, a count budget), joined to ``a`` and ``b`` by
        straight moves, the heading turned from a's to b's along the way, then shortened
        by straight shortcuts that the footprint check accepts. None sends the query to
        OMPL (tight spots where only the footprint, not its disk, passes).
        """
        free = self._disk_free(obj)
        ea = self._entry(a, free, obj, into=False)
        eb = self._entry(b, free, obj, into=True)
        if ea is None or eb is None:
            return None
        (si, sj), (gi, gj) = self._cell(ea, free.shape), self._cell(eb, free.shape)
        cells = grid_astar(free, si, sj, gi, gj, GRID_MAX_EXPANSIONS)
        if len(cells) == 0:
            return None
        g, res = self.checker.grid, self._coarse_res
        xy = np.column_stack(
            [g.origin[0] + (cells[:, 1] + 0.5) * res, g.origin[1] + (cells[:, 0] + 0.5) * res]
        )  # the first is ea's cell centre, the last eb's: the joints' ends
        run = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        share = run / run[-1] if run[-1] > 0 else np.zeros(len(run))
        turn = float(se2.wrap(b[2] - a[2]))
        inner = np.column_stack([xy, a[2] + turn * share])
        return self._shortcut(np.vstack([a, inner, b]), obj)

    def _lattice_path(
        self, a: FloatArray, b: FloatArray, obj: shapely.Polygon
    ) -> FloatArray | None:
        """Return a path a → b through the robot's (x, y, θ) lattice (turning as it goes), or None.

        The lattice's states are checked as the search reaches them (``kernels.se2_astar``);
        the path it returns — a and b joined to their nearest states, shortened — is checked
        as a whole, motion by motion.
        """
        g, cell, bins = self.checker.grid, LATTICE_CELL_M, LATTICE_BINS
        x0, y0 = g.origin  # the lattice covers the distance field's raster
        rows = max(1, math.ceil(g.dist.shape[0] * g.resolution / cell))
        cols = max(1, math.ceil(g.dist.shape[1] * g.resolution / cell))
        step = 2 * math.pi / bins

        def state(p: FloatArray) -> npt.NDArray[np.int64]:
            k = round(float(p[2]) / step) % bins
            i = min(max(int((p[1] - y0) / cell), 0), rows - 1)
            j = min(max(int((p[0] - x0) / cell), 0), cols - 1)
            return np.array([k, i, j], dtype=np.int64)

        ring = np.asarray(obj.exterior.coords[:-1], dtype=np.float64)
        reach = self.robot.radius + self._object_radius + self.robot.cover
        states = se2_astar(
            g.dist,
            np.array([x0, y0, g.resolution, cell, self.robot.radius * step / cell]),
            np.array(
                [self.robot.radius, self.robot.cover + self.checker.margin, self.robot.cover, reach]
            ),
            self.robot.points,
            ring,
            np.array([rows, cols, bins], dtype=np.int64),
            state(a),
            state(b),
            LATTICE_MAX_EXPANSIONS,
        )
        if len(states) == 0:
            return None
        inner = np.column_stack(
            [
                x0 + (states[:, 2] + 0.5) * cell,
                y0 + (states[:, 1] + 0.5) * cell,
                se2.wrap(states[:, 0] * step),
            ]
        )
        path = self._shortcut(np.vstack([a, inner, b]), obj)
        if all(self.segment_valid(p, q, obj) for p, q in itertools.pairwise(path)):
            return path
        return None

    def _shortcut(self, poses: FloatArray, obj: shapely.Polygon) -> FloatArray:
        """Keep fewer waypoints: from each kept one, go straight as far as the check allows.

        Every step between neighbours is valid already (joints checked, 8-connected cells
        free at any heading, no corner cut), so only the shortcuts are checked: galloping
        then bisecting for the farthest valid one (a few checks per waypoint, each chosen
        shortcut checked itself).
        """
        out = [poses[0]]
        k, n = 0, len(poses)
        while k < n - 1:
            good, step = k + 1, 1
            while good + step < n and self.segment_valid(poses[k], poses[good + step], obj):
                good += step
                step *= 2
            bad = min(good + step, n)
            while bad - good > 1:
                mid = (good + bad) // 2
                if self.segment_valid(poses[k], poses[mid], obj):
                    good = mid
                else:
                    bad = mid
            out.append(poses[good])
            k = good
        return np.array(out)

    def _ompl_path(self, a: FloatArray, b: FloatArray, obj: shapely.Polygon) -> FloatArray | None:
        query = SE2Query(self.max_checks, self.time_limit_s)
        found = se2_path(
            self.world.bounds, lambda x, y, th: self.valid((x, y, th), obj), a, b, query
        )
        self.timeouts += query.timed_out
        self.ompl_log.append((query.checks, found is not None))
        return found


def free_robot_start(robots: RobotPlanner, obj: FloatArray, push_start: FloatArray) -> FloatArray:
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


def _cell_of(
    pose: FloatArray, origin: tuple[float, float], res: float, shape: tuple[int, ...]
) -> tuple[int, int]:
    """Return the cell (row, column) of a raster of cell size ``res`` holding ``pose``, clipped."""
    j = min(max(int((pose[0] - origin[0]) / res), 0), shape[1] - 1)
    i = min(max(int((pose[1] - origin[1]) / res), 0), shape[0] - 1)
    return i, j


def _close_near(
    mask: BoolArray,
    origin: tuple[float, float],
    res: float,
    obj: shapely.Polygon,
    within: float,
    *,
    inclusive: bool = True,
) -> None:
    """Close (in place) the cells of ``mask`` whose centre lies ``within`` of ``obj``.

    ``inclusive``: a centre at exactly ``within`` is closed too. Only the window around the
    object's bounds is measured.
    """
    x0, y0, x1, y1 = obj.bounds
    h, w = mask.shape
    j0 = max(int((x0 - within - origin[0]) / res), 0)
    j1 = min(int((x1 + within - origin[0]) / res) + 1, w)
    i0 = max(int((y0 - within - origin[1]) / res), 0)
    i1 = min(int((y1 + within - origin[1]) / res) + 1, h)
    if j0 >= j1 or i0 >= i1:
        return
    jj, ii = np.meshgrid(np.arange(j0, j1), np.arange(i0, i1))
    d = shapely.distance(
        obj, shapely.points(origin[0] + (jj + 0.5) * res, origin[1] + (ii + 0.5) * res)
    )
    mask[i0:i1, j0:j1] &= ~((d <= within) if inclusive else (d < within))


@dataclass
class SE2Query:
    """The budget of one OMPL query, and how it ended."""

    max_checks: int
    time_limit_s: float = SAFETY_TIME_LIMIT_S
    checks: int = 0
    timed_out: bool = False


def se2_space(ob: Any, bounds: tuple[float, float, float, float]) -> Any:  # noqa: ANN401
    """Return OMPL's SE(2) state space bounded to ``bounds`` (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = bounds
    space = ob.SE2StateSpace()
    box = ob.RealVectorBounds(2)
    box.setLow(0, x0)
    box.setLow(1, y0)
    box.setHigh(0, x1)
    box.setHigh(1, y1)
    space.setBounds(box)
    return space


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
    space = se2_space(ob, bounds)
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
