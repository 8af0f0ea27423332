"""Compiled push-lattice search (numba): admissible bound, children, best-first search."""

from __future__ import annotations

import heapq
import math

import numpy as np
import numpy.typing as npt
from numba import njit, types
from numba.typed import Dict

from pushlog.planning.collision_kernels import _compose, _edge_free
from pushlog.planning.jit import FloatArray


@njit(cache=True)
def _pushes_left(
    x: float,
    y: float,
    th: float,
    gx: float,
    gy: float,
    gth: float,
    delta: float,
    omega: float,
    step_xy: float,
    step_th: float,
) -> float:
    """Return a lower bound on the pushes from (x, y, θ) to the goal tolerance.

    One push moves the object at most ``step_xy`` and turns it at most ``step_th`` (the
    largest outcome of any sequence), so the bound is admissible: 0 only inside the goal.
    """
    d = math.hypot(x - gx, y - gy) - delta
    a = abs((th - gth + math.pi) % (2.0 * math.pi) - math.pi) - omega
    n = 0.0
    if d > 0.0:
        n = math.ceil(d / step_xy) if step_xy > 0.0 else 1e9
    if a > 0.0:
        n = max(n, math.ceil(a / step_th) if step_th > 0.0 else 1e9)
    return n


@njit(cache=True)
def lattice_key(
    x: float, y: float, th: float, x0: float, y0: float, cell: float, nx: int, ny: int, bins: int
) -> int:
    """Return the lattice cell of a pose: (row · nx + column) · bins + heading bin."""
    i = min(max(int((x - x0) / cell), 0), nx - 1)
    j = min(max(int((y - y0) / cell), 0), ny - 1)
    t = int(((th + math.pi) % (2.0 * math.pi)) / (2.0 * math.pi) * bins) % bins
    return (j * nx + i) * bins + t


@njit(cache=True)
def _is_forbidden(forbidden: npt.NDArray[np.int64], edge: int) -> bool:
    """Return whether ``edge`` is in the sorted array ``forbidden``."""
    if forbidden.size == 0:
        return False
    p = np.searchsorted(forbidden, edge)
    return bool(p < forbidden.size and forbidden[p] == edge)


@njit(cache=True)
def _doubled(
    poses: FloatArray,
    parent: npt.NDArray[np.int64],
    seq: npt.NDArray[np.int64],
    depth: FloatArray,
    cells: npt.NDArray[np.int64],
) -> tuple[
    FloatArray,
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    FloatArray,
    npt.NDArray[np.int64],
]:
    """Return the node arrays with twice the room (their contents first)."""
    n = poses.shape[0]
    return (
        np.concatenate((poses, np.empty((n, 3)))),
        np.concatenate((parent, np.empty(n, dtype=np.int64))),
        np.concatenate((seq, np.empty(n, dtype=np.int64))),
        np.concatenate((depth, np.empty(n))),
        np.concatenate((cells, np.empty(n, dtype=np.int64))),
    )


@njit(cache=True)
def _largest_outcome(means: FloatArray) -> tuple[float, float]:
    """Return the longest displacement and the largest turn of any sequence's outcome."""
    step_xy = 0.0
    step_th = 0.0
    for s in range(means.shape[0]):
        step_xy = max(step_xy, math.hypot(means[s, 0], means[s, 1]))
        step_th = max(step_th, abs(means[s, 2]))
    return step_xy, step_th


@njit(cache=True)
def push_risk(
    x: float,
    y: float,
    dist: FloatArray,
    ox: float,
    oy: float,
    res: float,
    radius: float,
    weight: float,
    reference: float,
) -> float:
    """Return the extra cost of a push that ends with the object at (x, y): near obstacles.

    ``weight`` · max(0, 1 − c / ``reference``), c the clearance of the object's circumscribed
    disk (distance field at the centre minus ``radius``): 0 from ``reference`` m on, ``weight``
    in contact. The lattice search adds it to each push's cost of 1.
    """
    if weight <= 0.0:
        return 0.0
    h, w = dist.shape
    j = min(max(int((x - ox) / res), 0), w - 1)
    i = min(max(int((y - oy) / res), 0), h - 1)
    c = float(dist[i, j]) - radius
    return weight * max(0.0, 1.0 - c / reference)


@njit(cache=True)
def _children(
    x: FloatArray,
    g: float,
    best: float,
    parent_cell: int,
    goal: FloatArray,
    bounds: FloatArray,
    search: FloatArray,
    means: FloatArray,
    best_g: Dict,
    forbidden: npt.NDArray[np.int64],
    object_poses: FloatArray,
    robot_poses: FloatArray,
    fps: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    origin: FloatArray,
    res: float,
    steps: FloatArray,
    out: FloatArray,
) -> int:
    """Write the children of node ``x`` (cost ``g``) worth keeping into ``out``; their count.

    A child costs ``g`` + 1 + :func:`push_risk`. It is kept when it stays in the map, can
    still beat ``best``, lands in a cell not yet reached as cheaply, and its edge is allowed
    and achievable; the cheap tests first, the collision checks last. Rows: x, y, θ,
    sequence, cell, pushes left (the heuristic), cost.
    """
    x0, y0, x1, y1 = bounds[0], bounds[1], bounds[2], bounds[3]
    cell, bins = search[2], int(search[3])
    nx = math.ceil((x1 - x0) / cell) + 1
    ny = math.ceil((y1 - y0) / cell) + 1
    n_seq = means.shape[0]
    n = 0
    for s in range(n_seq):
        a, b, c = _compose(x, means[s, 0], means[s, 1], means[s, 2])
        c = (c + math.pi) % (2.0 * math.pi) - math.pi
        if not (x0 <= a <= x1 and y0 <= b <= y1):
            continue
        hc = _pushes_left(
            a, b, c, goal[0], goal[1], goal[2], search[0], search[1], steps[0], steps[1]
        )
        cost = (
            g + 1.0 + push_risk(a, b, dist, origin[0], origin[1], res, fps[0], search[7], search[8])
        )
        if cost + hc >= best:
            continue
        kc = lattice_key(a, b, c, x0, y0, cell, nx, ny, bins)
        if best_g.get(kc, np.inf) <= cost:
            continue
        if _is_forbidden(forbidden, parent_cell * n_seq + s) or not _edge_free(
            x, s, object_poses, robot_poses, fps, obj_points, rob_points, dist, origin, res
        ):
            continue
        out[n, 0], out[n, 1], out[n, 2] = a, b, c
        out[n, 3], out[n, 4], out[n, 5], out[n, 6] = s, kc, hc, cost
        n += 1
    return n


