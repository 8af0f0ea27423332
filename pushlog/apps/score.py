"""Score a sensed log's object estimates against its ground truth (``--sensing tags`` logs).

The recorder logs the true poses on ``/ground_truth/*`` next to what a real robot sees;
this module extracts both, runs the same tracker ingest runs, and reports the errors of
the raw detections (each composed through the noisy localization), of the tracked frames
that rest on detections, and of the frames the tracker bridged in gaps. ``holes`` removes
the detections in given windows first, to measure gap bridging on gaps of a chosen length.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from pushlog.apps.ingest import extract_log
from pushlog.geometry import se2
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import PoseSource, TopicMap
from pushlog.stages.params import ResampleParams
from pushlog.stages.timeline import resample
from pushlog.types import PoseTrack

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Errors:
    """Position (m) and heading (rad) errors of a set of estimates."""

    position: FloatArray
    heading: FloatArray

    def median(self) -> tuple[float, float]:
        """Return the median position and heading errors."""
        if self.position.size == 0:
            return (float("nan"), float("nan"))
        return (float(np.median(self.position)), float(np.median(self.heading)))

    def max(self) -> tuple[float, float]:
        """Return the largest position and heading errors."""
        if self.position.size == 0:
            return (float("nan"), float("nan"))
        return (float(self.position.max()), float(self.heading.max()))


@dataclass(frozen=True, slots=True)
class Score:
    """Errors of one log's object estimates, by kind of estimate."""

    detections: Errors  # every detection, composed into the map frame
    observed: Errors  # tracked frames near a detection
    bridged: Errors  # tracked frames in gaps (predictions from the motion model)
    robot: Errors  # the localization estimate against the true robot pose
    rejected: int  # detections the tracker's gate rejected


def _errors(est: FloatArray, truth: FloatArray) -> Errors:
    d = est - truth
    return Errors(np.hypot(d[:, 0], d[:, 1]), np.abs(se2.wrap(d[:, 2])))


def _truth_at(track: PoseTrack, t: npt.ArrayLike) -> FloatArray:
    return se2.interpolate_in_time(t, track.t_ns, track.poses)


def score_log(
    path: Path,
    topic_map: TopicMap,
    truth_topic: str,
    robot_truth_topic: str,
    holes: tuple[tuple[int, int], ...] = (),
) -> Score:
    """Score ``path``'s object estimates (``topic_map`` with a tags source) against truth."""
    with open_log(path) as reader:
        ex = extract_log(reader, topic_map)
    with open_log(path) as reader:
        truth_map = replace(
            topic_map,
            robot=PoseSource(topic=robot_truth_topic),
            object=PoseSource(topic=truth_topic),
        )
        gt = extract(reader, truth_map)
    obj = ex.object
    if holes:
        keep = np.ones(len(obj), dtype=bool)
        for a, b in holes:
            keep &= ~((obj.t_ns >= a) & (obj.t_ns < b))
        obj = PoseTrack(obj.parent, obj.frame, obj.t_ns[keep], obj.poses[keep])
        ex = replace(ex, object=obj)
    tl = resample(ex, ResampleParams(), topic_map.tracker)
    assert tl.obj_estimated is not None
    truth_grid = _truth_at(gt.object, tl.t_ns)
    observed = tl.valid & ~tl.obj_estimated
    bridged = tl.valid & tl.obj_estimated
    in_holes = np.zeros(len(tl), dtype=bool)
    for a, b in holes:
        in_holes |= (tl.t_ns >= a) & (tl.t_ns < b)
    if holes:
        bridged &= in_holes
    return Score(
        detections=_errors(obj.poses, _truth_at(gt.object, obj.t_ns)),
        observed=_errors(tl.obj[observed], truth_grid[observed]),
        bridged=_errors(tl.obj[bridged], truth_grid[bridged]),
        robot=_errors(tl.robot, _truth_at(gt.robot, tl.t_ns)),
        rejected=tl.obj_rejected,
    )
