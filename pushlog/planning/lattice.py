"""The lattice search: the fewest pushes from a start to the goal, and the planner's --improve.

The sequence-RRT returns its first solution. This search answers how far that is from the
fewest pushes the library allows: weighted A* over the sequences, every edge the RRT's own
achievability test, nodes at their exact poses X ⊕ μ, merged only when they fall in the same
cell of an (x, y, θ) lattice with no fewer pushes. The heuristic (distance beyond δ over the
longest push, heading error beyond ω over the largest turn) never over-estimates, so with
weight 1 a search that empties its queue has found the fewest pushes on that lattice.

:func:`improve` is the anytime mode: after the RRT's first plan of N pushes, weighted A* with
falling weights (3, 2, 1.5, 1), each bounded by the best plan so far, within one budget of
expanded nodes (a count, so the result does not depend on the machine). With
``PlanParams.risk_weight`` a push that ends near obstacles costs more than 1
(:func:`pushlog.planning.lattice_kernels.push_risk`): the search then trades pushes for clearance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.planning.collision import Footprint
from pushlog.planning.index import SequenceIndex
from pushlog.planning.kernels import lattice_key, lattice_search, push_risk
from pushlog.planning.params import PlanParams
from pushlog.planning.rrt import thresholds
from pushlog.planning.world import World

FloatArray = npt.NDArray[np.float64]
WEIGHTS = (3.0, 2.0, 1.5, 1.0)  # the anytime schedule: fast and loose first, exact last


@dataclass(frozen=True, slots=True)
class LatticeResult:
    """A lattice search's best chain of pushes (empty when it found none)."""

    poses: FloatArray  # (P + 1, 3) the object's rest poses, start first
    sequences: npt.NDArray[np.int64]  # (P,) indices into the sequence index
    expanded: int  # nodes expanded (the budget's unit)
    generated: int  # nodes kept
    complete: bool  # the queue emptied: nothing cheaper exists on this lattice (weight 1)
    weight: float
    cost: float = math.inf  # pushes plus their risk (PlanParams.risk_weight)

    @property
    def found(self) -> bool:
        """Return whether a plan was found."""
        return len(self.poses) > 0

    @property
    def pushes(self) -> int:
        """Return the number of pushes (0 when none was found)."""
        return int(self.sequences.size)


def cell_of(pose: npt.ArrayLike, world: World, cell: float, bins: int) -> int:
    """Return the lattice key of a pose (as the search computes it)."""
    x, y, th = (float(v) for v in np.asarray(pose, dtype=np.float64))
    x0, y0, x1, y1 = world.bounds
    nx = math.ceil((x1 - x0) / cell) + 1
    ny = math.ceil((y1 - y0) / cell) + 1
    return int(lattice_key(x, y, th, x0, y0, cell, nx, ny, bins))


def search(
    world: World,
    object_fp: Footprint,
    robot_fp: Footprint,
    index: SequenceIndex,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    params: PlanParams,
    *,
    weight: float = 1.0,
    max_expansions: int = 100_000,
    bound: float = math.inf,
    forbidden: Sequence[int] = (),
) -> LatticeResult:
    """Return the fewest pushes (weight 1) found from ``start`` to ``goal`` under ``bound``.

    ``params`` gives the goal tolerance, the clearance and the lattice (``lattice_cell`` m,
    ``lattice_bins`` headings); ``forbidden`` holds edges (parent cell · S + sequence) that
    must not be used, e.g. steps the robot could not reach.
    """
    g = world.grid
    fps = thresholds(g.resolution, object_fp, robot_fp, params.clearance)
    knobs = np.array(
        [
            params.delta, params.omega, params.lattice_cell, float(params.lattice_bins), weight,
            float(max_expansions), bound, params.risk_weight, params.risk_distance,
        ]
    )  # fmt: skip
    code, poses, parent, seq, node, expanded, generated, cost = lattice_search(
        np.asarray(start, dtype=np.float64),
        np.asarray(goal, dtype=np.float64),
        np.array(world.bounds, dtype=np.float64),
        knobs,
        index.mean, index.object_checks, index.robot_keyframes,
        fps, object_fp.points, robot_fp.points,
        g.dist, np.array(g.origin, dtype=np.float64), g.resolution,  # the map's distance grid
        np.array(sorted(set(forbidden)), dtype=np.int64),
    )  # fmt: skip
    complete = code == 2 or (code == 1 and expanded < max_expansions)
    if code != 1:
        return LatticeResult(
            np.zeros((0, 3)), np.zeros(0, dtype=np.int64), expanded, generated, complete, weight
        )
    chain = []
    k = int(node)
    while k >= 0:
        chain.append(k)
        k = int(parent[k])
    chain.reverse()
    return LatticeResult(
        poses[chain], seq[chain[1:]].astype(np.int64), expanded, generated, complete, weight, cost
    )


def plan_cost(
    world: World, object_fp: Footprint, poses: npt.ArrayLike, params: PlanParams
) -> float:
    """Return the lattice search's cost of a chain of rest poses (start first)."""
    g = world.grid
    radius = object_fp.radius + params.clearance  # the kernels' object radius (thresholds)
    rest = np.asarray(poses, dtype=np.float64)[1:]
    return float(
        sum(
            1.0
            + push_risk(
                float(p[0]),
                float(p[1]),
                g.dist,
                float(g.origin[0]),
                float(g.origin[1]),
                g.resolution,
                float(radius),
                params.risk_weight,
                params.risk_distance,
            )
            for p in rest
        )
    )


def improve(
    world: World,
    object_fp: Footprint,
    robot_fp: Footprint,
    index: SequenceIndex,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    params: PlanParams,
    bound: float,
    budget: int,
    forbidden: Sequence[int] = (),
) -> tuple[LatticeResult | None, int]:
    """Look for a plan cheaper than ``bound`` within ``budget`` expanded nodes.

    The cost is the push count, plus each push's risk with ``params.risk_weight``
    (:func:`plan_cost`). Returns the cheapest found (None when none beats ``bound``) and
    the expansions used.
    """
    best: LatticeResult | None = None
    used = 0
    for w in WEIGHTS:
        left = budget - used
        if left <= 0:
            break
        r = search(
            world,
            object_fp,
            robot_fp,
            index,
            start,
            goal,
            params,
            weight=w,
            max_expansions=left,
            bound=bound if best is None else best.cost,
            forbidden=forbidden,
        )
        used += r.expanded
        if r.found:
            best = r
        if w == 1.0 and r.complete:
            break
    return best, used
