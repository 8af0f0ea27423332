"""The sequence library in memory."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from pushlog.types import OutcomeStats, Sequence

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class TrialOutcome:
    """One trial's final pose ℘O and whether it updated its sequence's statistics."""

    log: str
    log_trial: int
    final: tuple[float, float, float]
    used: bool
    reason: str = ""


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
