"""OMPL's control planners on pushlog's sequences: the comparison of ``bench_plan.py --vs-ompl``.

The same problem as pushlog's sequence-RRT, posed to OMPL's control planning through its
Python bindings: the state is the object's rest pose (SE(2)), a control is one sequence (a
one-dimensional control rounded down to the sequence's index, duration 1), the propagator
composes X ⊕ μ, and an edge that pushlog's achievability test rejects (robot and object
keyframes, the outcome's sigma points; the same compiled kernel) propagates to a state outside
the bounds, which the validity checker rejects. The goal is pushlog's: within δ and ω.

Caveat for the numbers: OMPL calls back into Python for every propagation and validity check
(about 15–20 µs each), so its times carry an overhead a native build would not have; the
propagation count is the machine-independent measure.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from ompl import base as ob
from ompl import control as oc
from ompl import util as ou

from pushlog.planning.collision import Footprint
from pushlog.planning.collision_kernels import achievable
from pushlog.planning.index import SequenceIndex
from pushlog.planning.params import PlanParams
from pushlog.planning.robot import se2_space
from pushlog.planning.rrt import thresholds
from pushlog.planning.world import World

ou.setLogLevel(ou.LOG_NONE)


@dataclass(frozen=True, slots=True)
class OmplResult:
    """One OMPL query: solved exactly, pushes, propagations, time of solve()."""

    solved: bool
    pushes: int
    propagations: int
    time_s: float


class _Goal(ob.GoalRegion):  # type: ignore[misc]
    """Within δ of the goal position and ω of its heading (distance 0 inside)."""

    def __init__(self, si: Any, goal: np.ndarray, delta: float, omega: float) -> None:  # noqa: ANN401
        super().__init__(si)
        self.goal, self.delta, self.omega = goal, delta, omega
        self.setThreshold(1e-9)

    def distanceGoal(self, st: Any) -> float:  # noqa: ANN401, N802 - OMPL's name
        d = math.hypot(st.getX() - self.goal[0], st.getY() - self.goal[1]) - self.delta
        a = abs((st.getYaw() - self.goal[2] + math.pi) % (2 * math.pi) - math.pi) - self.omega
        return float(max(d, 0.0) + max(a, 0.0))


def _spaces(world: World, n_seq: int) -> tuple[Any, Any]:
    """Return the SE(2) state space on the map's bounds and the control space [0, S)."""
    space = se2_space(ob, world.bounds)
    cs = oc.RealVectorControlSpace(space, 1)
    cb = ob.RealVectorBounds(1)
    cb.setLow(0.0)
    cb.setHigh(float(n_seq))
    cs.setBounds(cb)
    return space, cs


def solve(
    world: World,
    object_fp: Footprint,
    robot_fp: Footprint,
    index: SequenceIndex,
    start: np.ndarray,
    goal: np.ndarray,
    params: PlanParams,
    planner: str = "RRT",
    max_propagations: int = 100_000,
    seed: int = 0,
    time_limit_s: float = 60.0,
) -> OmplResult:
    """Solve one query with ``oc.RRT`` (goal bias ``params.goal_bias``) or ``oc.SST``."""
    ou.RNG.setSeed(seed + 1)
    g = world.grid
    fps = thresholds(g.resolution, object_fp, robot_fp, params.clearance)
    x0, y0 = world.bounds[0], world.bounds[1]
    n_seq = len(index)
    space, cs = _spaces(world, n_seq)
    ss = oc.SimpleSetup(cs)
    count = [0]
    x = np.zeros(3)
    one = np.zeros(1, dtype=np.int64)

    def propagate(st: Any, control: Any, duration: float, result: Any) -> None:  # noqa: ANN401
        del duration
        count[0] += 1
        s = min(int(control[0]), n_seq - 1)
        x[0], x[1], x[2] = st.getX(), st.getY(), st.getYaw()
        one[0] = s
        ok = achievable(
            x,
            one,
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
        )[0]
        if not ok:
            result.setX(x0 - 1.0)  # outside the bounds: the validity checker rejects it
            result.setY(y0 - 1.0)
            result.setYaw(0.0)
            return
        m = index.mean[s]
        c, sn = math.cos(x[2]), math.sin(x[2])
        result.setX(x[0] + c * m[0] - sn * m[1])
        result.setY(x[1] + sn * m[0] + c * m[1])
        result.setYaw((x[2] + m[2] + math.pi) % (2 * math.pi) - math.pi)

    si = ss.getSpaceInformation()
    ss.setStatePropagator(propagate)
    ss.setStateValidityChecker(si.satisfiesBounds)
    si.setPropagationStepSize(1.0)
    si.setMinMaxControlDuration(1, 1)
    s = space.allocState()
    s.setX(float(start[0]))
    s.setY(float(start[1]))
    s.setYaw(float(start[2]))
    ss.setStartState(s)
    ss.setGoal(_Goal(si, goal, params.delta, params.omega))
    p = oc.RRT(si) if planner == "RRT" else oc.SST(si)
    p.setGoalBias(params.goal_bias)
    ss.setPlanner(p)
    deadline = time.perf_counter() + time_limit_s
    t0 = time.perf_counter()
    solved = ss.solve(
        ob.PlannerTerminationCondition(
            lambda: count[0] >= max_propagations or time.perf_counter() > deadline
        )
    )
    took = time.perf_counter() - t0
    exact = bool(solved) and str(solved) == "Exact solution"
    pushes = int(ss.getSolutionPath().getControlCount()) if exact else 0
    return OmplResult(exact, pushes, count[0], took)
