"""Plan: the sequence-RRT, then robot repositioning for every step, checked at plan time.

If the robot cannot reach a step's start pose, that step's node (and its subtree) is
retired and the search continues, so that every step of a returned plan is achievable for
the robot as well as for the object.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.planning import kernels, lattice
from pushlog.planning.chain import fragile_step
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.index import SequenceIndex, cached_index, object_checks
from pushlog.planning.params import PlanParams
from pushlog.planning.robot import RobotPlanner, seed_ompl
from pushlog.planning.rrt import SequenceRRT, achievable_from
from pushlog.planning.world import Grid, World
from pushlog.types.library import Library
from pushlog.types.plan import Plan, PlanStep, Status

FloatArray = npt.NDArray[np.float64]
HEMMED_IN = "the start is hemmed in"  # the end of a NO_PLAN message: no node can extend


_WARM = [False]  # the compiled kernels are loaded in this process


def warm_up() -> None:
    """Load (or, once after installation, compile) the planner's kernels, off the clock.

    numba compiles a kernel at its first call; without this, the first plan of a fresh
    install reports seconds of planning that are compilation. A one-sequence problem in a
    2 m room runs every kernel the planner calls, with the argument types of real calls;
    once the cache is on disk this takes a few milliseconds.
    """
    if _WARM[0] or kernels.BACKEND == "aot":  # compiled ahead of time: nothing to load
        return
    occupied = np.zeros((40, 40), dtype=bool)
    world = World(2.0, 2.0, Grid.from_occupied((0.0, 0.0), 0.05, occupied), (), "warm-up")
    square = np.array([[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]])
    object_fp, robot_fp = Footprint.of(square), Footprint.of(square * 0.5)
    poses = np.array([[[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]])
    mean = np.array([[0.05, 0.0, 0.0]])
    cov = np.eye(3)[None] * 1e-4
    sigma = np.repeat(mean[:, None, :], 7, axis=1)
    index = SequenceIndex(
        np.zeros(1, dtype=np.int64),
        mean,
        cov,
        poses,
        poses - np.array([0.2, 0.0, 0.0]),
        sigma,
        (),
        object_checks(poses, sigma),
    )
    start, goal = np.array([0.6, 1.0, 0.0]), np.array([0.7, 1.0, 0.0])
    params = PlanParams(node_cap=8, improve=4, risk_weight=1.0)
    SequenceRRT(world, object_fp, robot_fp, index, params, np.random.default_rng(0)).solve(
        start, goal
    )
    lattice.search(world, object_fp, robot_fp, index, start, goal, params, max_expansions=2)
    lattice.plan_cost(world, object_fp, np.stack([start, goal]), params)
    achievable_from(world, object_fp, robot_fp, index, start)
    Checker(world.grid).free(object_fp, start)
    _WARM[0] = True


def plan(
    world: World,
    lib: Library,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    params: PlanParams,
    seed: int = 0,
    *,
    robot_start: npt.ArrayLike | None = None,
    batches: int | None = None,
    reposition: bool = True,
    check_start: bool = True,
) -> Plan:
    """Plan pushes that take the object from ``start`` to ``goal`` (map poses x, y, θ)."""
    warm_up()
    t0 = time.perf_counter()
    s = np.asarray(start, dtype=np.float64).copy()
    g = np.asarray(goal, dtype=np.float64).copy()
    s[2], g[2] = se2.wrap(s[2]), se2.wrap(g[2])
    object_fp = Footprint.of(lib.object_footprint)
    robot_fp = Footprint.of(lib.robot_footprint)
    index = cached_index(lib, params.zeta, batches, params.extra_std)
    rng = np.random.default_rng(seed)
    rrt = SequenceRRT(world, object_fp, robot_fp, index, params, rng)
    meta = {"plan": asdict(params), "library_sequences": len(index), "batches": batches}

    def done(status: Status, steps: tuple[PlanStep, ...] = (), message: str = "") -> Plan:
        n = rrt.tree.size
        return Plan(
            status,
            steps,
            s,
            g,
            n,
            rrt.iterations,
            time.perf_counter() - t0,
            seed,
            meta,
            message,
            rrt.tree.poses[:n].copy(),
            rrt.tree.parent[:n].copy(),
            status is Status.NO_PLAN and rrt.exhausted,
        )

    invalid = _invalid_pose(world, rrt, s, g, check_start=check_start)
    if invalid is not None:
        return done(*invalid)
    if se2.within(s, g, params.delta, params.omega):
        return done(Status.EXACT)  # the start is inside the goal region: no push to make
    deadline = None if params.time_limit_s is None else t0 + params.time_limit_s
    # the raster and the lattice only, no OMPL: on eight 15 m maps (120 plans) the same plans
    # but one (a push longer), and no query left to spend OMPL's whole budget on (1–1.5 s
    # each, seconds at the tail of a doorway map's plans)
    robots = RobotPlanner(world, robot_fp, lib.object_footprint, ompl=False) if reposition else None
    if robots is not None:
        seed_ompl(seed)
    query = _Query(world, object_fp, robot_fp, index, s, g, params, robots, robot_start)
    return done(*_chain_robust(query, _search(rrt, query, deadline, meta), meta))


def _chain_robust(
    q: _Query, found: tuple[Status, tuple[PlanStep, ...], str], meta: dict[str, Any]
) -> tuple[Status, tuple[PlanStep, ...], str]:
    """Record in ``meta`` whether each step after the first passes the chain test.

    Returns ``found`` as it is.

    It may not: the search takes plans as they come after ``chain_rejections``, and keeps
    the first plan it rejected when it finds no other.
    """
    steps = found[1]
    if steps and q.params.chain_zeta > 0:
        at = {int(i): k for k, i in enumerate(q.index.ids)}
        poses = np.array([st.start for st in steps] + [steps[-1].expected])
        seqs = [at[st.sequence_id] for st in steps]
        weak = fragile_step(q.world, q.object_fp, q.robot_fp, q.index, poses, seqs, q.params)
        meta["chain_robust"] = weak is None
    return found


@dataclass(frozen=True, slots=True)
class _Query:
    """What one planning call searches with: the map, the footprints, the index, the poses."""

    world: World
    object_fp: Footprint
    robot_fp: Footprint
    index: SequenceIndex
    start: FloatArray
    goal: FloatArray
    params: PlanParams
    robots: RobotPlanner | None
    robot_start: npt.ArrayLike | None


def _search(
    rrt: SequenceRRT, q: _Query, deadline: float | None, meta: dict[str, Any]
) -> tuple[Status, tuple[PlanStep, ...], str]:
    """Grow the tree to a solution whose pushes the robot reaches; return (status, steps, why).

    A tree that stalls at ``handover_nodes`` hands over to the lattice once; the first
    solution is improved once (``--improve``); a solution with an unreachable push loses
    the subtree from that push and the tree grows on.
    """
    params = q.params
    tried_improve = params.improve <= 0
    handed = not 0 < params.handover_nodes < params.node_cap
    fragile = _Fragile(q, meta)
    while True:
        status, node = rrt.solve(
            q.start, q.goal, deadline, None if handed else params.handover_nodes
        )
        if status is Status.NO_PLAN and not handed:
            # the tree has grown to handover_nodes (or cannot grow) without a solution: the
            # lattice search, complete at its resolution, gets its budget; if it finds
            # nothing the tree grows on to the node cap
            handed = True
            found, meta["handover"] = _handover(q, rrt.tree.size)
            if found is not None:
                return Status.EXACT, tuple(found), ""
            if not rrt.exhausted:
                continue
            status = Status.NO_PLAN
        candidate = fragile.candidate(rrt, status, node)
        if candidate is None:
            if q.robots is not None and q.robots.timeouts:
                status = Status.TIMEOUT
            return status, (), _failure(status, rrt, params, q.robots)
        chain, poses, seqs = candidate
        weak = fragile_step(q.world, q.object_fp, q.robot_fp, q.index, poses, seqs, params)
        if fragile.rejects(rrt, chain, poses, seqs, weak):
            continue
        if not tried_improve:  # the anytime mode, once, from the first solution
            tried_improve = True
            # a robust first solution is kept over a shorter plan that is not
            record, shorter = _improve(q, poses, keep_fragile=weak is not None)
            meta["improve"] = record
            if shorter is not None:
                return Status.EXACT, tuple(shorter), ""
        steps, failed = _steps(q.index, poses, seqs, q.robots, q.robot_start)
        if failed is None:
            return Status.EXACT, tuple(steps), ""
        if chain is None:  # the fallback's push start is out of the robot's reach too
            return Status.NO_PLAN, (), _failure(Status.NO_PLAN, rrt, params, q.robots)
        rrt.tree.kill_subtree(chain[failed + 1])


@dataclass
class _Fragile:
    """The chain test in one tree search (:func:`pushlog.planning.chain.fragile_step`)."""

    q: _Query
    meta: dict[str, Any]
    # the first solution rejected as not robust: the plan after all if no robust one is found
    fallback: tuple[FloatArray, list[int]] | None = None

    def __post_init__(self) -> None:
        self.meta["chain_rejected"] = 0

    def candidate(
        self, rrt: SequenceRRT, status: Status, node: int
    ) -> tuple[list[int] | None, FloatArray, list[int]] | None:
        """Return the solution (its tree nodes, poses, sequences), the fallback, or None.

        The fallback (no tree nodes: its subtree is gone) when the tree found no other.
        """
        if status is Status.EXACT:
            chain = rrt.tree.chain(node)
            return chain, rrt.tree.poses[chain], [int(rrt.tree.seq[c]) for c in chain[1:]]
        if self.fallback is not None and status is Status.NO_PLAN:
            (poses, seqs), self.fallback = self.fallback, None
            self.meta["chain_fallback"] = True
            return None, poses, seqs
        return None

    def rejects(
        self,
        rrt: SequenceRRT,
        chain: list[int] | None,
        poses: FloatArray,
        seqs: list[int],
        weak: int | None,
    ) -> bool:
        """Return whether a solution is rejected for its step ``weak`` (its subtree retired).

        A step achievable only from its mean: that push from that node is lost and the
        tree grows on; after ``chain_rejections``, a plan is taken as it comes.
        """
        left = self.meta["chain_rejected"] < self.q.params.chain_rejections
        if weak is None or chain is None or not left:
            return False
        self.meta["chain_rejected"] += 1
        self.fallback = self.fallback or (poses.copy(), seqs)
        rrt.tree.kill_subtree(chain[weak + 1])
        return True


def _invalid_pose(
    world: World, rrt: SequenceRRT, start: FloatArray, goal: FloatArray, *, check_start: bool
) -> tuple[Status, tuple[PlanStep, ...], str] | None:
    """Return why the start or the goal cannot be planned from or to, or None."""
    x0, y0, x1, y1 = world.bounds
    checks = [("goal", goal, Status.INVALID_GOAL)]
    if check_start:  # a replan starts where the object is, even inside the safety margin
        checks.insert(0, ("start", start, Status.INVALID_START))
    for name, pose, status in checks:
        if not (x0 <= pose[0] <= x1 and y0 <= pose[1] <= y1):
            where = f"is outside the map [{x0}, {x1}] × [{y0}, {y1}]"
            return status, (), f"{name} {pose.tolist()} {where}"
        if not bool(rrt.object_free(pose)):
            why = (
                f"the object at the {name} {pose.tolist()} collides with an obstacle "
                "(or is within the 6 cm safety margin); pick a free pose"
            )
            return status, (), why
    return None


def _improve(
    q: _Query, first_poses: FloatArray, *, keep_fragile: bool
) -> tuple[dict[str, Any], list[PlanStep] | None]:
    """Return the anytime mode's record and a plan cheaper than the first, if found.

    ``first_poses``: the first solution's rest poses; the cost is its push count (plus the
    pushes' risk with ``params.risk_weight``).

    The lattice search (:func:`pushlog.planning.lattice.improve`) runs within
    ``params.improve`` expanded nodes; a plan whose approach the robot cannot drive forbids
    that step's edge and the search goes on with what is left of the budget (at most 4
    times). None: keep the first solution.
    """
    budget = q.params.improve
    first = len(first_poses) - 1
    first_cost = lattice.plan_cost(q.world, q.object_fp, first_poses, q.params)
    best, cost, used, rejected, chain = _lattice_plan(
        q, bound=first_cost, budget=budget, keep_fragile=keep_fragile
    )
    record = {
        "first_pushes": first,
        "pushes": first if best is None else len(best),
        "first_cost": round(first_cost, 6),
        "cost": round(first_cost if best is None else cost, 6),
        "expanded": used,
        "budget": budget,
        "rejected_by_robot": rejected,
        **chain,
    }
    return record, best


def _handover(q: _Query, nodes: int) -> tuple[list[PlanStep] | None, dict[str, Any]]:
    """Return the lattice search's plan when the tree stalled at ``nodes``, and its record."""
    budget = q.params.handover_expansions
    found, cost, used, rejected, chain = _lattice_plan(
        q, bound=math.inf, budget=budget, keep_fragile=True
    )
    return found, {
        "nodes": nodes,
        "pushes": None if found is None else len(found),
        "cost": None if found is None else round(cost, 6),
        "expanded": used,
        "budget": budget,
        "rejected_by_robot": rejected,
        **chain,
    }


