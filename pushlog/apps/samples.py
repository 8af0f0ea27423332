"""Synthetic pushing logs with known pushes, for samples, golden tests and benchmarks.

Not a physics model (that is ``pushlog record``): a kinematic script in which the robot
drives up to the object, stops, pushes it at a constant speed, stops commanding, and the
object coasts with a constant deceleration until it rests; then the robot backs off. Every
push's start, end and rest stamps are known exactly, which is what tests need.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.io import topics
from pushlog.io.foxglove import write_foxglove_session
from pushlog.io.messages import MarkerSpec
from pushlog.io.writer import LogFormat, TrialLogWriter, pushlog_metadata
from pushlog.types import EventKind, TrialEvent

FloatArray = npt.NDArray[np.float64]

RATE_HZ = 30
STEP_NS = 1_000_000_000 // RATE_HZ
T0_NS = 1_700_000_000_000_000_000  # 2023-11-14, a plausible wall-clock epoch

CHAIR_FOOTPRINT = ((0.32, 0.0), (0.1, 0.3), (-0.26, 0.19), (-0.26, -0.19), (0.1, -0.3))
ROBOT_FOOTPRINT = tuple(
    (0.25 * float(np.cos(a)), 0.25 * float(np.sin(a))) for a in np.linspace(0, 2 * np.pi, 13)[:-1]
)


@dataclass(frozen=True, slots=True)
class SyntheticPush:
    """One scripted push: where the robot starts relative to the object, speed, duration."""

    configuration: int
    robot_in_object: tuple[float, float, float] = (-0.9, 0.0, 0.0)
    speed: float = 0.4
    duration_s: float = 1.5
    turn_rate: float = 0.0  # object yaw rate while pushed (an off-centre push turns it)
    deceleration: float = 0.6  # m/s² while coasting
    stop_before_push: bool = True  # False: drive straight into contact at the push speed


@dataclass
class SyntheticTrack:
    """Stamped world poses and commands of a scripted session, plus its events."""

    t_ns: list[int] = field(default_factory=list)
    robot: list[npt.NDArray[np.float64]] = field(default_factory=list)
    obj: list[npt.NDArray[np.float64]] = field(default_factory=list)
    command: list[tuple[float, float, float]] = field(default_factory=list)
    events: list[TrialEvent] = field(default_factory=list)
    contact_index: list[int] = field(default_factory=list)  # first frame in contact, per push
    push_index: list[int] = field(default_factory=list)  # first frame of the push command
    rest_index: list[int] = field(default_factory=list)  # first frame at rest, per push


def _contact_x(p: SyntheticPush) -> float:
    return -0.55 if p.robot_in_object[0] < 0 else 0.55


def simulate(
    pushes: list[SyntheticPush],
    object_name: str = "chair",
    start: tuple[float, float, float] = (5.0, 5.0, 0.0),
) -> SyntheticTrack:
    """Script a session of pushes one after another; the object stays where it rests."""
    obj = np.array(start, dtype=np.float64)
    script = _Script(object_name, obj, se2.compose(obj, np.array(pushes[0].robot_in_object)))
    for trial, p in enumerate(pushes):
        script.trial(p, trial)
    return script.track


class _Script:
    """A scripted session: the robot's and the object's poses, emitted at the log's rate."""

    def __init__(self, object_name: str, obj: FloatArray, robot: FloatArray) -> None:
        self.track = SyntheticTrack()
        self.object_name, self.obj, self.robot = object_name, obj, robot
        self.t = T0_NS

    def emit(self, cmd: tuple[float, float, float], robot: FloatArray | None = None) -> None:
        """Log one sample: the robot (at ``robot`` if given), the object and the command."""
        self.track.t_ns.append(self.t)
        self.track.robot.append((self.robot if robot is None else robot).copy())
        self.track.obj.append(self.obj.copy())
        self.track.command.append(cmd)
        self.t += STEP_NS

    def event(self, kind: int, p: SyntheticPush, trial: int) -> None:
        """Log a trial event of push ``p`` now."""
        self.track.events.append(TrialEvent(self.t, kind, self.object_name, p.configuration, trial))

    def trial(self, p: SyntheticPush, trial: int) -> None:
        """Script one trial: reposition, approach, push, coast to rest, back off."""
        dt, track = 1.0 / RATE_HZ, self.track
        # reposition: teleport-free, the robot glides to the new start pose with zero command
        goal = se2.compose(self.obj, np.array(p.robot_in_object))
        for s in np.linspace(0.0, 1.0, 15):
            self.emit((0.0, 0.0, 0.0), se2.interpolate(self.robot, goal, s))
        self.robot = goal
        self.event(EventKind.TRIAL_START, p, trial)
        for _ in range(10):
            self.emit((0.0, 0.0, 0.0))
        self.approach(p, trial, dt)
        # push: robot and object move together
        if p.stop_before_push:
            self.event(EventKind.PUSH_START, p, trial)
        track.push_index.append(len(track.t_ns))
        grip = se2.relative(self.robot, self.obj)
        for _ in range(round(p.duration_s * RATE_HZ)):
            self.robot = se2.compose(self.robot, np.array([p.speed * dt, 0.0, p.turn_rate * dt]))
            self.obj = se2.compose(self.robot, grip)
            self.emit((p.speed, 0.0, p.turn_rate))
        self.event(EventKind.PUSH_END, p, trial)
        self.coast(p, dt)
        self.event(EventKind.AT_REST, p, trial)
        # back off
        for _ in range(20):
            self.robot = se2.compose(self.robot, np.array([-0.3 * dt, 0.0, 0.0]))
            self.emit((-0.3, 0.0, 0.0))
        self.emit((0.0, 0.0, 0.0))
        self.event(EventKind.TRIAL_END, p, trial)

    def approach(self, p: SyntheticPush, trial: int, dt: float) -> None:
        """Approach at 0.3 m/s until contact, then stop for 0.5 s (or drive straight in)."""
        approach = 0.3 if p.stop_before_push else p.speed
        rel = se2.relative(self.obj, self.robot)
        if not p.stop_before_push:
            self.event(EventKind.PUSH_START, p, trial)
        while rel[0] < _contact_x(p) - 1e-9:
            step = min(approach * dt, _contact_x(p) - rel[0])
            self.robot = se2.compose(self.robot, np.array([step, 0.0, 0.0]))
            self.emit((approach, 0.0, 0.0))
            rel = se2.relative(self.obj, self.robot)
        self.track.contact_index.append(len(self.track.t_ns))
        for _ in range(15 if p.stop_before_push else 0):
            self.emit((0.0, 0.0, 0.0))

    def coast(self, p: SyntheticPush, dt: float) -> None:
        """The robot stops, the object slides on and decelerates; it rests for 20 samples."""
        v = p.speed
        heading = se2.compose(self.robot, np.array([1.0, 0.0, 0.0]))[:2] - self.robot[:2]
        while v > 0:
            v = max(0.0, v - p.deceleration * dt)
            self.obj = self.obj + np.array([heading[0] * v * dt, heading[1] * v * dt, 0.0])
            self.emit((0.0, 0.0, 0.0))
        self.track.rest_index.append(len(self.track.t_ns))
        for _ in range(20):
            self.emit((0.0, 0.0, 0.0))


