"""Resample extracted poses and commands onto a common time grid (30 Hz by default)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from pushlog.errors import DataError
from pushlog.geometry import se2
from pushlog.stages.params import ResampleParams
from pushlog.stages.tracker import Contact, TrackerParams, track
from pushlog.types import IntArray, PoseTrack
from pushlog.types.log import ExtractedLog, Timeline

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


def _gap_mask(grid: IntArray, track: PoseTrack, max_gap_ns: float) -> BoolArray:
    hi = np.clip(np.searchsorted(track.t_ns, grid, side="left"), 0, len(track) - 1)
    lo = np.clip(hi - 1, 0, len(track) - 1)
    exact = track.t_ns[hi] == grid
    span = track.t_ns[hi] - track.t_ns[lo]
    ok: BoolArray = exact | (span <= max_gap_ns)
    return ok


def resample(
    ex: ExtractedLog, params: ResampleParams, tracker: TrackerParams | None = None
) -> Timeline:
    """Put robot pose, object pose and command of a log on a grid at ``params.rate_hz``.

    A log whose object poses are raw detections (``ex.detections``) is tracked with
    ``tracker`` (default :class:`TrackerParams`): a Kalman filter and smoother onto the grid.

    Raises:
        DataError: if robot and object poses do not overlap in time.
    """
    start = max(int(ex.robot.t_ns[0]), int(ex.object.t_ns[0]))
    end = min(int(ex.robot.t_ns[-1]), int(ex.object.t_ns[-1]))
    if end <= start:
        raise DataError(f"{ex.path}: robot and object poses do not overlap in time")
    step = 1e9 / params.rate_hz
    n = int(np.floor((end - start) / step)) + 1
    grid = start + np.round(np.arange(n) * step).astype(np.int64)
    robot = se2.interpolate_in_time(grid, ex.robot.t_ns, ex.robot.poses)
    gap = params.max_gap_s * 1e9
    estimated: BoolArray | None = None
    cov: FloatArray | None = None
    rejected = 0
    if ex.detections:
        contact = None if ex.outlines is None else Contact(*ex.outlines, ex.robot)
        tracked = track(ex.object.t_ns, ex.object.poses, grid, tracker or TrackerParams(), contact)
        obj, estimated, cov = tracked.poses, tracked.estimated, tracked.cov
        rejected = tracked.rejected
        valid = _gap_mask(grid, ex.robot, gap) & tracked.valid
    else:
        obj = se2.interpolate_in_time(grid, ex.object.t_ns, ex.object.poses)
        valid = _gap_mask(grid, ex.robot, gap) & _gap_mask(grid, ex.object, gap)
    ct, cv = ex.command.t_ns, ex.command.commands
    idx = np.searchsorted(ct, grid, side="right") - 1
    command = np.zeros((n, 3))
    has = idx >= 0
    fresh = has & ((grid - ct[np.clip(idx, 0, None)]) <= params.command_timeout_s * 1e9)
    command[fresh] = cv[idx[fresh]]
    return Timeline(grid, robot, obj, command, valid, estimated, cov, rejected)
