"""The achievability-unaware baseline the paper argues against.

Plan a geometric path for the object's footprint alone (OMPL RRTConnect in SE(2), with
simplification, around the map's obstacles), then track it: from the current pose X,
repeatedly take the sequence whose expected outcome X ⊕ μ is most similar to the next
waypoint (the same similarity as the sequence-RRT), with no check that the robot can get
to the push or that the push is collision-free. It runs through the same executor and
monitoring as pushlog's planner, so that the difference measures what achievability buys.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.kernels import outcomes
from pushlog.planning.params import PlanParams
from pushlog.planning.robot import ROBOT_MAX_CHECKS, SE2Query, se2_path, seed_ompl
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Plan, PlanStep, Status

FloatArray = npt.NDArray[np.float64]


def object_path(
    world: World,
    footprint: Footprint,
    start: FloatArray,
    goal: FloatArray,
    max_checks: int = 2 * ROBOT_MAX_CHECKS,
) -> FloatArray | None:
    """Return a collision-free SE(2) path (N, 3) for the object's footprint, or None.

    OMPL stops after ``max_checks`` validity checks (about the former 2 s on an idle machine).
    """
    checker = Checker(world.grid)

    def valid(x: float, y: float, th: float) -> bool:
        return bool(checker.free(footprint, np.array([x, y, th])))

    return se2_path(world.bounds, valid, start, goal, SE2Query(max_checks), spacing=0.5)


def _error(poses: FloatArray, goal: FloatArray) -> FloatArray:
    out: FloatArray = np.hypot(poses[..., 0] - goal[0], poses[..., 1] - goal[1]) + 0.5 * np.abs(
        se2.wrap(poses[..., 2] - goal[2])
    )
    return out


def _toward_goal(finals: FloatArray, means: FloatArray, goal: FloatArray) -> int:
    """Pick the push after which the goal is closest, now or after one or two more pushes."""
    one = _error(finals, goal)
    after = se2.compose(finals[:, None, :], means[None, :, :])  # (S, S, 3)
    two = _error(after, goal).min(axis=1)
    three = _error(se2.compose(after[:, :, None, :], means[None, None, :, :]), goal).min(
        axis=(1, 2)
    )
    return int(np.argmin(np.minimum(np.minimum(one, two), three)))


def _next_waypoint(path: FloatArray, x: FloatArray, k: int) -> int:
    """Return the index of the waypoint to track: past the nearest, past any within 0.5 m."""
    nearest = int(np.argmin(np.hypot(path[:, 0] - x[0], path[:, 1] - x[1])))
    k = max(k, min(nearest + 1, len(path) - 1))
    while k < len(path) - 1 and math.hypot(*(x[:2] - path[k][:2])) < 0.5:
        k += 1
    return k


def baseline_plan(
    world: World,
    lib: Library,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    params: PlanParams,
    seed: int = 0,
    *,
    max_steps: int = 200,
    **_: Any,  # noqa: ANN401 - the sequence-RRT's keywords, ignored
) -> Plan:
    """Plan by tracking a geometric object path with the best-matching sequences."""
    t0 = time.perf_counter()
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    seed_ompl(seed)
    fp = Footprint.of(lib.object_footprint)
    kept = lib.kept
    means = np.array([q.stats.mean for q in kept])
    idx = np.arange(len(kept), dtype=np.int64)
    path = object_path(world, fp, s, g)
    meta: dict[str, Any] = {"planner": "baseline"}

    def result(status: Status, steps: list[PlanStep], iterations: int, why: str = "") -> Plan:
        t = time.perf_counter() - t0
        return Plan(status, tuple(steps), s, g, len(steps), iterations, t, seed, meta, why)

    if path is None:
        return result(Status.NO_PLAN, [], 0, "no geometric path for the object")
    steps: list[PlanStep] = []
    x = s.copy()
    k = 1
    dmax = world.dmax
    for i in range(max_steps):
        d_goal = math.hypot(*(x[:2] - g[:2]))
        if d_goal <= params.delta and abs(float(se2.wrap(x[2] - g[2]))) <= params.omega:
            return result(Status.EXACT, steps, i)
        k = _next_waypoint(path, x, k)
        w = path[k]
        finals, sim, hit = outcomes(
            x, means, idx, w[0], w[1], w[2], dmax, g[0], g[1], g[2], params.delta, params.omega
        )
        if hit.any():
            best = int(np.flatnonzero(hit)[0])
        elif k < len(path) - 1:
            best = int(np.argmax(sim))  # track the next waypoint
        else:
            best = _toward_goal(finals, means, g)  # the last waypoint: two pushes of lookahead
        q = kept[best]
        r1 = se2.compose(x, q.sequence.robot_in_object[0])
        cov = se2.rotate_covariance(q.stats.covariance, x[2])
        steps.append(
            PlanStep(i, q.sequence_id, x.copy(), finals[best].copy(), cov, r1, np.array([r1]))
        )
        x = finals[best].copy()
    return result(Status.NO_PLAN, steps, max_steps, f"path not tracked within {max_steps} pushes")
