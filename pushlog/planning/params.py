"""The sequence-RRT's parameters.

Apart from the planner so that the command line reads their defaults without loading the
compiled kernels (its options are bound to these fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class PlanParams:
    """Parameters of the sequence-RRT (defaults: the paper's)."""

    goal_bias: float = 0.2
    delta: float = 0.2  # goal position tolerance δ, m
    omega: float = math.pi / 9  # goal heading tolerance ω, rad
    zeta: float = 3.0  # sigma-point spread
    node_cap: int = 33_750
    time_limit_s: float | None = None
    # execution noise (σ of x, y, θ) added to every outcome covariance for the sigma points:
    # a robot that sees the object through a camera starts its pushes a little off
    extra_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # the object's keyframes and sigma points keep this far (m) from obstacles, on top of
    # the raster's own margin: room for what the keyframes and 3σ do not see (the swept
    # motion between keyframes, an outcome a few trials under-estimated)
    clearance: float = 0.0
    # anytime mode (pushlog.planning.lattice.improve): after the first plan, look for one of
    # fewer pushes within this many expanded lattice nodes (0: return the first plan)
    improve: int = 0
    lattice_cell: float = 0.1  # m: nodes in one cell and heading bin are merged
    lattice_bins: int = 36  # headings per turn (10°)
    # the anytime mode's cost of a push that ends near obstacles, in pushes: this much in
    # contact, falling linearly to 0 at risk_distance m of clearance (0: count pushes only)
    risk_weight: float = 0.0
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
    mirror_twins: bool = True
