"""The sequence-RRT's parameters.

Apart from the planner so that the command line reads their defaults without loading the
compiled kernels (its options are bound to these fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields


@dataclass(frozen=True, slots=True)
class PlanParams:
    """Parameters of the sequence-RRT (defaults: the paper's)."""

    goal_bias: float = field(default=0.2, metadata={"help": "Probability of sampling the goal."})
    delta: float = field(
        default=0.2, metadata={"help": "Goal position tolerance, m."}
    )  # goal position tolerance δ, m
    omega: float = field(
        default=math.pi / 9, metadata={"help": "Goal heading tolerance, rad."}
    )  # goal heading tolerance ω, rad
    zeta: float = field(default=3.0, metadata={"help": "Sigma-point spread."})  # sigma-point spread
    node_cap: int = field(
        default=33_750, metadata={"help": "Give up at this many nodes (status NO_PLAN)."}
    )
    time_limit_s: float | None = field(
        default=None,
        metadata={
            "help": (
                "Give up after this many seconds for the whole command, all --tries (status "
                "TIMEOUT)."
            )
        },
    )
    # execution noise (σ of x, y, θ) added to every outcome covariance for the sigma points:
    # a robot that sees the object through a camera starts its pushes a little off
    extra_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # the object's keyframes and sigma points keep this far (m) from obstacles, on top of
    # the raster's own margin: room for what the keyframes and 3σ do not see (the swept
    # motion between keyframes, an outcome a few trials under-estimated)
    clearance: float = field(
        default=0.0,
        metadata={
            "help": (
                "Metres the object's keyframes and sigma points keep from obstacles (beyond 6 cm)."
            )
        },
    )
    # anytime mode (pushlog.planning.lattice.improve): after the first plan, look for one of
    # fewer pushes within this many expanded lattice nodes (0: return the first plan)
    improve: int = field(
        default=0,
        metadata={
            "help": (
                "After the first plan, search this many lattice nodes for one of fewer pushes (a "
                "count, not a time: the same plan on any machine; 3000 took the benchmark plans "
                "from 1.8x to 1.0x the fewest pushes found, at half the whole plan's time)."
            )
        },
    )
    # a plan's step k ≥ 1 is kept only where it is achievable from each sigma point, at this
    # spread, of where step k − 1 may leave the object (not only from its mean): the
    # executor re-tests every push from where the object rests, and a plan threaded through
    # clutter at the mean failed that re-test push after push (pushlog.planning.chain);
    # 0: from the mean only (the paper's; the default: on the shipped generalization suite
    # 1 placed one task fewer, with 2 collisions, docs/benchmarks.md)
    chain_zeta: float = field(
        default=0.0,
        metadata={
            "help": (
                "Keep a plan's push only where it stays achievable from the sigma points, at "
                "this spread, of where the push before it may leave the object (1 is the "
                "measured setting; 0: from the mean only, the paper's)."
            )
        },
    )
    # how many pushes a search rejects that way before it takes a plan as it comes
    chain_rejections: int = 16
    lattice_cell: float = 0.1  # m: nodes in one cell and heading bin are merged
    lattice_bins: int = 36  # headings per turn (10°)
    # the anytime mode's cost of a push that ends near obstacles, in pushes: this much in
    # contact, falling linearly to 0 at risk_distance m of clearance (0: count pushes only)
    risk_weight: float = field(
        default=0.0,
        metadata={
            "help": (
                "With --improve: a push that ends at an obstacle costs this many pushes more, "
                "falling to 0 at 0.3 m of clearance (plans that keep away from obstacles)."
            )
        },
    )
    risk_distance: float = 0.3
    # when the tree has this many nodes and no solution (or cannot grow), the lattice search
    # gets ``handover_expansions`` expanded nodes to find a plan (pushlog.planning.planner):
    # with few sequences, a narrow passage the random tree rarely threads is a short
    # search on the lattice; 0 turns the handover off (the paper's planner alone)
    handover_nodes: int = 8_000
    handover_expansions: int = 50_000
    # plan (and execute) with the mirror image of each kept push that has no recorded twin, for
    # an object symmetric about its x axis (pushlog.library.mirror): a library recorded
    # without `record --mirror` then has pushes that drift either way (libraries recorded as
    # the README's tour records them: 88 % → 99 % placed, 85 % → 99 % with 3 trials a push;
    # the generalization suite 99 % either way). False: the paper's recorded pushes only
    mirror_twins: bool = field(
        default=True,
        metadata={
            "help": (
                "Also plan with the mirror image of each push that has no recorded twin, for an "
                "object symmetric about its x axis (a library recorded without `record --mirror` "
                "then pushes either way); --no-mirror-twins: the recorded pushes only."
            )
        },
    )

    @classmethod
    def from_record(cls, record: object) -> PlanParams | None:
        """Return the parameters a plan recorded (``asdict`` of them, read back from JSON).

        A field the record does not hold keeps its default here, the only place that states
        it; keys that are no field are ignored. None when ``record`` is not a mapping.
        """
        if not isinstance(record, dict):
            return None
        names = {f.name for f in fields(cls)}
        given = {k: v for k, v in record.items() if k in names}
        if "extra_std" in given:
            given["extra_std"] = tuple(float(v) for v in given["extra_std"])
        return cls(**given)