def _lattice_plan(
    q: _Query, *, bound: float, budget: int, keep_fragile: bool
) -> tuple[list[PlanStep] | None, float, int, int, dict[str, Any]]:
    """Return the cheapest plan below ``bound`` the lattice search finds within ``budget``.

    Returns (steps or None, their cost, expansions used, plans the robot could not drive,
    the chain test's record: plans it rejected, whether the plan is one of them).
    A plan whose approach the robot cannot drive forbids that step's edge and the search
    goes on with what is left of the budget (at most 4 times); so does a plan with a step
    that is not robust (:func:`pushlog.planning.chain.fragile_step`, at most
    ``params.chain_rejections`` times, then plans are taken as they come); with
    ``keep_fragile``, the first plan so rejected is the answer if no other is found.
    """
    forbidden: list[int] = []
    used = unreachable = fragile = 0
    # the first plan rejected only as not robust: the answer if no robust one is found
    fallback: tuple[list[PlanStep], float] | None = None

    def record(kept_fragile: bool) -> dict[str, Any]:
        return {"rejected_as_fragile": fragile, "fragile_kept": kept_fragile}

    while used < budget and unreachable < 4:
        found, spent = lattice.improve(
            q.world, q.object_fp, q.robot_fp, q.index, q.start, q.goal, q.params, bound,
            budget - used, forbidden,
        )  # fmt: skip
        used += spent
        if found is None or found.pushes == 0:
            break  # nothing cheaper, or the start is inside the goal
        seqs = found.sequences.tolist()
        weak = None
        if fragile < q.params.chain_rejections:
            weak = fragile_step(
                q.world, q.object_fp, q.robot_fp, q.index, found.poses, seqs, q.params
            )
            fragile += weak is not None
        steps, failed = (
            _steps(q.index, found.poses, seqs, q.robots, q.robot_start)
            if weak is None or fallback is None
            else ([], None)
        )
        if failed is None and weak is None:
            return steps, found.cost, used, unreachable, record(False)
        if failed is None:  # driven by the robot, but not robust: the fallback
            fallback = fallback or (steps, found.cost)
            failed = weak
        else:
            unreachable += 1
        assert failed is not None
        forbidden.append(_edge(q, found, failed))
    if fallback is not None and keep_fragile:
        return fallback[0], fallback[1], used, unreachable, record(True)
    return None, math.inf, used, unreachable, record(False)


