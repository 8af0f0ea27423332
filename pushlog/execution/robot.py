"""The robot as the execution policy sees it: a small interface any driver can implement.

``pushlog.sim.executor.SimRobot`` implements it in pybullet. A real robot's driver
implements the same methods on top of its localization, perception and base controller
(for ROS: the robot's pose from ``/amcl_pose`` or tf, the object's from the fiducial or
point-cloud pipeline ``pushlog ingest`` uses, ``cmd_vel`` for :meth:`Robot.play`, a path
follower for :meth:`Robot.follow`), and runs :func:`pushlog.execution.policy.execute_policy`
unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Contact:
    """A contact with an obstacle that began: when, which body, what it hit and where."""

    t_s: float  # since the execution began
    body: str  # "robot" or "object"
    obstacle: str  # e.g. "wall", "obstacle 3", "parked chair 0"
    x: float  # the contact point in the map frame, m
    y: float


class Robot(Protocol):
    """What the execution policy asks of a robot. Poses are (x, y, θ) in the map frame."""

    @property
    def exact(self) -> bool:
        """Return whether :meth:`observe` returns the object's true pose (a simulator's)."""
        ...

    def pose(self) -> FloatArray:
        """Return the robot's own pose as it believes it to be (its localization)."""
        ...

    def observe(self) -> FloatArray | None:
        """Return the object's pose as seen now, at rest (None: it is not in view)."""
        ...

    def expect(self, pose: FloatArray) -> None:
        """Say where the object should be (a prior for perception that registers from one)."""
        ...

    def follow(self, path: FloatArray, speed: float) -> None:
        """Drive along a path (P, 3) at up to ``speed`` m/s and stop at its end."""
        ...

    def stop(self, seconds: float) -> None:
        """Stand still for ``seconds``."""
        ...

    def play(self, commands: FloatArray) -> None:
        """Replay a push's commands (N, 3), robot frame, at the log rate; then stop."""
        ...

    def wait_at_rest(self) -> bool:
        """Wait until the object rests; return False if it does not within the rest timeout."""
        ...

    def event(self, kind: int, step: int, detail: str = "", sequence: int = -1) -> None:
        """Record an event (``pushlog.types.EventKind``) of push ``step`` in the log.

        A push's events carry the library ``sequence`` it replays (so that the log's pushes
        are trials of their sequences); the plan's events (step -1) carry none.
        """
        ...

    def collisions(self) -> list[Contact]:
        """Return the contacts with obstacles that began so far (robot or object), in order."""
        ...

    def elapsed_s(self) -> float:
        """Return the time the execution has taken so far, s (simulated time in simulation)."""
        ...

    def true_object_pose(self) -> FloatArray | None:
        """Return the object's true pose where it is known (simulation), else None."""
        ...

    def observation_cov(self) -> FloatArray:
        """Return the covariance (3, 3) of an observation of the object at rest."""
        ...

    def goal_margin(self) -> tuple[float, float]:
        """Return how far inside the goal region (m, rad) an estimate must be to stop."""
        ...

    def execution_std(self) -> tuple[float, float, float] | None:
        """Return the σ (x, y, θ) by which pushes start off the planned pose (None: exactly)."""
        ...
