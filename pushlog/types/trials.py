"""The trials dataset: kept pushes in relative frames, dropped ones, and their provenance."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.types import IntArray

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class TrialFrames:
    """One usable push: world poses, relative poses and commands per frame."""

    log: str
    log_trial: int
    source_configuration: int
    from_events: bool
    t_ns: IntArray
    robot_in_map: FloatArray
    object_in_map: FloatArray
    command: FloatArray
    robot_in_object: FloatArray
    object_in_start: FloatArray
    origin: str = "recorded"  # or "executed": a push of an execution log
    sequence_id: int = -1  # executed: the library sequence it replayed (-1: not attributed)
    library: str = ""  # executed: the content id of the library the execution used

    def __len__(self) -> int:
        """Return the number of frames."""
        return int(self.t_ns.size)

    @property
    def final(self) -> FloatArray:
        """Return the final (rest) pose ℘O, (3,)."""
        return np.asarray(self.object_in_start[-1], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class DroppedTrial:
    """A push or trial that was not kept, with its reason."""

    log: str
    log_trial: int
    source_configuration: int
    reason: str
    start_ns: int
    end_ns: int


@dataclass(frozen=True, slots=True)
class LogRecord:
    """Provenance of one source log."""

    path: str
    sha256: str
    format: str
    messages: int
    pushes: int
    dropped: int
    grouping: str
    library: str = ""  # an execution log: the content id of the library it used
    off_sequence: int = 0  # an execution log: pushes started too far from their sequence's
    topics: str = ""  # read without a topic map: the roles found in it (pushlog.io.detect)


@dataclass
class ObjectInfo:
    """What the library needs to know of the object and the robot."""

    name: str
    object_footprint: list[list[float]]
    robot_footprint: list[list[float]]
    keyframe_every: int
    batch_size: int
    source: str


@dataclass
class TrialsDataset:
    """Kept trials (in dataset order) with their configurations, dropped ones, provenance."""

    trials: list[TrialFrames] = field(default_factory=list)
    configurations: list[int] = field(default_factory=list)
    dropped: list[DroppedTrial] = field(default_factory=list)
    logs: list[LogRecord] = field(default_factory=list)
    obj: ObjectInfo | None = None
    params: dict[str, object] = field(default_factory=dict)
    pushlog_version: str = pushlog.__version__
    source: str = ""  # where it was loaded from, and the sha256 of its files
    source_sha256: str = ""