def _edge(q: _Query, found: lattice.LatticeResult, k: int) -> int:
    """Return the lattice's key of step ``k`` of ``found`` (its cell · S + its sequence)."""
    p = q.params
    cell = lattice.cell_of(found.poses[k], q.world, p.lattice_cell, p.lattice_bins)
    return cell * len(q.index) + int(found.sequences[k])


def _failure(
    status: Status, rrt: SequenceRRT, params: PlanParams, robots: RobotPlanner | None
) -> str:
    """Return why planning ended without a plan."""
    if status is Status.TIMEOUT and robots is not None and robots.timeouts:
        return (
            f"robot repositioning hit the {robots.time_limit_s:.0f} s safety net "
            f"{robots.timeouts} time(s)"
        )
    if status is Status.TIMEOUT:
        return f"no plan within --time-limit {params.time_limit_s} s"
    if status is Status.NO_PLAN and rrt.exhausted:
        return (
            "no sequence is achievable from any node of the tree "
            f"({rrt.tree.size} nodes): {HEMMED_IN}"
        )
    if status is Status.NO_PLAN:
        return f"no plan within the node cap of {params.node_cap} nodes"
    return ""


def _steps(
    index: SequenceIndex,
    poses: FloatArray,
    seqs: list[int],
    robots: RobotPlanner | None,
    robot_start: npt.ArrayLike | None,
) -> tuple[list[PlanStep], int | None]:
    """Return the steps of a chain of rest poses and sequences (indices into ``index``).

    With ``robots``, also the first step whose approach the robot cannot drive (else None).
    """
    steps: list[PlanStep] = []
    previous_robot = None if robot_start is None else np.asarray(robot_start, dtype=np.float64)
    for k, si in enumerate(seqs):
        x = poses[k]
        r1 = se2.compose(x, index.robot_keyframes[si, 0])
        if robots is None or previous_robot is None:
            approach = np.array([r1]) if previous_robot is None else np.array([previous_robot, r1])
        else:
            found = robots.path(previous_robot, r1, x)
            if found is None:
                return steps, k
            approach = found
        cov = se2.rotate_covariance(index.cov[si], x[2])
        steps.append(
            PlanStep(k, int(index.ids[si]), x.copy(), poses[k + 1].copy(), cov, r1, approach)
        )
        previous_robot = se2.compose(x, index.robot_keyframes[si, -1])
    return steps, None


