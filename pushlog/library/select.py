"""``pushlog library prune``: the few sequences that do what the whole library does.

A library's use to the planner is the set of motions its reliable sequences give the object
(their outcome means ℘O) and how repeatable each is. Pruning to N sequences is chosen as a
facility-location problem on those motions: every reliable sequence t is a motion the
library can make; a subset S serves it with its closest member,

    cost(s, t) = (d(μₛ, μₜ) + σₛ) / max(‖μₜ‖, δ),
    d(a, b) = ‖a_xy − b_xy‖ + ρ · |wrap(a_θ − b_θ)|,   σₛ = √(σ²ₓ + σ²ᵧ) + ρ · σ_θ,

with ρ the object's circumradius (a heading change as the arc its corner travels), ‖μₜ‖ the
motion's own size in that metric and δ that of the goal tolerance (0.2 m, π/9): errors count
relative to the motion, so that a nudge needs a nudge to stand for it (with absolute errors
the nudges, cheap to miss, were pruned first, and plans lost their last precise push). No
member at all serves a motion by not moving, at cost ‖μₜ‖ / max(‖μₜ‖, δ) ≤ 1. The greedy
choice — add the sequence that lowers the total cost most, N times — keeps the
facility-location objective within (1 − 1/e) of the best subset (it is submodular), and its
order ranks the sequences: the pruned library's batches are that order, so ``pushlog
evaluate`` on it draws the proficiency curve of the most useful sequences first. Written by
hand: the objective is ours, and the greedy loop over a few hundred sequences is a few lines
of numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.errors import PushlogError
from pushlog.geometry import se2
from pushlog.types.library import Library, LibrarySequence

FloatArray = npt.NDArray[np.float64]

TOLERANCE_XY = 0.2  # m: the planner's default goal tolerance, the smallest motion that counts
TOLERANCE_TH = float(np.pi / 9)


@dataclass(frozen=True, slots=True)
class Selection:
    """The chosen sequence ids in greedy order, and the objective after each addition."""

    ids: tuple[int, ...]
    cost: tuple[float, ...]  # total facility-location cost with the first k + 1 chosen
    cost_none: float  # with none chosen (every motion served by not moving)


def _motion_metric(lib: Library) -> float:
    """Return ρ: the object's circumradius about its frame's origin."""
    return float(np.hypot(*np.asarray(lib.object_footprint, dtype=np.float64).T).max())


def motion_distance(a: FloatArray, b: FloatArray, rho: float) -> FloatArray:
    """Return d between motions a (..., 3) and b (..., 3): metres, headings as arcs of ρ."""
    return np.asarray(
        np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])
        + rho * np.abs(se2.wrap(a[..., 2] - b[..., 2])),
        dtype=np.float64,
    )


def spread(q: LibrarySequence, rho: float) -> float:
    """Return σₛ: the sequence's outcome spread in the motion metric."""
    sd = q.stats.std
    return float(np.hypot(sd[0], sd[1]) + rho * sd[2])


def select(lib: Library, n: int) -> Selection:
    """Choose ``n`` reliable sequences greedily (see the module docstring).

    Raises:
        PushlogError: if ``n`` < 1 or the library has no reliable sequence.
    """
    kept = list(lib.kept)
    if not kept:
        raise PushlogError("the library has no reliable sequence to choose from; rebuild it")
    if n < 1:
        raise PushlogError(f"cannot keep {n} sequences; pass --max 1 or more")
    rho = _motion_metric(lib)
    means = np.array([q.stats.mean for q in kept])
    size = np.maximum(motion_distance(np.zeros(3), means, rho), TOLERANCE_XY + rho * TOLERANCE_TH)
    # cost[s, t]: sequence s serving motion t, relative to the motion's size
    cost = (
        motion_distance(means[:, None, :], means[None, :, :], rho)
        + np.array([spread(q, rho) for q in kept])[:, None]
    ) / size[None, :]
    best = motion_distance(np.zeros(3), means, rho) / size  # served by not moving (≤ 1)
    none = float(best.sum())
    chosen: list[int] = []
    totals: list[float] = []
    for _ in range(min(n, len(kept))):
        gains = np.minimum(cost, best[None, :]).sum(axis=1)
        gains[chosen] = np.inf
        k = int(np.argmin(gains))  # ties: the earliest sequence
        chosen.append(k)
        best = np.minimum(best, cost[k])
        totals.append(float(best.sum()))
    return Selection(tuple(kept[k].sequence_id for k in chosen), tuple(totals), none)


def prune(lib: Library, n: int) -> tuple[Library, Selection]:
    """Return the library of the ``n`` chosen sequences (in greedy order) and the choice.

    The chosen sequences keep their ids, frames, statistics and trials; their batches are
    renumbered in the greedy order (``batch_size`` per batch). Unreliable sequences are not
    kept. The parameters record the choice and the library it was made from.
    """
    sel = select(lib, n)
    by_id = {q.sequence_id: q for q in lib.sequences}
    sequences = tuple(replace(by_id[i], batch=k // lib.batch_size) for k, i in enumerate(sel.ids))
    params: dict[str, Any] = {
        **lib.params,
        "prune": {
            "max": n,
            "from": lib.content_id(),
            "from_sequences": len(lib.sequences),
            "chosen": list(sel.ids),
            "objective": "facility location on outcome means, greedy (pushlog.library.select)",
            "cost": list(sel.cost),
            "cost_none": sel.cost_none,
        },
    }
    return replace(
        lib, sequences=sequences, params=params, pushlog_version=pushlog.__version__
    ), sel
