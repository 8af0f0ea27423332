"""What a plan will take to execute, predicted in the planner's own model of pushing.

:func:`predict_execution` runs the execution policy (:func:`~pushlog.execution.policy.
execute_policy`: approach, push, monitor, learn, replan) many times with a
:class:`ModelRobot`, whose pushes land where the sequence's *recorded trials* landed — one
of them, drawn at random for each push (a bootstrap of the recording, heavy tails and
two-cluster casters included, not its Gaussian summary). From the runs: the probability to
place the object within the goal's tolerances, and the pushes an execution takes.

The model knows no physics beyond the recording: a drawn outcome that would put the object
into an obstacle stops it at the last free pose on the way (pushed against a wall, it does
not go through), and the robot's approach is teleported along its planned path. What it
leaves out (contact dynamics, a push that does not reproduce its recording from where the
object rests) is what the bench's calibration against pybullet measures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from pushlog.execution.params import ExecuteParams
from pushlog.execution.policy import approach_planners, execute_policy
from pushlog.execution.robot import Contact
from pushlog.geometry import se2
from pushlog.modes import Sensing
from pushlog.planning.params import PlanParams
from pushlog.planning.robot import free_robot_start
from pushlog.planning.world import World
from pushlog.types import EventKind
from pushlog.types.library import Library, LibrarySequence
from pushlog.types.plan import Plan

FloatArray = npt.NDArray[np.float64]

PREDICT_SEED = 7877  # a prediction's runs are seeded [seed, this, run]


class ModelRobot:
    """A :class:`~pushlog.execution.robot.Robot` whose pushes replay recorded outcomes."""

    exact = True

    def __init__(
        self, world: World, lib: Library, obj: FloatArray, me: FloatArray, rng: np.random.Generator
    ) -> None:
        """Start with the object at ``obj`` and the robot at ``me``; draw from ``rng``."""
        self.world, self.lib, self.rng = world, lib, rng
        self.by_id = {q.sequence_id: q for q in lib.sequences}
        self.pushing: LibrarySequence | None = None  # the sequence of the push under way
        self.obj = np.asarray(obj, dtype=np.float64).copy()
        self.me = np.asarray(me, dtype=np.float64).copy()
        self.t = 0.0
        self.contacts: list[Contact] = []

    def pose(self) -> FloatArray:
        """Return the robot's pose."""
        return self.me.copy()

    def observe(self) -> FloatArray | None:
        """Return the object's pose."""
        return self.obj.copy()

    def expect(self, pose: FloatArray) -> None:
        """Ignore the prior (the model observes exactly)."""
        del pose

    def follow(self, path: FloatArray, speed: float) -> None:
        """Arrive at the path's end after its length at ``speed``."""
        p = np.asarray(path, dtype=np.float64)
        self.t += float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) / max(speed, 1e-3)
        self.me = p[-1].copy()

    def stop(self, seconds: float) -> None:
        """Stand still."""
        self.t += seconds

    def _outcome(self, q: LibrarySequence) -> FloatArray:
        finals = [t.final for t in q.trials if t.used]
        if finals:
            return np.asarray(finals[int(self.rng.integers(len(finals)))], dtype=np.float64)
        return self.rng.multivariate_normal(q.stats.mean, q.stats.covariance)

    def play(self, commands: FloatArray) -> None:
        """Move the object by one of the sequence's recorded outcomes, stopped by obstacles."""
        # the sequence its PUSH_START event named: mirrored twins play the same commands
        q = self.pushing
        if q is None:
            raise ValueError("play() without a push_start event naming its sequence")
        start = self.obj.copy()
        target = se2.compose(start, self._outcome(q))
        rest = start
        for f in np.linspace(0.1, 1.0, 10):
            delta = se2.relative(start, target) * f
            pose = se2.compose(start, delta)
            if self.world.clearance_of(self.lib.object_footprint, pose[None]) <= 0.0:
                self.contacts.append(Contact(self.t, "object", "obstacle", pose[0], pose[1]))
                break
            rest = pose
        self.obj = rest
        self.me = se2.compose(rest, q.sequence.robot_in_object[-1])
        self.t += len(commands) / 30.0

    def wait_at_rest(self) -> bool:
        """Return at once: the outcome is a rest pose."""
        self.t += 1.0
        return True

    def event(self, kind: int, step: int, detail: str = "", sequence: int = -1) -> None:
        """Note which sequence a push replays (its PUSH_START event); log nothing."""
        del step, detail
        if kind == EventKind.PUSH_START:
            self.pushing = self.by_id[sequence]

    def collisions(self) -> list[Contact]:
        """Return the pushes stopped by an obstacle."""
        return list(self.contacts)

    def elapsed_s(self) -> float:
        """Return the modelled time."""
        return self.t

    def true_object_pose(self) -> FloatArray | None:
        """Return the object's pose."""
        return self.obj.copy()

    def observation_cov(self) -> FloatArray:
        """Return no observation noise."""
        return np.zeros((3, 3))

    def goal_margin(self) -> tuple[float, float]:
        """Return no margin."""
        return (0.0, 0.0)

    def execution_std(self) -> tuple[float, float, float] | None:
        """Return None: pushes start where planned."""
        return None


