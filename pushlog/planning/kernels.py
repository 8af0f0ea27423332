"""Compiled inner loops of the planner (numba).

The planner's per-iteration work is small arrays, where numpy's per-call overhead
dominates; these loops also stop at the first colliding point of a pose, which numpy
cannot. They compute exactly what :class:`pushlog.planning.collision.Checker` and
:func:`pushlog.planning.rrt.similarity` compute (the tests compare them).
"""

from __future__ import annotations

import heapq
import math

import numba.np.linalg
import numpy as np
import numpy.typing as npt
from numba import njit, types
from numba.core.registry import cpu_target
from numba.typed import Dict

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def _load_cpu_target() -> None:
    """Set numba's CPU target up now, without its BLAS probe's import of scipy.linalg.

    The first kernel numba loads sets its target up, and that imports numba.np.arraymath,
    which probes for BLAS by importing scipy.linalg: 0.13 s of a 1 s ``pushlog plan``, for
    nothing (no kernel here calls BLAS, and scipy is a dependency of pushlog). The probe is
    answered "available" while the target loads, and numba's own check put back at once,
    so that anything compiled later that does call BLAS is checked as numba checks it.
    """
    probe = numba.np.linalg.ensure_blas
    numba.np.linalg.ensure_blas = lambda: None
    try:
        cpu_target.target_context.refresh()
    finally:
        numba.np.linalg.ensure_blas = probe


_load_cpu_target()


@njit(cache=True)
def _pose_free(
    x: float,
    y: float,
    th: float,
    radius: float,
    points: FloatArray,
    dist: FloatArray,
    ox: float,
    oy: float,
    res: float,
    threshold: float,
) -> bool:
    h, w = dist.shape
    inv = 1.0 / res
    j = min(max(int((x - ox) * inv), 0), w - 1)
    i = min(max(int((y - oy) * inv), 0), h - 1)
    if dist[i, j] - res * math.sqrt(2.0) > radius:
        return True
    c, s = math.cos(th), math.sin(th)
    for n in range(points.shape[0]):
        px, py = points[n, 0], points[n, 1]
        j = min(max(int((x + c * px - s * py - ox) * inv), 0), w - 1)
        i = min(max(int((y + s * px + c * py - oy) * inv), 0), h - 1)
        if dist[i, j] <= threshold:
            return False
    return True


@njit(cache=True)
def free_poses(
    poses: FloatArray,
    radius: float,
    points: FloatArray,
    dist: FloatArray,
    ox: float,
    oy: float,
    res: float,
    threshold: float,
) -> BoolArray:
    """Return, per pose (M, 3), whether a footprint (sample points (P, 2)) is free there.

    Free if the centre's clearance lower bound exceeds ``radius``; otherwise only if every
    sample point's cell is farther than ``threshold`` from every occupied cell.
    """
    m = poses.shape[0]
    out = np.zeros(m, dtype=np.bool_)
    for k in range(m):
        out[k] = _pose_free(
            poses[k, 0], poses[k, 1], poses[k, 2], radius, points, dist, ox, oy, res, threshold
        )
    return out


@njit(cache=True)
def most_similar(
    poses: FloatArray, alive: BoolArray, n: int, tx: float, ty: float, tth: float, dmax: float
) -> int:
    """Return the index of the live pose most similar to (tx, ty, tθ), or -1."""
    best = -np.inf
    arg = -1
    for k in range(n):
        if not alive[k]:
            continue
        d = math.hypot(poses[k, 0] - tx, poses[k, 1] - ty)
        c = math.cos(poses[k, 2] - tth)
        sim = (np.inf if c > 0 else -np.inf) if d <= 1e-12 else dmax / d * c
        if sim > best or arg < 0:
            best = sim
            arg = k
    return arg


@njit(cache=True)
def _compose(x: FloatArray, px: float, py: float, pth: float) -> tuple[float, float, float]:
    c, s = math.cos(x[2]), math.sin(x[2])
    return x[0] + c * px - s * py, x[1] + s * px + c * py, x[2] + pth


@njit(cache=True)
def _all_free(
    x: FloatArray,
    poses: FloatArray,
    radius: float,
    points: FloatArray,
    threshold: float,
    dist: FloatArray,
    ox: float,
    oy: float,
    res: float,
) -> bool:
    """Return whether a footprint is free at every pose (K, 3) composed onto node ``x``."""
    for k in range(poses.shape[0]):
        a, b, c = _compose(x, poses[k, 0], poses[k, 1], poses[k, 2])
        if not _pose_free(a, b, c, radius, points, dist, ox, oy, res, threshold):
            return False
    return True


