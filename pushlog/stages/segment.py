"""Segment pushes from the data itself, or from trial events when the log has them.

The rule (defaults in :class:`SegmentParams`):

* The object **moves** where its planar speed exceeds 2 cm/s or its yaw rate 3°/s, and is
  **at rest** where they stay below 1 cm/s and 1.2°/s (speeds from the 30 Hz poses,
  smoothed over 5 frames).
* Each onset of motion while the robot commands (or stopped commanding less than 0.3 s
  before) is a push. It **starts** where the robot began the run of commands that set the
  object moving, but not before the robot came within ``contact_margin`` (15 cm) of the
  centre distance at which the object began to move: a robot that drives up, stops and
  then pushes starts its push after the stop; one that drives straight into contact starts
  it on entering contact range.
* It **ends** at the first frame from which the object stays at rest, with zero command,
  for ``rest_window_s`` (0.5 s): coasting after the command returned to zero is included.
* Robot motions that never move the object (approaches, backing off) are not pushes.

A push is dropped, with its reason, when the log ends before the object rests, the object
does not rest within ``max_coast_s`` of the last command, it was already moving at the
start, or a pose gap falls inside it. With trial events, trials are delimited by them and a
trial is dropped as aborted, or as "no contact" when the object never moved.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.geometry.se2 import wrap
from pushlog.types import EventKind, TrialEvent
from pushlog.types.log import Timeline

BoolArray = npt.NDArray[np.bool_]
FloatArray = npt.NDArray[np.float64]

NO_CONTACT = "no contact: the object never moved"
LOG_ENDS = "log ends mid-push"
NEVER_RESTS = "object never came to rest"
MOVING_AT_START = "object was moving when the push began"
POSE_GAP = "pose gap inside the push"
TRACKER_GAP = "object unseen for longer than the tracker bridges (tracker.max_gap_s)"
FINAL_ESTIMATED = (
    "final pose not observed: no detection while the object was at rest (only tracker "
    "estimates, which the statistics must not use as measurements)"
)


def unusable(tl: Timeline, start: int, end: int, rest_frames: int = 10) -> str:
    """Return why frames ``start`` … ``end`` cannot make a trial, or "" if they can.

    With a tracked object, the final pose (the trial's outcome) must rest on detections:
    the last ``rest_frames`` frames may not all be tracker estimates.
    """
    if not tl.valid[start : end + 1].all():
        return TRACKER_GAP if tl.obj_estimated is not None else POSE_GAP
    if tl.obj_estimated is not None:
        tail = tl.obj_estimated[max(start, end - rest_frames + 1) : end + 1]
        if tail.all():
            return FINAL_ESTIMATED
    return ""


ABORTED = "trial aborted"


@dataclass(frozen=True, slots=True)
class SegmentParams:
    """Thresholds of the segmentation rule (see the module docstring)."""

    move_speed: float = 0.02
    move_yaw_rate: float = 0.05
    rest_speed: float = 0.01
    rest_yaw_rate: float = 0.02
    rest_window_s: float = 0.5
    command_eps: float = 1e-3
    command_lag_s: float = 0.3
    contact_margin: float = 0.15
    max_coast_s: float = 20.0
    smooth_frames: int = 5
    min_motion: float = 0.01  # m or rad: less than this over a trial is "no contact"


@dataclass(frozen=True, slots=True)
class Push:
    """A push on a timeline: frames ``start`` … ``end`` inclusive."""

    start: int
    end: int
    configuration: int = -1  # from events, -1 when segmented from the data
    trial: int = -1
    from_events: bool = False


@dataclass(frozen=True, slots=True)
class Dropped:
    """A push or trial that cannot be used, with why."""

    start: int
    end: int
    reason: str
    configuration: int = -1
    trial: int = -1


def object_rates(tl: Timeline, smooth: int) -> tuple[FloatArray, FloatArray]:
    """Return the object's planar speed (m/s) and yaw rate (rad/s) per frame, smoothed."""
    n = len(tl)
    if n < 2:
        return np.zeros(n), np.zeros(n)
    dt = tl.dt
    d_xy = np.hypot(np.diff(tl.obj[:, 0]), np.diff(tl.obj[:, 1])) / dt
    d_th = np.abs(wrap(np.diff(tl.obj[:, 2]))) / dt
    speed = np.concatenate([[d_xy[0]], d_xy])
    yaw = np.concatenate([[d_th[0]], d_th])
    if smooth > 1:
        kernel = np.ones(smooth) / smooth
        speed = np.convolve(speed, kernel, mode="same")
        yaw = np.convolve(yaw, kernel, mode="same")
    return speed, yaw


def _held(mask: BoolArray, window: int) -> BoolArray:
    """Return where ``mask`` holds for ``window`` frames starting at each frame."""
    n = mask.size
    c = np.concatenate([[0], np.cumsum(mask.astype(np.int64))])
    idx = np.arange(n)
    stop = np.minimum(idx + window, n)
    out: BoolArray = ((c[stop] - c[idx]) == window) & (idx + window <= n)
    return out


class _Signals:
    def __init__(self, tl: Timeline, p: SegmentParams) -> None:
        self.n = len(tl)
        self.window = max(1, round(p.rest_window_s / max(tl.dt, 1e-9)))
        self.lag = max(1, round(p.command_lag_s / max(tl.dt, 1e-9)))
        speed, yaw = object_rates(tl, p.smooth_frames)
        self.moving = (speed > p.move_speed) | (yaw > p.move_yaw_rate)
        self.cmd_on = np.any(np.abs(tl.command) > p.command_eps, axis=1)
        rest = (speed < p.rest_speed) & (yaw < p.rest_yaw_rate)
        self.rest = rest
        self.settled = _held(rest & ~self.cmd_on, self.window)
        self.dist = np.hypot(tl.robot[:, 0] - tl.obj[:, 0], tl.robot[:, 1] - tl.obj[:, 1])
        self.max_coast = round(p.max_coast_s / max(tl.dt, 1e-9))


def _end_of_push(sig: _Signals, onset: int) -> tuple[int | None, str]:
    """Return the first frame ≥ onset from which the object stays at rest, or why not."""
    last_cmd = onset
    for j in range(onset, sig.n):
        if sig.cmd_on[j]:
            last_cmd = j
        if sig.settled[j] and j > last_cmd:
            return j, ""
        if j - last_cmd > sig.max_coast:
            return None, NEVER_RESTS
    return None, LOG_ENDS


def _start_of_push(sig: _Signals, onset: int, p: SegmentParams) -> int | None:
    """Return the first frame of the command run that set the object moving at ``onset``."""
    # smoothing can put the detected onset a few frames before the first command
    ahead = [k for k in range(onset, min(sig.n, onset + p.smooth_frames)) if sig.cmd_on[k]]
    j = onset
    # the command may also have stopped just before the object started (a short bump)
    while j > 0 and not sig.cmd_on[j] and onset - j <= sig.lag:
        j -= 1
    if not sig.cmd_on[j]:
        if not ahead:
            return None  # the object moved on its own (or was moved by something else)
        j = ahead[0]
    while j > 0 and sig.cmd_on[j - 1]:
        j -= 1
    onset = max(onset, j)
    reach = sig.dist[onset] + p.contact_margin
    inside = np.flatnonzero(sig.dist[j : onset + 1] <= reach)
    return j + int(inside[0]) if inside.size else onset


def segment_data(
    tl: Timeline, p: SegmentParams, lo: int = 0, hi: int | None = None
) -> tuple[list[Push], list[Dropped]]:
    """Find pushes in frames ``lo`` … ``hi`` from the robot's commands and the object's motion."""
    sig = _Signals(tl, p)
    hi = sig.n if hi is None else hi
    pushes: list[Push] = []
    dropped: list[Dropped] = []
    i = max(lo, 1)
    while i < hi:
        if not (sig.moving[i] and not sig.moving[i - 1]):
            i += 1
            continue
        onset = i
        start = _start_of_push(sig, onset, p)
        if start is None or start < lo:
            i += 1
            continue
        end, why = _end_of_push(sig, onset)
        if end is None:
            dropped.append(Dropped(start, hi - 1, why))
            break
        before = max(lo, start - sig.window)
        if not sig.rest[before : start + 1].any() and start > lo:
            dropped.append(Dropped(start, end, MOVING_AT_START))
        elif why := unusable(tl, start, end):
            dropped.append(Dropped(start, end, why))
        else:
            pushes.append(Push(start, end))
        i = end + sig.window
    return pushes, dropped


def _frame_at(tl: Timeline, t_ns: int) -> int:
    return int(np.clip(np.searchsorted(tl.t_ns, t_ns, side="left"), 0, len(tl) - 1))


def segment_events(
    tl: Timeline, events: tuple[TrialEvent, ...], p: SegmentParams
) -> tuple[list[Push], list[Dropped]]:
    """Delimit trials by their events; find each trial's push end from the data if needed."""
    sig = _Signals(tl, p)
    by_trial: dict[tuple[int, int], dict[int, int]] = {}
    details: dict[tuple[int, int], str] = {}
    for e in events:
        key = (e.configuration, e.trial)
        by_trial.setdefault(key, {}).setdefault(e.kind, e.t_ns)
        if e.kind == EventKind.TRIAL_ABORTED:
            details[key] = e.detail
    pushes: list[Push] = []
    dropped: list[Dropped] = []
    for (config, trial), kinds in sorted(by_trial.items(), key=lambda kv: min(kv[1].values())):
        t_first = min(kinds.values())
        if t_first > tl.t_ns[-1] or max(kinds.values()) < tl.t_ns[0]:
            continue
        start = _frame_at(
            tl, kinds.get(EventKind.PUSH_START, kinds.get(EventKind.TRIAL_START, t_first))
        )
        if EventKind.TRIAL_ABORTED in kinds:
            dropped.append(
                Dropped(
                    start,
                    _frame_at(tl, kinds[EventKind.TRIAL_ABORTED]),
                    f"{ABORTED}: {details.get((config, trial)) or 'no reason given'}",
                    config,
                    trial,
                )
            )
            continue
        if EventKind.PUSH_START not in kinds:
            dropped.append(Dropped(start, start, "trial has no push_start event", config, trial))
            continue
        end: int | None
        if EventKind.AT_REST in kinds:
            end, why = _frame_at(tl, kinds[EventKind.AT_REST]), ""
        else:
            end, why = _end_of_push(sig, start)
        if end is None:
            dropped.append(Dropped(start, len(tl) - 1, why, config, trial))
            continue
        motion = np.hypot(*(tl.obj[start : end + 1, :2] - tl.obj[start, :2]).T).max(initial=0.0)
        turn = np.abs(wrap(tl.obj[start : end + 1, 2] - tl.obj[start, 2])).max(initial=0.0)
        if motion < p.min_motion and turn < p.min_motion:
            dropped.append(Dropped(start, end, NO_CONTACT, config, trial))
        elif why := unusable(tl, start, end):
            dropped.append(Dropped(start, end, why, config, trial))
        else:
            pushes.append(Push(start, end, config, trial, from_events=True))
    return pushes, dropped


def segment(
    tl: Timeline, events: tuple[TrialEvent, ...], p: SegmentParams
) -> tuple[list[Push], list[Dropped]]:
    """Segment a timeline into pushes: by its trial events if it has any, else from the data."""
    usable = [e for e in events if e.trial >= 0]
    if usable:
        return segment_events(tl, tuple(usable), p)
    return segment_data(tl, p)
