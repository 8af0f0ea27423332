"""What a library lacks for the closed loop, and the recording that fills it.

Three gaps, each measured on the closed-loop bench (docs/benchmarks.md):

``few trials``
    kept sequences with at most :data:`FEW_TRIALS` trials. Their covariance is a guess (three
    outcomes span a plane at most); the planner's sigma points and the monitor's region are
    that guess, and runs with such libraries ended farther from the goal than they started.
``no nudge``
    no kept push moves the object less than :data:`NUDGE_M`. A short push is what gets an
    object away from an obstacle; without one, plans end hemmed in next to walls.
``no mirrored twin``
    a kept push that moves the object to one side of its own x axis (mean y beyond
    :data:`DRIFT_M`, or turned beyond :data:`DRIFT_RAD`) with no kept push doing the mirror
    image (x, −y, −θ): the same push from the other side, what ``record --mirror`` records.
    An object along a wall on the side the library's pushes go has none that takes it off.

Each gap comes with the command line that fills it: ``pushlog record`` (for the twins, of
the mirror images ``library suggest`` proposes), ``ingest`` and ``build-library --update``.
Written here: the rules are pushlog's own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushlog.stages.schedule import next_prime
from pushlog.types.library import Library, LibrarySequence

FEW_TRIALS = 3
NUDGE_M = 0.3
DRIFT_M = 0.1
DRIFT_RAD = math.radians(10.0)


@dataclass(frozen=True, slots=True)
class Gap:
    """One thing the library lacks: which, what was found, and how to fill it."""

    kind: str  # "few trials", "no nudge" or "no mirrored twin"
    message: str
    fix: str  # the command line that records what is missing


def _prime(n: int) -> int:
    """Return the smallest prime ≥ ``n`` (the recorder's schedule needs a prime count)."""
    return next_prime(max(n, 2))


def _update(lib: Library, what: str, record: str) -> str:
    """Return the record → ingest → update command line for ``lib``'s object."""
    return (
        f"pushlog record --object {lib.object_name} {record} --out {what}.mcap && "
        f"pushlog ingest {what}.mcap --out {what}_trials && "
        f"pushlog build-library --update LIBRARY {what}_trials"
    )


def lonely_drifts(lib: Library) -> list[LibrarySequence]:
    """Return the kept sequences that move the object to one side with no mirror image."""
    kept = lib.kept
    return [q for q in kept if _drifts(q) and not any(_twins(q, t) for t in kept if t is not q)]


def _drifts(q: LibrarySequence) -> bool:
    _, y, th = (float(v) for v in q.stats.mean)
    return abs(y) > DRIFT_M or abs(th) > DRIFT_RAD


def _twins(a: LibrarySequence, b: LibrarySequence) -> bool:
    """Return whether ``b``'s outcome is about the mirror image (x, −y, −θ) of ``a``'s."""
    xa, ya, ta = (float(v) for v in a.stats.mean)
    xb, yb, tb = (float(v) for v in b.stats.mean)
    return (
        abs(xb - xa) <= max(DRIFT_M, 0.3 * abs(xa))
        and abs(yb + ya) <= max(DRIFT_M, 0.3 * abs(ya))
        and abs(tb + ta) <= max(DRIFT_RAD, 0.3 * abs(ta))
    )


def library_gaps(lib: Library) -> list[Gap]:
    """Return what ``lib``'s kept sequences lack for the closed loop (empty: nothing)."""
    kept = lib.kept
    if not kept:
        return []
    gaps: list[Gap] = []
    few = [q for q in kept if q.stats.n <= FEW_TRIALS]
    if few:
        gaps.append(
            Gap(
                "few trials",
                f"{len(few)} of {len(kept)} reliable sequences have {FEW_TRIALS} or fewer "
                "trials: their spread is a guess, and plans and the monitor trust it",
                _update(lib, "more_trials", f"--configs {_prime(len(few))} --trials 8 --seed 1"),
            )
        )
    shortest = min(float(np.hypot(*q.stats.mean[:2])) for q in kept)
    if shortest >= NUDGE_M:
        gaps.append(
            Gap(
                "no nudge",
                f"no short push: the shortest reliable one moves the object {shortest:.2f} m "
                f"(under {NUDGE_M} m is what gets it away from a wall)",
                _update(lib, "nudges", "--configs 7 --trials 8 --duration-range 0.5 1.0 --seed 2"),
            )
        )
    lonely = lonely_drifts(lib)
    if lonely:
        ids = ", ".join(str(q.sequence_id) for q in lonely[:8])
        more = ", …" if len(lonely) > 8 else ""
        gaps.append(
            Gap(
                "no mirrored twin",
                f"{len(lonely)} of {len(kept)} reliable sequences move the object to one side "
                f"with no mirror image, the same push from the other side (sequences "
                f"{ids}{more}); plans use their mirror images meanwhile, for a symmetric "
                "object (--no-mirror-twins: not); recording them makes them sure",
                f"pushlog library suggest LIBRARY --n {_prime(2 * len(lonely))} "
                "--out twins.yaml && "
                + _update(lib, "twins", "--configs 0 --commands twins.yaml --trials 8"),
            )
        )
    return gaps
