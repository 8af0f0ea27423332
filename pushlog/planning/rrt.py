"""The achievable sequence-RRT (docs/method.md, "Planning"; paper §3.3).

The main loop (compiled: :func:`pushlog.planning.rrt_kernels.grow`) reads like the algorithm::

    sample  ← goal with probability goal_bias, else a random pose in the map
    near    ← the live node most similar to the sample: (dmax / dist) · cos(Δθ)
    extend  ← among near's untried sequences whose outcome X ⊕ μ lands in the goal
              tolerance, or else the one whose outcome is most similar to the sample,
              the first that is achievable from near; add X ⊕ μ as a child
    goal?   ← the child is within δ of the goal position and ω of its heading

Achievable from X: the robot's keyframes X ⊕ ℘Oᵢ ⊕ ℘Rᵢ (its start pose among them) and the
object's keyframes X ⊕ ℘Oᵢ are free, and so is the object at the 7 sigma points of its
final pose. Two additions to the paper's loop (both allowed by the design): every (node,
sequence) pair is tried at most once and a node with nothing left is retired from the
nearest-node search; a child that lands inside the goal tolerance is taken at once.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.index import SequenceIndex
from pushlog.planning.kernels import achievable, bucket_insert, grow
from pushlog.planning.params import PlanParams
from pushlog.planning.world import World
from pushlog.types.plan import Status

FloatArray = npt.NDArray[np.float64]


def thresholds(
    resolution: float, object_fp: Footprint, robot_fp: Footprint, clearance: float
) -> FloatArray:
    """Return the kernels' (object radius, object threshold, robot radius, robot threshold).

    A footprint is free where its centre is farther than its radius from every occupied
    cell, or else where every sample point is farther than the threshold (its cover radius
    plus a cell diagonal); the object's both grow by ``clearance``.
    """
    margin = resolution * math.sqrt(2.0)
    return np.array(
        [
            object_fp.radius + clearance,
            object_fp.cover + margin + clearance,
            robot_fp.radius,
            robot_fp.cover + margin,
        ]
    )


def achievable_from(
    world: World,
    object_fp: Footprint,
    robot_fp: Footprint,
    index: SequenceIndex,
    pose: npt.ArrayLike,
    clearance: float = 0.0,
    sequences: npt.ArrayLike | None = None,
) -> npt.NDArray[np.bool_]:
    """Return, per sequence of ``index``, whether it is achievable from ``pose``.

    The planner's own test (robot and object keyframes, the sigma points of the outcome):
    the executor asks it again before each push from where the object actually rests.
    ``sequences``: test only these (indices into ``index``), in that order.
    """
    g = world.grid
    fps = thresholds(g.resolution, object_fp, robot_fp, clearance)
    todo = np.arange(len(index)) if sequences is None else np.asarray(sequences)
    out: npt.NDArray[np.bool_] = achievable(
        np.asarray(pose, dtype=np.float64),
        np.ascontiguousarray(todo, dtype=np.int64),
        index.object_checks,
        index.robot_keyframes,
        fps[0],
        object_fp.points,
        fps[1],
        fps[2],
        robot_fp.points,
        fps[3],
        g.dist,
        g.origin[0],
        g.origin[1],
        g.resolution,
    )
    return out


@dataclass
class Tree:
    """The search tree: node poses, parents and the sequence that made each node."""

    capacity: int
    poses: FloatArray = field(init=False)
    parent: npt.NDArray[np.int64] = field(init=False)
    seq: npt.NDArray[np.int64] = field(init=False)
    alive: npt.NDArray[np.bool_] = field(init=False)
    size: int = 0
    buckets: tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], float, float, float] | None = None

    def __post_init__(self) -> None:
        """Allocate the arrays once."""
        self.poses = np.zeros((self.capacity, 3))
        self.parent = np.full(self.capacity, -1, dtype=np.int64)
        self.seq = np.full(self.capacity, -1, dtype=np.int64)
        self.alive = np.zeros(self.capacity, dtype=bool)

    def add(self, pose: FloatArray, parent: int, seq: int) -> int:
        """Add a node; return its index."""
        k = self.size
        self.poses[k] = pose
        self.parent[k] = parent
        self.seq[k] = seq
        self.alive[k] = True
        self.size += 1
        if self.buckets is not None:
            head, nxt, ox, oy, cell = self.buckets
            bucket_insert(head, nxt, k, float(pose[0]), float(pose[1]), ox, oy, cell)
        return k

    def index_positions(self, bounds: tuple[float, float, float, float], cell: float = 0.5) -> None:
        """Keep a spatial hash of the node positions for the nearest-node search."""
        x0, y0, x1, y1 = bounds
        shape = (max(1, math.ceil((y1 - y0) / cell)), max(1, math.ceil((x1 - x0) / cell)))
        head = np.full(shape, -1, dtype=np.int64)
        nxt = np.full(self.capacity, -1, dtype=np.int64)
        self.buckets = (head, nxt, x0, y0, cell)
        for k in range(self.size):
            bucket_insert(
                head, nxt, k, float(self.poses[k, 0]), float(self.poses[k, 1]), x0, y0, cell
            )

    def chain(self, node: int) -> list[int]:
        """Return the nodes from the root to ``node``."""
        out = []
        while node >= 0:
            out.append(node)
            node = int(self.parent[node])
        return out[::-1]

    def kill_subtree(self, node: int) -> None:
        """Retire a node and every descendant (a step that proved unachievable)."""
        dead = np.zeros(self.size, dtype=bool)
        dead[node] = True
        for k in range(node + 1, self.size):  # children are always added after parents
            if self.parent[k] >= 0 and dead[self.parent[k]]:
                dead[k] = True
        self.alive[: self.size] &= ~dead


class SequenceRRT:
    """One planning problem: world, footprints, sequence index, parameters, seeded rng."""

    def __init__(
        self,
        world: World,
        object_fp: Footprint,
        robot_fp: Footprint,
        index: SequenceIndex,
        params: PlanParams,
        rng: np.random.Generator,
    ) -> None:
        """Prepare the problem; :meth:`solve` runs it."""
        self.world = world
        self.checker = Checker(world.grid)
        self.object_fp = object_fp
        self.robot_fp = robot_fp
        self.index = index
        self.params = params
        self.rng = rng
        self.tree = Tree(params.node_cap)
        self.tree.index_positions(world.bounds)
        n_seq = len(index)
        self.tried = np.zeros((params.node_cap, n_seq), dtype=bool)
        self.achievable = np.zeros((params.node_cap, n_seq), dtype=np.int8)  # 0 ?, 1 yes, -1 no
        self.checks = 0
        self.iterations = 0
        self.exhausted = False  # NO_PLAN because every node was retired (not the node cap)

    # -- the steps ----------------------------------------------------------------------

    def object_free(self, poses: FloatArray) -> npt.NDArray[np.bool_]:
        """Return whether the object is free at poses (..., 3)."""
        return self.checker.free(self.object_fp, poses)

    # -- the loop -----------------------------------------------------------------------

    def solve(
        self,
        start: FloatArray,
        goal: FloatArray,
        deadline: float | None = None,
        node_cap: int | None = None,
    ) -> tuple[Status, int]:
        """Grow the tree from ``start`` (or continue it) until a node reaches the goal.

        The loop runs compiled (:func:`pushlog.planning.rrt_kernels.grow`) on batches of draws
        from the seeded generator; the time limit is checked between batches. Returns the
        status and the goal node (-1 unless EXACT). ``node_cap``: stop at this many nodes
        instead of ``params.node_cap`` (NO_PLAN; call again to go on).
        """
        p = self.params
        t = self.tree
        if t.size == 0:
            t.add(np.asarray(start, dtype=np.float64), -1, -1)
        assert t.buckets is not None
        head, nxt, _, _, cell = t.buckets
        g = self.world.grid
        fps = thresholds(g.resolution, self.object_fp, self.robot_fp, p.clearance)
        cap = p.node_cap if node_cap is None else min(node_cap, p.node_cap)
        params = np.array([p.goal_bias, p.delta, p.omega, self.world.dmax, float(cap)])
        size = np.array([t.size], dtype=np.int64)
        bounds = np.array(self.world.bounds, dtype=np.float64)
        goal_arr = np.asarray(goal, dtype=np.float64)
        while True:
            if deadline is not None and time.perf_counter() > deadline:
                return Status.TIMEOUT, -1
            draws = self.rng.random((256, 4))
            code, node, used = grow(
                draws, bounds, goal_arr, params,
                t.poses, t.parent, t.seq, t.alive, size, head, nxt, cell,  # the tree
                self.tried, self.achievable,
                self.index.mean, self.index.object_checks, self.index.robot_keyframes,
                fps, self.object_fp.points, self.robot_fp.points,
                g.dist, np.array(g.origin), g.resolution,  # the map's distance grid
            )  # fmt: skip
            t.size = int(size[0])
            self.iterations += int(used)
            if code == 1:
                return Status.EXACT, int(node)
            if code in (2, 3):
                self.exhausted = code == 3
                return Status.NO_PLAN, -1