@dataclass(frozen=True, slots=True)
class Prediction:
    """What executing a plan takes, over ``runs`` model executions."""

    runs: int
    placed: int
    p_place: float
    mean_pushes: float  # over every run
    mean_pushes_placed: float  # over the placed runs (NaN: none)
    p90_pushes: float
    mean_replans: float
    plan_pushes: int
    seed: int

    def to_json(self) -> dict[str, float | int]:
        """Return the prediction as plain numbers (plan files, ``--json``)."""
        return {
            "runs": self.runs,
            "placed": self.placed,
            "p_place": round(self.p_place, 4),
            "mean_pushes": round(self.mean_pushes, 3),
            "mean_pushes_placed": round(self.mean_pushes_placed, 3),
            "p90_pushes": round(self.p90_pushes, 3),
            "mean_replans": round(self.mean_replans, 3),
            "plan_pushes": self.plan_pushes,
            "seed": self.seed,
        }


def predict_execution(
    world: World,
    lib: Library,
    plan: Plan,
    params: ExecuteParams,
    plan_params: PlanParams,
    runs: int,
    seed: int = 0,
) -> Prediction:
    """Execute ``plan`` ``runs`` times in the recording's model; return what it took.

    Each run is seeded ``[seed, PREDICT_SEED, k]`` (its outcome draws and its replans):
    the same prediction on any machine.

    Raises:
        ValueError: on ``runs`` < 1 or a plan without steps.
    """
    if runs < 1 or not plan.steps:
        raise ValueError(f"cannot predict {runs} runs of a plan of {len(plan.steps)} steps")
    first = plan.steps[0]
    q0 = next(q for q in lib.sequences if q.sequence_id == first.sequence_id)
    # where the pybullet executor puts the robot: free, behind the first push or near it
    robots = approach_planners(world, lib)[-1]
    behind = free_robot_start(
        robots, plan.start, se2.compose(plan.start, q0.sequence.robot_in_object[0])
    )
    pushes: list[int] = []
    replans: list[int] = []
    success: list[bool] = []
    for k in range(runs):
        rng = np.random.default_rng([seed, PREDICT_SEED, k])
        robot = ModelRobot(world, lib, plan.start, behind, rng)
        run_seed = int(rng.integers(2**31))
        result = execute_policy(
            robot,
            world,
            lib,
            plan.start,
            plan.goal,
            plan,
            replace(params, sensing=Sensing.IDEAL),
            plan_params,
            run_seed,
        )
        pushes.append(result.pushes)
        replans.append(result.replans)
        success.append(result.success)
    placed = [p for p, ok in zip(pushes, success, strict=True) if ok]
    return Prediction(
        runs,
        len(placed),
        len(placed) / runs,
        float(np.mean(pushes)),
        float(np.mean(placed)) if placed else math.nan,
        float(np.quantile(pushes, 0.9)),
        float(np.mean(replans)),
        len(plan.steps),
        seed,
    )
