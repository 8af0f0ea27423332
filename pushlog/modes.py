"""The execution's modes and outcomes as string enums (no import: the command line reads them).

Each is a :class:`~enum.StrEnum`: a member equals its value, so the command line's choices,
the suite files and every artifact (JSON, CSV, the logs' event texts) carry the same words
as before, while the code tests members, not spellings.
"""

from __future__ import annotations

from enum import StrEnum


class Monitor(StrEnum):
    """The execution monitor's test of a push's outcome."""

    PREDICTIVE = "predictive"  # the prediction region of the sequence's n trials
    CHI2 = "chi2"  # the paper's fixed χ²₃(0.95) threshold


class ReplanGoal(StrEnum):
    """The goal tolerances of a replan."""

    STRICT = "strict"  # the execution's own δ and ω
    RELAXED = "relaxed"  # the paper's, grown with the distance still to go (Eqs. 8–9)
    AUTO = "auto"  # strict with exact observation, relaxed through a camera


class Planner(StrEnum):
    """Which planner makes the execution's plans."""

    PUSHLOG = "pushlog"  # the sequence-RRT with its achievability tests
    BASELINE = "baseline"  # the achievability-unaware planner (means only)


class Sensing(StrEnum):
    """How the robot sees the object."""

    IDEAL = "ideal"  # the simulator's pose
    TAGS = "tags"  # AprilTags in a camera image
    DEPTH = "depth"  # a depth camera's cloud registered to the object's model


class ReplanCause(StrEnum):
    """Why the execution replans."""

    DEVIATION = "deviation"  # the monitor flagged the push's outcome
    NOT_ACHIEVABLE = "not achievable"  # the next step failed its re-test from the rest pose
    UNREACHABLE = "unreachable"  # the robot cannot get to the next push's start
    PLAN_USED_UP = "plan used up"  # the plan's pushes are done, the goal not reached
    NO_MOTION = "no motion"  # the push left the object where it was


def choices(enum: type[StrEnum]) -> list[str]:
    """Return an enum's values, in order (for ``click.Choice`` and error messages)."""
    return [m.value for m in enum]
