"""One trial in a pybullet world: approach, push, rest, back off (``pushlog record``).

The world state between trials is a :class:`Snapshot`; what a trial logged, a
:class:`TrialRecord` (saved per trial, so that a recording can resume).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.models import APPROACH_DISTANCE
from pushlog.sim._pybullet import pb
from pushlog.sim.configurations import PushConfiguration
from pushlog.sim.params import APPROACH_SPEED, RecordParams
from pushlog.sim.ticks import (
    LOG_RATE_HZ,
    REST_TIMEOUT_S,
    Ticker,
)
from pushlog.sim.world import World
from pushlog.types import EventKind, TrialEvent

FloatArray = npt.NDArray[np.float64]


BACKOFF_DISTANCE: Final = 0.3


# ----------------------------------------------------------------------------------------
# One trial


@dataclass
class TrialRecord:
    """What one trial logged: ticks at 30 Hz and events. Saved per trial for --resume."""

    trial: int
    configuration: int
    t_ns: list[int] = field(default_factory=list)
    robot: list[list[float]] = field(default_factory=list)
    obj: list[list[float]] = field(default_factory=list)
    command: list[list[float]] = field(default_factory=list)
    events: list[TrialEvent] = field(default_factory=list)
    aborted: str = ""

    def to_json(self) -> dict[str, Any]:
        """Return the record as JSON-ready data."""
        d = asdict(self)
        d["events"] = [asdict(e) for e in self.events]
        return d

    @staticmethod
    def from_json(d: dict[str, Any]) -> TrialRecord:
        """Rebuild a record saved by :meth:`to_json`."""
        rec = TrialRecord(int(d["trial"]), int(d["configuration"]))
        rec.t_ns, rec.robot, rec.obj, rec.command = d["t_ns"], d["robot"], d["obj"], d["command"]
        rec.events = [TrialEvent(**e) for e in d["events"]]
        rec.aborted = d.get("aborted", "")
        return rec


@dataclass
class Snapshot:
    """The world at rest between trials: exactly what the next trial starts from."""

    t_ns: int
    object_position: list[float]
    object_orientation: list[float]
    joint_positions: list[float]
    robot: list[float]

    @staticmethod
    def take(world: World, t_ns: int) -> Snapshot:
        """Read the world's state."""
        c = world.cid
        pos, orn = pb.getBasePositionAndOrientation(world.object_id, physicsClientId=c)
        n = pb.getNumJoints(world.object_id, physicsClientId=c)
        joints = [pb.getJointState(world.object_id, j, physicsClientId=c)[0] for j in range(n)]
        return Snapshot(t_ns, list(pos), list(orn), joints, world.robot_pose().tolist())

    def restore(self, world: World) -> None:
        """Put the world into this state, at rest."""
        c = world.cid
        pb.resetBasePositionAndOrientation(
            world.object_id, self.object_position, self.object_orientation, physicsClientId=c
        )
        pb.resetBaseVelocity(world.object_id, (0, 0, 0), (0, 0, 0), physicsClientId=c)
        for j, q in enumerate(self.joint_positions):
            pb.resetJointState(world.object_id, j, q, 0.0, physicsClientId=c)
        world.place_robot(self.robot)


class _TrialRun:
    """Run one trial in a world, logging at 30 Hz."""

    def __init__(self, world: World, rec: TrialRecord, t_ns: int, object_name: str) -> None:
        self.world = world
        self.rec = rec
        self.name = object_name
        self.ticker = Ticker(world, rec, t_ns)
        self.tick = self.ticker.tick

    def event(self, kind: int, detail: str = "") -> None:
        self.rec.events.append(
            TrialEvent(
                self.ticker.t_ns, kind, self.name, self.rec.configuration, self.rec.trial, detail
            )
        )

    def drive(self, speed: float, distance: float) -> None:
        """Drive straight ``distance`` metres, slowing down over the last 5 cm to stop on it."""
        start = self.world.robot_pose()
        budget = round(abs(distance) / abs(speed) * LOG_RATE_HZ) + 3 * LOG_RATE_HZ
        for _ in range(budget):
            travelled = float(np.hypot(*(self.world.robot_pose()[:2] - start[:2])))
            remaining = abs(distance) - travelled
            if remaining <= 0.002:
                break
            v = math.copysign(min(abs(speed), max(0.03, 6.0 * remaining)), speed)
            self.tick((v, 0.0, 0.0))
        self.tick((0.0, 0.0, 0.0))

    def wait_at_rest(self) -> bool:
        return self.ticker.wait_at_rest()


def run_trial(
    world: World,
    config: PushConfiguration,
    commands: FloatArray,
    trial: int,
    t_ns: int,
    rng: np.random.Generator,
    params: RecordParams,
) -> TrialRecord:
    """Run one trial from the world's current state and return what it logged."""
    rec = TrialRecord(trial, config.config_id)
    run = _TrialRun(world, rec, t_ns, params.object_name)
    noise = np.array(
        [
            rng.normal(0.0, params.noise_xy),
            rng.normal(0.0, params.noise_xy),
            rng.normal(0.0, math.radians(params.noise_yaw_deg)),
        ]
    )
    start = se2.compose(se2.compose(world.object_pose(), np.array(config.robot_in_object)), noise)
    world.place_robot(se2.compose(start, np.array([-APPROACH_DISTANCE, 0.0, 0.0])))
    run.event(EventKind.TRIAL_START)
    run.tick((0.0, 0.0, 0.0))
    run.drive(APPROACH_SPEED, APPROACH_DISTANCE)
    for _ in range(round(0.5 * LOG_RATE_HZ)):
        run.tick((0.0, 0.0, 0.0))
    run.event(EventKind.PUSH_START)
    for cmd in commands:
        run.tick(cmd)
    run.tick((0.0, 0.0, 0.0))
    run.event(EventKind.PUSH_END)
    if not run.wait_at_rest():
        rec.aborted = f"object never came to rest within {REST_TIMEOUT_S:.0f} s"
        run.event(EventKind.TRIAL_ABORTED, rec.aborted)
        return rec
    run.event(EventKind.AT_REST)
    run.drive(-APPROACH_SPEED, BACKOFF_DISTANCE)
    run.event(EventKind.TRIAL_END)
    return rec
