"""From pushes on a timeline to trials in relative frames, and configurations by clustering.

Relative frames (docs/method.md, "Sequences"): ℘Rᵢ = rel(ϕOᵢ, ϕRᵢ), the robot seen from the
object; ℘Oᵢ = rel(S, ϕOᵢ), the object seen from its start-rest pose S (its pose at the
first frame of the push); aᵢ the command.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.stages.segment import Push
from pushlog.types.log import Timeline
from pushlog.types.trials import TrialFrames

FloatArray = npt.NDArray[np.float64]


def push_frames(log: str, tl: Timeline, push: Push, log_trial: int) -> TrialFrames:
    """Cut a push out of a timeline and express it in relative frames."""
    sl = slice(push.start, push.end + 1)
    robot, obj = tl.robot[sl], tl.obj[sl]
    start_rest = obj[0]
    return TrialFrames(
        log=log,
        log_trial=push.trial if push.trial >= 0 else log_trial,
        source_configuration=push.configuration,
        from_events=push.from_events,
        t_ns=tl.t_ns[sl].copy(),
        robot_in_map=robot.copy(),
        object_in_map=obj.copy(),
        command=tl.command[sl].copy(),
        robot_in_object=se2.relative(obj, robot),
        object_in_start=se2.relative(start_rest, obj),
    )


@dataclass(frozen=True, slots=True)
class ClusterParams:
    """Tolerances for grouping pushes without events into configurations.

    Two pushes belong to one configuration when their initial robot-in-object poses ℘R₁
    differ by at most ``position`` metres and ``heading`` radians, and their command profiles
    (over the frames with a non-zero command) differ in length by at most
    ``length_frames`` and, over the common length, by at most ``command`` (m/s or rad/s).
    """

    position: float = 0.06
    heading: float = math.radians(6.0)
    length_frames: int = 3
    command: float = 0.05


def _active(command: FloatArray, eps: float = 1e-3) -> FloatArray:
    on = np.flatnonzero(np.any(np.abs(command) > eps, axis=1))
    if on.size == 0:
        return np.zeros((0, 3))
    return command[on[0] : on[-1] + 1]


def same_configuration(
    a_start: FloatArray, a_cmd: FloatArray, b_start: FloatArray, b_cmd: FloatArray, p: ClusterParams
) -> bool:
    """Return whether two pushes are trials of the same configuration (see ClusterParams)."""
    if float(np.hypot(*(a_start[:2] - b_start[:2]))) > p.position:
        return False
    if abs(float(se2.wrap(a_start[2] - b_start[2]))) > p.heading:
        return False
    ca, cb = _active(a_cmd), _active(b_cmd)
    if abs(len(ca) - len(cb)) > p.length_frames:
        return False
    n = min(len(ca), len(cb))
    return n == 0 or float(np.max(np.abs(ca[:n] - cb[:n]))) <= p.command


def cluster(trials: Sequence[TrialFrames], p: ClusterParams) -> list[int]:
    """Label pushes with configurations: each joins the first earlier cluster it matches.

    The first member of a cluster is its representative (it will become the sequence).
    Labels are 0, 1, … in order of first appearance.
    """
    reps: list[TrialFrames] = []
    labels: list[int] = []
    for t in trials:
        for k, r in enumerate(reps):
            if same_configuration(
                r.robot_in_object[0], r.command, t.robot_in_object[0], t.command, p
            ):
                labels.append(k)
                break
        else:
            reps.append(t)
            labels.append(len(reps) - 1)
    return labels
