"""Compiled collision checks (numba): footprints on the distance field, sigma-point achievability.

The planner's per-iteration work is small arrays, where numpy's per-call overhead
dominates; these loops also stop at the first colliding point of a pose, which numpy
cannot. They compute exactly what :class:`pushlog.planning.collision.Checker` computes
(the tests compare them).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
from numba import njit

from pushlog.planning.jit import BoolArray, FloatArray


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
def farthest_from(dense: FloatArray, points: FloatArray) -> float:
    """Return the largest distance from a point of ``dense`` to its nearest of ``points``.

    The directed Hausdorff distance, exactly: a dense point stops being compared as soon as
    one sample lies closer than the largest distance found so far (it cannot be the
    farthest), so most points cost a few comparisons instead of all of them.
    """
    worst = 0.0
    m = points.shape[0]
    for i in range(dense.shape[0]):
        x, y = dense[i, 0], dense[i, 1]
        nearest = np.inf
        for j in range(m):
            d2 = (x - points[j, 0]) ** 2 + (y - points[j, 1]) ** 2
            if d2 < nearest:
                nearest = d2
                if nearest <= worst:
                    break
        worst = max(worst, nearest)
    return math.sqrt(worst)
