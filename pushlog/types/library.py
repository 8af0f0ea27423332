"""The sequence library in memory."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from pushlog.types import OutcomeStats, Sequence

# a mirrored twin's id (pushlog.library.mirror): well above any recorded configuration's
TWIN_ID_OFFSET: Final = 1_000_000


def sequence_label(sequence_id: int) -> str:
    """Return how a sequence is named to a reader: its id, a twin as its push's id, mirrored."""
    if sequence_id >= TWIN_ID_OFFSET:
        return f"{sequence_id - TWIN_ID_OFFSET} mirrored"
    return str(sequence_id)


FloatArray = npt.NDArray[np.float64]

RECORDED: Final = "recorded"  # a trial of a recording session
EXECUTED: Final = "executed"  # a push of an execution (``pushlog execute``, ``bench``)


@dataclass(frozen=True, slots=True)
class TrialOutcome:
    """One trial's final pose ℘O, whether it updated its sequence's statistics, its origin.

    ``origin`` is :data:`RECORDED` (a recording session's trial) or :data:`EXECUTED` (a push
    of an execution, ``log`` being the execution log).
    """

    log: str
    log_trial: int
    final: tuple[float, float, float]
    used: bool
    reason: str = ""
    origin: str = RECORDED


@dataclass(frozen=True, slots=True)
class LibrarySequence:
    """A remembered push: its frames (from the configuration's first trial) and outcome stats."""

    sequence: Sequence
    stats: OutcomeStats
    kept: bool
    reason: str
    batch: int
    source_log: str
    source_configuration: int
    source_trial: int
    trials: tuple[TrialOutcome, ...] = ()

    @property
    def sequence_id(self) -> int:
        """Return the sequence's id."""
        return self.sequence.sequence_id

    @property
    def outliers(self) -> int:
        """Return how many trials were excluded as outliers."""
        return sum(1 for t in self.trials if not t.used)


@dataclass(frozen=True, slots=True)
class Library:
    """All sequences of one object, with the footprints and parameters that made them."""

    object_name: str
    object_footprint: FloatArray
    robot_footprint: FloatArray
    keyframe_every: int
    batch_size: int
    sequences: tuple[LibrarySequence, ...]
    params: dict[str, Any] = field(default_factory=dict)
    sources: tuple[dict[str, Any], ...] = ()
    pushlog_version: str = ""

    @property
    def kept(self) -> tuple[LibrarySequence, ...]:
        """Return the sequences that passed the reliability filter."""
        return tuple(s for s in self.sequences if s.kept)

    def content_id(self) -> str:
        """Return the identity of what plans use: the object, the sequences and their stats.

        The sha256 (first 16 hex digits) of the object's name and footprints and, per
        sequence, its id, frames, commands, keyframes, outcome statistics and kept flag —
        not paths, parameters or the version. An execution log names the library it used by
        it, and a library updated with an execution's pushes gets a new one (so the same
        executions cannot be merged twice). Mirrored twins do not count.
        """
        h = hashlib.sha256(self.object_name.encode())
        arrays: list[npt.NDArray[Any]] = [self.object_footprint, self.robot_footprint]
        # mirrored twins are made from the library in memory: the library on disk is the one
        # named (its executions update it with `build-library --update`)
        for s in (q for q in self.sequences if q.sequence.sequence_id < TWIN_ID_OFFSET):
            q = s.sequence
            arrays += [
                np.array([q.sequence_id, s.stats.n, int(s.kept)], dtype="<i8"),
                q.t_ns, q.robot_in_object, q.object_in_start, q.command, q.keyframes,
                s.stats.mean, s.stats.m2,
            ]  # fmt: skip
        for a in arrays:
            c = np.ascontiguousarray(a)
            h.update(c.astype(c.dtype.newbyteorder("<"), copy=False).tobytes())
        return h.hexdigest()[:16]
