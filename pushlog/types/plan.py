"""A plan: the status of a planning attempt and its steps in the map frame."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog

FloatArray = npt.NDArray[np.float64]


class Status(Enum):
    """How planning ended; each has its own exit code in the CLI."""

    EXACT = "EXACT"
    NO_PLAN = "NO_PLAN"
    TIMEOUT = "TIMEOUT"
    INVALID_START = "INVALID_START"
    INVALID_GOAL = "INVALID_GOAL"


EXIT_CODES = {
    Status.EXACT: 0,
    Status.NO_PLAN: 3,
    Status.TIMEOUT: 4,
    Status.INVALID_START: 5,
    Status.INVALID_GOAL: 6,
}


@dataclass(frozen=True, slots=True)
class PlanStep:
    """One push of a plan, in the map frame."""

    index: int
    sequence_id: int
    start: FloatArray  # object rest pose X before the push
    expected: FloatArray  # X ⊕ μ
    covariance: FloatArray  # Σ rotated into the map: J Σ Jᵀ
    robot_start: FloatArray  # X ⊕ ℘R₁
    approach: FloatArray  # (P, 3) the robot's path to robot_start


@dataclass(frozen=True, slots=True)
class Plan:
    """A plan or the status of a failed attempt, with what made it."""

    status: Status
    steps: tuple[PlanStep, ...]
    start: FloatArray
    goal: FloatArray
    nodes: int
    iterations: int
    planning_time_s: float
    seed: int
    params: dict[str, Any] = field(default_factory=dict)
    message: str = ""
    tree_poses: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    tree_parent: npt.NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    # NO_PLAN because no sequence is achievable from any node of the tree: the start is hemmed
    # in (the execution then gets out by the escape push, not by planning again)
    hemmed_in: bool = False

    @property
    def approach_m(self) -> float:
        """Return the robot's total approach distance over the steps, m (x, y path length)."""
        return float(sum(np.hypot(*np.diff(s.approach[:, :2], axis=0).T).sum() for s in self.steps))

    def to_json(self) -> dict[str, Any]:
        """Return the plan summary of ``pushlog plan --json``."""
        return {
            "status": self.status.value,
            "message": self.message,
            "hemmed_in": self.hemmed_in,
            "pushes": len(self.steps),
            "approach_m": round(self.approach_m, 3),
            "improve": self.params.get("improve"),
            "prediction": self.params.get("prediction"),  # plan --predict N
            "library_gaps": self.params.get("library_gaps", []),
            "nodes": self.nodes,
            "iterations": self.iterations,
            "planning_time_s": round(self.planning_time_s, 6),
            "seed": self.seed,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "pushlog_version": pushlog.__version__,
            "steps": [
                {
                    "index": s.index,
                    "sequence_id": s.sequence_id,
                    "start": s.start.tolist(),
                    "expected": s.expected.tolist(),
                    "covariance": s.covariance.tolist(),
                    "robot_start": s.robot_start.tolist(),
                    "approach_waypoints": len(s.approach),
                }
                for s in self.steps
            ],
        }
