"""A log's roles in the map frame, and the same on one time grid.

:class:`ExtractedLog` is what ``io.extract`` hands to the ingest stages;
:class:`Timeline` is what ``stages.timeline.resample`` makes of it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from pushlog.types import CommandTrack, IntArray, PoseTrack, TrialEvent

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class ExtractedLog:
    """The roles of one log, in the map frame."""

    path: str
    frame: str
    object_name: str
    robot: PoseTrack
    object: PoseTrack
    command: CommandTrack
    events: tuple[TrialEvent, ...]
    dropped_samples: dict[str, int] = field(default_factory=dict)
    # object poses are raw detections (several per stamp, gaps, outliers): to be tracked
    detections: bool = False
    # the robot's outline (base_link) and the object's where the robot can touch it, for
    # the tracker's contact model; None: no contact model
    outlines: tuple[np.ndarray, np.ndarray] | None = None
    # depth clouds still to be registered into ``object`` (which is empty until then)
    clouds: CloudFrames | None = None


@dataclass(frozen=True, slots=True)
class Timeline:
    """Robot pose, object pose and command on one grid; ``valid`` is false in pose gaps."""

    t_ns: IntArray
    robot: FloatArray
    obj: FloatArray
    command: FloatArray
    valid: BoolArray
    # with a tracked object (fiducials): frames that are predictions, not detections, and
    # the tracker's covariance of every frame
    obj_estimated: BoolArray | None = None
    obj_cov: FloatArray | None = None
    obj_rejected: int = 0  # detections the tracker's gate rejected as outliers

    def __len__(self) -> int:
        """Return the number of grid stamps."""
        return int(self.t_ns.size)

    @property
    def dt(self) -> float:
        """Return the grid step in seconds."""
        return float((self.t_ns[1] - self.t_ns[0]) / 1e9) if self.t_ns.size > 1 else 0.0


@dataclass(frozen=True, slots=True)
class CloudFrames:
    """A log's depth clouds, read and placed in the map but not yet registered.

    ``points[i]`` (M, 3) float32 in the sensor frame; ``rotation`` (N, 4) quaternions
    (x, y, z, w) and ``translation`` (N, 3) the map ← sensor transform at each stamp, valid
    where ``ok``; ``robot`` (N, 3) the robot's pose at each stamp and ``robot_outline``
    (K, 2) its footprint in base_link (K = 0: none known, nothing is cut).
    """

    topic: str
    t_ns: IntArray
    points: tuple[npt.NDArray[np.float32], ...]
    rotation: FloatArray
    translation: FloatArray
    ok: BoolArray
    robot: FloatArray | None
    robot_outline: FloatArray
    total: int  # clouds on the topic (the frames may be the first few only)

    def __len__(self) -> int:
        """Return the number of clouds."""
        return int(self.t_ns.size)
