"""Compiled searches of robot repositioning (numba): the raster A* and the SE(2) lattice A*."""

from __future__ import annotations

import heapq
import math

import numpy as np
import numpy.typing as npt
from numba import njit

from pushlog.planning.collision_kernels import _pose_free
from pushlog.planning.jit import BoolArray, FloatArray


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