@njit(cache=True)
def lattice_search(
    start: FloatArray,
    goal: FloatArray,
    bounds: FloatArray,
    search: FloatArray,
    means: FloatArray,
    object_poses: FloatArray,
    robot_poses: FloatArray,
    fps: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    origin: FloatArray,
    res: float,
    forbidden: npt.NDArray[np.int64],
) -> tuple[int, FloatArray, npt.NDArray[np.int64], npt.NDArray[np.int64], int, int, int, float]:
    """Weighted A* over the sequences on an (x, y, θ) lattice; the cheapest plan it finds.

    A push costs 1 plus :func:`push_risk` (0 unless a clearance cost is asked for): without
    it, the cost is the push count. Nodes keep their exact poses (X ⊕ μ, as the RRT's do);
    the lattice only merges nodes: a child is dropped when its cell was already reached at
    no higher cost. Every edge is checked with the RRT's own achievability test. ``search``
    = (delta, omega, cell, heading bins, weight, max expansions, bound, risk weight, risk
    reference distance): a child that cannot beat ``bound`` (its cost plus
    :func:`_pushes_left`, which never over-estimates) is pruned, so with weight 1 the
    result is the cheapest on the lattice once the queue holds nothing under the best found.
    ``forbidden``: sorted keys cell · S + sequence of edges the caller rejected.

    Returns (code, poses, parents, sequences, goal node, expanded, generated, cost): code 1
    a plan (the best found, its cost), 2 the queue ran empty without one, 0 the expansion
    budget ran out without one. Written here because no library searches this kind of graph
    (edges are composed poses, checked lazily against a distance field) within a node budget.
    """
    cell, bins, weight, budget, bound = (
        search[2],
        int(search[3]),
        search[4],
        int(search[5]),
        search[6],
    )
    x0, y0, x1, y1 = bounds[0], bounds[1], bounds[2], bounds[3]
    steps = np.array(_largest_outcome(means))
    best_g = Dict.empty(key_type=types.int64, value_type=types.float64)
    poses, parent, seq, depth, cells = _doubled(
        start.reshape(1, 3),
        np.full(1, -1),
        np.full(1, -1),
        np.zeros(1),
        np.full(
            1,
            lattice_key(
                start[0],
                start[1],
                start[2],
                x0,
                y0,
                cell,
                math.ceil((x1 - x0) / cell) + 1,
                math.ceil((y1 - y0) / cell) + 1,
                bins,
            ),
        ),
    )
    size = 1
    best_g[cells[0]] = 0.0
    h0 = _pushes_left(
        start[0],
        start[1],
        start[2],
        goal[0],
        goal[1],
        goal[2],
        search[0],
        search[1],
        steps[0],
        steps[1],
    )
    heap = [(weight * h0, h0, 0, 0)]
    count = 1
    goal_node = -1
    best = bound
    if h0 == 0.0:
        return 1, poses[:1].copy(), parent[:1].copy(), seq[:1].copy(), 0, 0, 1, 0.0
    expanded = 0
    kids = np.empty((means.shape[0], 7))  # a node's children: pose, sequence, cell, h, cost
    while heap:
        _, h, _, k = heapq.heappop(heap)
        g = depth[k]
        if g + h >= best:
            continue  # cannot beat the best plan found (or the bound)
        if best_g.get(cells[k], -1.0) < g:
            continue  # its cell was reached more cheaply since it was queued
        if expanded >= budget:
            break
        expanded += 1
        n = _children(
            poses[k],
            g,
            best,
            cells[k],
            goal,
            bounds,
            search,
            means,
            best_g,
            forbidden,
            object_poses,
            robot_poses,
            fps,
            obj_points,
            rob_points,
            dist,
            origin,
            res,
            steps,
            kids,
        )
        for t in range(n):
            if size == poses.shape[0]:
                poses, parent, seq, depth, cells = _doubled(poses, parent, seq, depth, cells)
            poses[size] = kids[t, :3]
            parent[size], seq[size], depth[size] = k, int(kids[t, 3]), kids[t, 6]
            cells[size] = int(kids[t, 4])
            best_g[cells[size]] = kids[t, 6]
            if kids[t, 5] == 0.0:
                goal_node = size
                best = kids[t, 6]
            else:
                heapq.heappush(heap, (kids[t, 6] + weight * kids[t, 5], kids[t, 5], count, size))
                count += 1
            size += 1
    code = 1 if goal_node >= 0 else (2 if not heap else 0)
    return (
        code,
        poses[:size].copy(),
        parent[:size].copy(),
        seq[:size].copy(),
        goal_node,
        expanded,
        size,
        best,
    )