def plan_shortest(
    world: World,
    lib: Library,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    params: PlanParams,
    seed: int = 0,
    tries: int = 1,
    **kwargs: Any,  # noqa: ANN401 - passed on to plan()
) -> Plan:
    """Plan ``tries`` times (seeds ``seed`` …) and keep the plan with the fewest pushes.

    The sequence-RRT returns its first solution, whose length varies a lot from seed to
    seed; at tens of milliseconds a plan, a few tries buy much shorter plans. The object-level
    search runs without robot repositioning; the winning seed is then planned in full.
    ``params.time_limit_s`` bounds all of it together (the tries stop when it runs out).
    With ``params.improve``, the anytime mode then shortens the winner's plan.
    """
    if tries <= 1:
        return plan(world, lib, start, goal, params, seed, **kwargs)
    light = {k: v for k, v in kwargs.items() if k != "reposition"}
    deadline = None if params.time_limit_s is None else time.perf_counter() + params.time_limit_s

    def within() -> PlanParams:
        if deadline is None:
            return params
        return replace(params, time_limit_s=max(1e-3, deadline - time.perf_counter()))

    best_seed, best_len = seed, None
    for k in range(tries):
        if deadline is not None and time.perf_counter() >= deadline:
            break  # the safety net: keep the best so far
        # the tries compare first solutions; the anytime mode improves only the winner
        r = plan(
            world,
            lib,
            start,
            goal,
            replace(within(), improve=0),
            seed + k,
            reposition=False,
            **light,
        )
        if r.status is Status.EXACT and (best_len is None or len(r.steps) < best_len):
            best_seed, best_len = seed + k, len(r.steps)
    out = plan(world, lib, start, goal, within(), best_seed, **kwargs)
    out.params["plan"] = asdict(params)  # the parameters asked for, not the time left
    return out