@njit(cache=True)
def achievable(
    x: FloatArray,
    todo: npt.NDArray[np.int64],
    object_poses: FloatArray,
    robot_poses: FloatArray,
    obj_radius: float,
    obj_points: FloatArray,
    obj_threshold: float,
    rob_radius: float,
    rob_points: FloatArray,
    rob_threshold: float,
    dist: FloatArray,
    ox: float,
    oy: float,
    res: float,
) -> BoolArray:
    """Return, per sequence in ``todo``, whether it is achievable from node pose ``x``.

    ``object_poses`` (S, K₁, 3): the object's keyframes and sigma points in S;
    ``robot_poses`` (S, K₂, 3): the robot's keyframes in S. Stops at the first collision.
    """
    out = np.zeros(todo.size, dtype=np.bool_)
    for t in range(todo.size):
        sq = todo[t]
        out[t] = _all_free(
            x, robot_poses[sq], rob_radius, rob_points, rob_threshold, dist, ox, oy, res
        ) and _all_free(
            x, object_poses[sq], obj_radius, obj_points, obj_threshold, dist, ox, oy, res
        )
    return out


@njit(cache=True)
def outcomes(
    x: FloatArray,
    means: FloatArray,
    idx: npt.NDArray[np.int64],
    tx: float,
    ty: float,
    tth: float,
    dmax: float,
    gx: float,
    gy: float,
    gth: float,
    delta: float,
    omega: float,
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Return the outcomes X ⊕ μ of sequences ``idx``, their similarity, their goal hits.

    The similarity is to the target pose; a hit is an outcome within the goal tolerance.
    """
    n = idx.size
    finals = np.empty((n, 3))
    sim = np.empty(n)
    hit = np.zeros(n, dtype=np.bool_)
    for t in range(n):
        a, b, c = _compose(x, means[idx[t], 0], means[idx[t], 1], means[idx[t], 2])
        c = (c + math.pi) % (2.0 * math.pi) - math.pi
        finals[t, 0], finals[t, 1], finals[t, 2] = a, b, c
        d = math.hypot(a - tx, b - ty)
        cs = math.cos(c - tth)
        if d <= 1e-12:
            sim[t] = np.inf if cs > 0 else -np.inf
        else:
            sim[t] = dmax / d * cs
        dg = (c - gth + math.pi) % (2.0 * math.pi) - math.pi
        hit[t] = math.hypot(a - gx, b - gy) <= delta and abs(dg) <= omega
    return finals, sim, hit


@njit(cache=True)
def bucket_insert(
    head: npt.NDArray[np.int64],
    nxt: npt.NDArray[np.int64],
    k: int,
    x: float,
    y: float,
    ox: float,
    oy: float,
    cell: float,
) -> None:
    """Insert node ``k`` at (x, y) into the spatial hash (per-cell linked lists)."""
    h, w = head.shape
    j = min(max(int((x - ox) / cell), 0), w - 1)
    i = min(max(int((y - oy) / cell), 0), h - 1)
    nxt[k] = head[i, j]
    head[i, j] = k


@njit(cache=True)
def bucket_most_similar(
    head: npt.NDArray[np.int64],
    nxt: npt.NDArray[np.int64],
    poses: FloatArray,
    alive: BoolArray,
    tx: float,
    ty: float,
    tth: float,
    dmax: float,
    ox: float,
    oy: float,
    cell: float,
) -> int:
    """Return the live node most similar to the target, visiting cells ring by ring.

    sim = (dmax / d) · cos Δθ ≤ dmax / d, so once the best similarity found is positive,
    nodes farther than dmax / best cannot beat it and the search stops: sub-linear in the
    number of nodes. Equal to the linear scan of :func:`most_similar` up to ties.
    """
    h, w = head.shape
    cj = min(max(int((tx - ox) / cell), 0), w - 1)
    ci = min(max(int((ty - oy) / cell), 0), h - 1)
    best = -np.inf
    arg = -1
    for r in range(max(h, w) + 1):
        if best > 0 and (r - 1) * cell > dmax / best:
            break
        for i in range(ci - r, ci + r + 1):
            if i < 0 or i >= h:
                continue
            step = 1 if (i == ci - r or i == ci + r) else 2 * r
            j = cj - r
            while j <= cj + r:
                if 0 <= j < w:
                    k = head[i, j]
                    while k >= 0:
                        if alive[k]:
                            d = math.hypot(poses[k, 0] - tx, poses[k, 1] - ty)
                            # sim ≤ dmax / d: a node that cannot reach the best is skipped
                            # before its cosine (the same answer, most nodes in a dense tree)
                            if arg >= 0 and d > 1e-12 and dmax / d < best:
                                k = nxt[k]
                                continue
                            c = math.cos(poses[k, 2] - tth)
                            sim = (np.inf if c > 0 else -np.inf) if d <= 1e-12 else dmax / d * c
                            if sim > best or arg < 0 or (sim == best and k < arg):
                                best = sim
                                arg = k
                        k = nxt[k]
                if step == 0:
                    break
                j += step
    return arg


@njit(cache=True)
def _add_node(
    poses: FloatArray,
    parent: npt.NDArray[np.int64],
    seq: npt.NDArray[np.int64],
    alive: BoolArray,
    size: npt.NDArray[np.int64],
    head: npt.NDArray[np.int64],
    nxt: npt.NDArray[np.int64],
    x: float,
    y: float,
    th: float,
    par: int,
    s: int,
    ox: float,
    oy: float,
    cell: float,
) -> int:
    k = int(size[0])
    poses[k, 0], poses[k, 1], poses[k, 2] = x, y, th
    parent[k] = par
    seq[k] = s
    alive[k] = True
    size[0] = k + 1
    bucket_insert(head, nxt, k, x, y, ox, oy, cell)
    return k


@njit(cache=True)
def _edge_free(
    x: FloatArray,
    s: int,
    object_poses: FloatArray,
    robot_poses: FloatArray,
    fps: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    origin: FloatArray,
    res: float,
) -> bool:
    """Return whether sequence ``s`` is achievable from ``x`` (:func:`achievable`'s test)."""
    ox, oy = origin[0], origin[1]
    return _all_free(
        x, robot_poses[s], fps[2], rob_points, fps[3], dist, ox, oy, res
    ) and _all_free(x, object_poses[s], fps[0], obj_points, fps[1], dist, ox, oy, res)


@njit(cache=True)
def _try(
    x: FloatArray,
    near: int,
    s: int,
    tried: BoolArray,
    known: npt.NDArray[np.int8],
    object_poses: FloatArray,
    robot_poses: FloatArray,
    footprints: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    origin: FloatArray,
    res: float,
) -> bool:
    """Mark sequence ``s`` tried from node ``near``; return whether it is achievable there.

    The answer is cached in ``known`` (0 unknown, 1 yes, −1 no).
    """
    tried[near, s] = True
    if known[near, s] == 0:
        free = _edge_free(
            x, s, object_poses, robot_poses, footprints, obj_points, rob_points, dist, origin, res
        )
        known[near, s] = 1 if free else -1
    return bool(known[near, s] == 1)


@njit(cache=True)
def _first_achievable(
    x: FloatArray,
    near: int,
    untried: npt.NDArray[np.int64],
    sim: FloatArray,
    hit: BoolArray,
    tried: BoolArray,
    known: npt.NDArray[np.int8],
    object_poses: FloatArray,
    robot_poses: FloatArray,
    footprints: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    origin: FloatArray,
    res: float,
) -> int:
    """Return the position in ``untried`` of the extension from node ``near``, or -1.

    The first achievable one of the goal hits (in index order), then of the rest by falling
    similarity (the lowest index on a tie), each found by a scan: usually the first one
    looked at is achievable, so a sort of them all would be wasted.
    """
    n = untried.size
    for u in range(n):
        if hit[u] and _try(
            x,
            near,
            untried[u],
            tried,
            known,
            object_poses,
            robot_poses,
            footprints,
            obj_points,
            rob_points,
            dist,
            origin,
            res,
        ):
            return u
    left = ~hit
    while True:
        t = -1
        for u in range(n):
            if left[u] and (t < 0 or sim[u] > sim[t]):
                t = u
        if t < 0:
            return -1
        left[t] = False
        if _try(
            x,
            near,
            untried[t],
            tried,
            known,
            object_poses,
            robot_poses,
            footprints,
            obj_points,
            rob_points,
            dist,
            origin,
            res,
        ):
            return t


@njit(cache=True)
def grow(
    draws: FloatArray,
    bounds: FloatArray,
    goal: FloatArray,
    params: FloatArray,
    poses: FloatArray,
    parent: npt.NDArray[np.int64],
    seq: npt.NDArray[np.int64],
    alive: BoolArray,
    size: npt.NDArray[np.int64],
    head: npt.NDArray[np.int64],
    nxt: npt.NDArray[np.int64],
    cell: float,
    tried: BoolArray,
    known: npt.NDArray[np.int8],
    means: FloatArray,
    object_poses: FloatArray,
    robot_poses: FloatArray,
    footprints: FloatArray,
    obj_points: FloatArray,
    rob_points: FloatArray,
    dist: FloatArray,
    grid_origin: FloatArray,
    res: float,
) -> tuple[int, int, int]:
    """Run sequence-RRT iterations, one per row of ``draws`` (uniform numbers in [0, 1)⁴).

    Each iteration: sample (the goal with probability goal_bias, else a uniform pose from
    the draw) → nearest live node by similarity → extend by the most similar achievable
    untried sequence (outcomes inside the goal tolerance first) → goal test. Returns
    (status, node, iterations): status 1 = a node reached the goal (node), 2 = the node cap
    reached, 3 = every node retired (nothing achievable is left), 0 = the draws ran out.

    ``params`` = (goal_bias, δ, ω, dmax, node_cap); ``footprints`` = (object radius,
    object threshold, robot radius, robot threshold). The tree arrays and the ``tried`` /
    ``known`` (achievability: 0 unknown, 1 yes, −1 no) caches are updated in place.
    """
    goal_bias, delta, omega, dmax, cap = params[0], params[1], params[2], params[3], int(params[4])
    x0, y0, x1, y1 = bounds[0], bounds[1], bounds[2], bounds[3]
    gx, gy, gth = goal[0], goal[1], goal[2]
    n_seq = means.shape[0]
    all_seq = np.arange(n_seq)
    for it in range(draws.shape[0]):
        if size[0] >= cap:
            return 2, -1, it
        # sample
        if draws[it, 0] < goal_bias:
            tx, ty, tth = gx, gy, gth
        else:
            tx = x0 + draws[it, 1] * (x1 - x0)
            ty = y0 + draws[it, 2] * (y1 - y0)
            tth = -math.pi + draws[it, 3] * 2.0 * math.pi
        # nearest
        near = bucket_most_similar(
            head, nxt, poses, alive, tx, ty, tth, dmax, bounds[0], bounds[1], cell
        )
        if near < 0:
            return 3, -1, it
        # extend: order the untried sequences, goal hits first, then by similarity
        untried = all_seq[~tried[near]]
        if untried.size == 0:
            alive[near] = False
            continue
        x = poses[near]
        finals, sim, hit = outcomes(x, means, untried, tx, ty, tth, dmax, gx, gy, gth, delta, omega)
        # the first achievable one in that order, found lazily (usually the first is):
        # achievability is asked only of the sequences reached (and remembered), and the
        # order is the next best by a scan, not a sort of all of them
        chosen = _first_achievable(
            x,
            near,
            untried,
            sim,
            hit,
            tried,
            known,
            object_poses,
            robot_poses,
            footprints,
            obj_points,
            rob_points,
            dist,
            grid_origin,
            res,
        )
        if chosen < 0:
            alive[near] = False  # nothing left to try from it
            continue
        f = finals[chosen]
        child = _add_node(
            poses,
            parent,
            seq,
            alive,
            size,
            head,
            nxt,
            f[0],
            f[1],
            f[2],
            near,
            untried[chosen],
            x0,
            y0,
            cell,
        )
        dg = (f[2] - gth + math.pi) % (2.0 * math.pi) - math.pi
        if math.hypot(f[0] - gx, f[1] - gy) <= delta and abs(dg) <= omega:
            return 1, child, it + 1
    return 0, -1, draws.shape[0]


# compiled when the module is imported (an explicit signature), not at its first call, so
# that a fresh checkout's first plan does not count the compilation as planning time
@njit("int64[:, :](boolean[:, :], int64, int64, int64, int64, int64)", cache=True)
def grid_astar(
    free: BoolArray, si: int, sj: int, gi: int, gj: int, max_expansions: int
) -> npt.NDArray[np.int64]:
    """Return the cells (K, 2) of a shortest 8-connected path on ``free`` (A*, octile).

    Written here because the robot's repositioning needs a search over the raster in about a
    millisecond, deterministic (ties broken by insertion order), with a count budget; scipy's
    csgraph needs the graph built first (tens of ms on a 15 m map). Empty when the goal is
    not reached within ``max_expansions`` expanded cells.
    """
    h, w = free.shape
    inf = np.inf
    g = np.full((h, w), inf)
    parent = np.full((h, w), -1, dtype=np.int64)
    closed = np.zeros((h, w), dtype=np.bool_)
    di = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
    dj = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    cost = np.array(
        [math.sqrt(2.0), 1.0, math.sqrt(2.0), 1.0, 1.0, math.sqrt(2.0), 1.0, math.sqrt(2.0)]
    )
    g[si, sj] = 0.0
    heap = [(0.0, 0, si * w + sj)]
    count = 1
    expanded = 0
    while heap:
        _, _, node = heapq.heappop(heap)
        i, j = node // w, node % w
        if closed[i, j]:
            continue
        closed[i, j] = True
        if i == gi and j == gj:
            break
        expanded += 1
        if expanded > max_expansions:
            return np.zeros((0, 2), dtype=np.int64)
        for k in range(8):
            ni, nj = i + di[k], j + dj[k]
            if ni < 0 or nj < 0 or ni >= h or nj >= w or not free[ni, nj] or closed[ni, nj]:
                continue
            if di[k] != 0 and dj[k] != 0 and not (free[i, nj] and free[ni, j]):
                continue  # no corner cutting between two blocked cells
            ng = g[i, j] + cost[k]
            if ng < g[ni, nj]:
                g[ni, nj] = ng
                parent[ni, nj] = node
                a, b = abs(ni - gi), abs(nj - gj)
                hh = max(a, b) + (math.sqrt(2.0) - 1.0) * min(a, b)
                heapq.heappush(heap, (ng + hh, count, ni * w + nj))
                count += 1
    if not closed[gi, gj]:
        return np.zeros((0, 2), dtype=np.int64)
    n = 1
    node = gi * w + gj
    while node != si * w + sj:
        node = parent[node // w, node % w]
        n += 1
    out = np.zeros((n, 2), dtype=np.int64)
    node = gi * w + gj
    for k in range(n - 1, -1, -1):
        out[k, 0], out[k, 1] = node // w, node % w
        if k:
            node = parent[node // w, node % w]
    return out


@njit(cache=True)
def _clear_of_polygon(
    x: float, y: float, th: float, points: FloatArray, cover: float, poly: FloatArray
) -> bool:
    """Return whether every sample point at (x, y, θ) is farther than ``cover`` from ``poly``.

    The sample points cover the footprint within ``cover``, so then the footprint and the
    polygon (M, 2; a closed ring without its repeated vertex) do not touch.
    """
    c, s = math.cos(th), math.sin(th)
    m = poly.shape[0]
    for n in range(points.shape[0]):
        px = x + c * points[n, 0] - s * points[n, 1]
        py = y + s * points[n, 0] + c * points[n, 1]
        inside = False
        for e in range(m):
            ax, ay = poly[e, 0], poly[e, 1]
            bx, by = poly[(e + 1) % m, 0], poly[(e + 1) % m, 1]
            if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                inside = not inside
            ex, ey = bx - ax, by - ay
            L = ex * ex + ey * ey
            t = 0.0 if L == 0.0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / L))
            if math.hypot(px - ax - t * ex, py - ay - t * ey) <= cover:
                return False
        if inside:
            return False
    return True


# the robot lattice's moves: (row, column, heading bin) steps and costs (a turn's: its own)
_LATTICE_MOVES = np.array(
    [
        [-1, -1, -1, 0, 0, 1, 1, 1, 0, 0],
        [-1, 0, 1, -1, 1, -1, 0, 1, 0, 0],
        [0, 0, 0, 0, 0, 0, 0, 0, -1, 1],
        [math.sqrt(2.0), 1.0, math.sqrt(2.0), 1.0, 1.0, math.sqrt(2.0), 1.0, math.sqrt(2.0), 0, 0],
    ]
)


@njit(cache=True)
def se2_astar(
    dist: FloatArray,
    grid: FloatArray,
    robot: FloatArray,
    points: FloatArray,
    poly: FloatArray,
    lattice: npt.NDArray[np.int64],
    start: npt.NDArray[np.int64],
    goal: npt.NDArray[np.int64],
    max_expansions: int,
) -> npt.NDArray[np.int64]:
    """Return the states (K, 3) (heading bin, row, column) of a shortest lattice path, or none.

    The robot's (x, y, θ) lattice: cells of ``lattice`` = (rows, columns, headings) over
    the map, 8 moves at one heading and a turn by one heading bin; a state is free when
    the footprint's samples clear the map (``_pose_free``) and the object at rest ``poly``
    (``_clear_of_polygon``), asked only for the states the search reaches. The moves
    between states are not checked here (the caller checks the path it makes of them).
    ``grid`` = (map origin x, y, map resolution, lattice cell, turn cost in cells);
    ``robot`` = (radius, map threshold, cover, reach to the object: the robot's radius plus
    the object's, beyond which the object is not asked). Written here because no library
    searches a lazily checked SE(2) lattice deterministically within a count budget (OMPL's
    planners sample).
    """
    rows, cols, bins = lattice[0], lattice[1], lattice[2]
    centre = np.array([poly[:, 0].mean(), poly[:, 1].mean()])  # where the object is asked
    g = np.full(rows * cols * bins, np.inf)
    parent = np.full(rows * cols * bins, -1, dtype=np.int64)
    state = np.zeros(rows * cols * bins, dtype=np.int8)  # 0 unknown, 1 free, 2 blocked, 3 closed
    di, dj, dk, cost = _LATTICE_MOVES[0], _LATTICE_MOVES[1], _LATTICE_MOVES[2], _LATTICE_MOVES[3]
    cost = cost.copy()
    cost[8:] = grid[4]
    r2 = math.sqrt(2.0)
    s0 = (start[0] * rows + start[1]) * cols + start[2]
    sg = (goal[0] * rows + goal[1]) * cols + goal[2]
    g[s0] = 0.0
    state[s0] = 1
    state[sg] = 1  # both ends are valid poses (the caller joins them)
    heap = [(0.0, 0, s0)]
    count = 1
    expanded = 0
    while heap:
        _, _, node = heapq.heappop(heap)
        if state[node] == 3:
            continue
        state[node] = 3
        if node == sg:
            break
        expanded += 1
        if expanded > max_expansions:
            break
        k, rem = node // (rows * cols), node % (rows * cols)
        i, j = rem // cols, rem % cols
        for m in range(10):
            ni, nj, nk = i + int(di[m]), j + int(dj[m]), (k + int(dk[m])) % bins
            if ni < 0 or nj < 0 or ni >= rows or nj >= cols:
                continue
            nn = (nk * rows + ni) * cols + nj
            if state[nn] == 0:
                state[nn] = _lattice_state(
                    ni, nj, nk, bins, grid, robot, points, dist, poly, centre
                )
            if state[nn] != 1:
                continue
            ng = g[node] + cost[m]
            if ng < g[nn]:
                g[nn] = ng
                parent[nn] = node
                a, b = abs(ni - goal[1]), abs(nj - goal[2])
                hh = max(a, b) + (r2 - 1.0) * min(a, b)
                heapq.heappush(heap, (ng + hh, count, nn))
                count += 1
    if state[sg] != 3:
        return np.zeros((0, 3), dtype=np.int64)
    return _lattice_chain(parent, s0, sg, rows, cols)


@njit(cache=True)
def _lattice_state(
    i: int,
    j: int,
    k: int,
    bins: int,
    grid: FloatArray,
    robot: FloatArray,
    points: FloatArray,
    dist: FloatArray,
    poly: FloatArray,
    centre: FloatArray,
) -> int:
    """Return 1 if the robot at lattice state (k, i, j) is clear of map and object, else 2."""
    ox, oy, res, cell = grid[0], grid[1], grid[2], grid[3]
    x, y, th = ox + (j + 0.5) * cell, oy + (i + 0.5) * cell, k * 2.0 * math.pi / bins
    if not _pose_free(x, y, th, robot[0], points, dist, ox, oy, res, robot[1]):
        return 2
    if math.hypot(x - centre[0], y - centre[1]) > robot[3]:
        return 1
    return 1 if _clear_of_polygon(x, y, th, points, robot[2], poly) else 2


@njit(cache=True)
def _lattice_chain(
    parent: npt.NDArray[np.int64], s0: int, sg: int, rows: int, cols: int
) -> npt.NDArray[np.int64]:
    """Return the states (heading bin, row, column) from ``s0`` to ``sg`` along ``parent``."""
    n = 1
    node = sg
    while node != s0:
        node = parent[node]
        n += 1
    out = np.zeros((n, 3), dtype=np.int64)
    node = sg
    for q in range(n - 1, -1, -1):
        out[q, 0] = node // (rows * cols)
        out[q, 1] = (node % (rows * cols)) // cols
        out[q, 2] = node % cols
        if q:
            node = parent[node]
    return out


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
