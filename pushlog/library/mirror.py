"""Mirrored twins of a symmetric object's pushes, for a library recorded without them.

An object symmetric about its x axis (parts, casters and footprint: what ``record --mirror``
checks) answers a push mirrored across that axis with the mirrored outcome, in distribution:
the robot starting at (x, −y, −θ) in the object's frame and commanding (vx, −vy, −ω) moves the
object to (x, −y, −θ) of where the recorded push did, its spread mirrored alike. ``record
--mirror`` records such twins; a library recorded without them has pushes that drift one way
only, and next to a wall on the other side none of them fits (the runs of libraries recorded
as the README's tour records them ended *hemmed in* for that reason).

:func:`with_mirrored_twins` adds, for each kept push with no recorded twin, its mirror image:
the recorded frames, commands, statistics and trial outcomes reflected (``M = diag(1, −1,
−1)``: mean ``M μ``, spread ``M Σ M``), under the id ``TWIN_ID_OFFSET + id``. The twins live
in memory only (planning and execution); the library on disk is never changed, and an
executed twin's trials are learned into the run's working copy as any push's are. This goes
beyond the paper, which plans only with recorded pushes: a twin is a recorded push seen in
a mirror, trusted as far as the object's symmetry is (``PlanParams.mirror_twins``, off by
default).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.models import OBJECTS
from pushlog.types import OutcomeStats, Sequence
from pushlog.types.library import TWIN_ID_OFFSET, Library, LibrarySequence

FloatArray = npt.NDArray[np.float64]
# a kept push is another's twin if it starts within this of the other's mirrored start
TWIN_START_M = 0.05
TWIN_START_RAD = math.radians(10.0)
_M = np.diag([1.0, -1.0, -1.0])


def _mirrored(poses: FloatArray) -> FloatArray:
    """Return poses (N, 3) reflected across the x axis: (x, −y, −θ)."""
    out: FloatArray = np.asarray(poses, dtype=np.float64) @ _M
    return out


def _has_twin(q: LibrarySequence, kept: tuple[LibrarySequence, ...]) -> bool:
    """Return whether some kept push (``q`` itself included) is ``q``'s mirror image.

    The same push from the mirrored start: it starts within :data:`TWIN_START_M` and
    :data:`TWIN_START_RAD` of ``q``'s start reflected, lasts as long (± 10 % of the frames)
    and commands on average what ``q``'s reflected commands do (5 cm/s, 0.1 rad/s).
    """
    want = _mirrored(q.sequence.robot_in_object[:1])[0]
    command = _mirrored(q.sequence.command).mean(axis=0)
    frames = len(q.sequence.t_ns)
    for t in kept:
        s = t.sequence.robot_in_object[0]
        turn = abs(float(se2.wrap(s[2] - want[2])))
        if math.hypot(s[0] - want[0], s[1] - want[1]) > TWIN_START_M or turn > TWIN_START_RAD:
            continue
        if abs(len(t.sequence.t_ns) - frames) > 0.1 * frames:
            continue
        dv = np.abs(t.sequence.command.mean(axis=0) - command)
        if dv[0] <= 0.05 and dv[1] <= 0.05 and dv[2] <= 0.1:
            return True
    return False


def mirror_sequence(q: LibrarySequence) -> LibrarySequence:
    """Return ``q`` seen in the mirror across the object's x axis, under its twin's id."""
    seq = q.sequence
    twin_id = TWIN_ID_OFFSET + seq.sequence_id
    mirrored = Sequence(
        twin_id,
        seq.t_ns,
        _mirrored(seq.robot_in_object),
        _mirrored(seq.object_in_start),
        _mirrored(seq.command),  # (vx, vy, ω) → (vx, −vy, −ω): the same reflection
        seq.keyframes,
    )
    stats = OutcomeStats(q.stats.n, q.stats.mean @ _M, _M @ q.stats.m2 @ _M)
    trials = tuple(replace(t, final=(t.final[0], -t.final[1], -t.final[2])) for t in q.trials)
    return replace(
        q,
        sequence=mirrored,
        stats=stats,
        trials=trials,
        reason=f"mirror image of sequence {seq.sequence_id}",
    )


def with_mirrored_twins(lib: Library) -> Library:
    """Return ``lib`` with a mirrored twin for each kept push that has none.

    ``lib`` itself when every kept push has its twin already (or none is kept). The caller
    checks that the object is symmetric about its x axis (:func:`symmetric_object`).
    """
    kept = lib.kept
    twins = tuple(mirror_sequence(q) for q in kept if not _has_twin(q, kept))
    if not twins:
        return lib
    return replace(lib, sequences=(*lib.sequences, *twins))


def symmetric_object(lib: Library) -> bool:
    """Return whether the library's object is symmetric about its x axis.

    A shipped object by its model (parts, casters, footprint); any other by the footprint
    the library carries.
    """
    model = OBJECTS.get(lib.object_name)
    if model is not None:
        return model.mirror_symmetric()
    import shapely  # noqa: PLC0415

    outline = shapely.Polygon(lib.object_footprint)
    mirrored = shapely.Polygon([(float(x), -float(y)) for x, y in lib.object_footprint])
    return bool(float(outline.symmetric_difference(mirrored).area) < 1e-6 * outline.area)


def planning_library(lib: Library, mirror_twins: bool) -> Library:
    """Return the library plans and executions use: ``lib``, with its twins if asked.

    Twins are added with ``mirror_twins`` (``PlanParams.mirror_twins``) for an object
    symmetric about its x axis; any other gets ``lib`` as it is.
    """
    if mirror_twins and symmetric_object(lib):
        return with_mirrored_twins(lib)
    return lib
