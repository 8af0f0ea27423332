"""Compiled loops of the sequence-RRT (numba): outcomes, similarity, the node index, growth.

They compute exactly what :func:`pushlog.planning.rrt.similarity` and the numpy paths of
:mod:`pushlog.planning.rrt` compute (the tests compare them).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from pushlog.planning.collision_kernels import _compose, _edge_free
from pushlog.planning.jit import BoolArray, FloatArray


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