def default_pushes() -> list[SyntheticPush]:
    """Return three pushes from three configurations (straight, turning left, turning right)."""
    return [
        SyntheticPush(0, (-0.9, 0.0, 0.0), 0.4, 1.5, 0.0),
        SyntheticPush(1, (-0.9, 0.1, 0.0), 0.35, 2.0, 0.25),
        SyntheticPush(2, (-0.9, -0.1, 0.0), 0.3, 1.0, -0.3),
    ]


def write_session(
    path: Path,
    fmt: LogFormat | str | None = None,
    *,
    pushes: list[SyntheticPush] | None = None,
    object_name: str = "chair",
    storage: str = "mcap",
    overwrite: bool = False,
    events: bool = True,
    pose_topics: bool = True,
) -> SyntheticTrack:
    """Write a scripted session to ``path`` in the canonical topics; return its ground truth."""
    track = simulate(pushes or default_pushes(), object_name)
    ev = sorted(track.events, key=lambda e: e.t_ns) if events else []
    with TrialLogWriter(path, fmt, storage=storage, overwrite=overwrite) as log:
        log.set_metadata(
            "pushlog",
            pushlog_metadata(
                # the shipped samples' generator name (the module moved to pushlog.apps;
                # kept so that `make samples` writes them again byte for byte)
                {"generator": "pushlog.samples", "object": object_name, "rate_hz": RATE_HZ}
            ),
        )
        i_ev = 0
        for k, t in enumerate(track.t_ns):
            while i_ev < len(ev) and ev[i_ev].t_ns <= t:
                log.write_event(ev[i_ev])
                i_ev += 1
            log.write_tf(
                t,
                [
                    (topics.MAP_FRAME, topics.BASE_FRAME, track.robot[k]),
                    (topics.MAP_FRAME, object_name, track.obj[k]),
                ],
            )
            log.write_command(t, track.command[k])
            if pose_topics:
                log.write_pose(topics.ROBOT_POSE, t, track.robot[k])
                log.write_pose(topics.object_pose_topic(object_name), t, track.obj[k])
            if k % RATE_HZ == 0:
                log.write_markers(
                    t,
                    [
                        MarkerSpec(
                            "footprint", 0, object_name, CHAIR_FOOTPRINT, (1.0, 0.6, 0.1, 1.0)
                        ),
                        MarkerSpec(
                            "footprint", 1, topics.BASE_FRAME, ROBOT_FOOTPRINT, (0.2, 0.6, 1.0, 1.0)
                        ),
                    ],
                )
        for e in ev[i_ev:]:
            log.write_event(e)
    return track


def write_foxglove_protobuf(path: Path, object_name: str = "chair") -> SyntheticTrack:
    """Write a session as Foxglove protobuf (FrameTransforms, PoseInFrame) plus JSON commands.

    The command channel is JSON-encoded (``geometry_msgs/msg/Twist`` field names), as a web
    tool or a Foxglove SDK script writes it (``pushlog.io.foxglove``).
    """
    track = simulate(default_pushes(), object_name)
    write_foxglove_session(path, track.t_ns, track.robot, track.obj, track.command, object_name)
    return track
