"""The execution's parameters: limits, tests, replanning.

Apart from the policy so that the command line reads their defaults without loading the
planner (its options are bound to these fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from pushlog.errors import ConfigError
from pushlog.modes import Monitor, Planner, ReplanGoal, Sensing, choices

# the 95 % quantile of χ² with 3 dof, scipy.stats.chi2.ppf(0.95, 3) (written out: scipy.stats
# takes a second to import; tests/test_execution.py checks it against scipy)
CHI2_3_95 = 7.814727903251179


@dataclass(frozen=True, slots=True)
class ExecuteParams:
    """Limits and tests of an execution."""

    monitor: Monitor = field(
        default=Monitor.PREDICTIVE,
        metadata={
            "help": (
                "Deviation test after each push: the 95 % prediction region of the sequence's n "
                "trials (Hotelling T²; 25.6 at n = 8), or the paper's fixed χ²₃ = 7.81."
            )
        },
    )  # or CHI2: the paper's fixed χ²₃(0.95) threshold
    chi2: float = CHI2_3_95  # the threshold of monitor="chi2"
    delta: float = 0.2
    omega: float = math.pi / 9
    # the closed loop's plans may end this fraction of δ and ω inside the goal (1: the
    # paper's, at the tolerance's edge), while the object counts as placed anywhere within
    # δ and ω. 0.5 placed 10 of the 14 tasks that 1 did not on datasets/bench/user-fresh.yaml
    # (whose failures it was built on), but on three suites it was not built on (user-fresh2,
    # a denser one, the generalization suite's first 4 tasks; 252 runs) it placed 0 more
    # and 2 fewer, at 0.6-1.3 more pushes a run: not the default until it is shown there
    aim: float = field(
        default=1.0,
        metadata={
            "help": (
                "Plans and replans end within this fraction of the goal's tolerances (1: at "
                "their edge, the paper's); the object counts as placed within the whole."
            )
        },
    )
    max_pushes: int = field(default=60, metadata={"help": "Stop after this many pushes."})
    max_replans: int = field(default=20, metadata={"help": "Stop after this many replans."})
    max_sim_s: float = field(
        default=1800.0, metadata={"help": "Stop after this much simulated time, s."}
    )
    floor: str = field(default="hard", metadata={"help": "Floor of the simulated world."})
    approach_speed: float = 0.3
    plan_tries: int = 8  # replans keep the shortest of this many plans
    planner: Planner = Planner.PUSHLOG  # or BASELINE: the achievability-unaware planner
    sensing: Sensing = field(  # or TAGS / DEPTH: the robot sees through its camera
        default=Sensing.IDEAL,
        metadata={
            "help": (
                "How the robot sees the object: the simulator's pose, its camera's tag "
                "detections, or its depth camera's cloud registered with the object's model "
                "(open3d ICP); tags and depth see through its noisy localization."
            )
        },
    )
    # the goal tolerances of a replan: "strict", the execution's own δ and ω (less the
    # camera's goal margin: a replan's plan ends where the robot stops), or "relaxed", the
    # paper's, grown with the distance still to go (Eqs. 8–9); "auto": strict with exact
    # observation, relaxed through a camera (the previous default). Strict measured on the
    # generalization suite (144 tasks, exact observation): the same share placed, 0.49
    # fewer replans and 0.65 fewer pushes a run, planning time halved; through a camera on
    # the shipped suite's scenes (64 runs each): depth 100 % either way, 2.41 replans
    # against 2.75; tags 98 % against 94 % (3 tasks placed only strict, none only relaxed)
    replan_goal: ReplanGoal = field(
        default=ReplanGoal.STRICT,
        metadata={
            "help": (
                "Goal tolerances of a replan: strict, the goal's own 0.2 m and π/9 (less a "
                "camera's goal margin: a replan's plan ends where the robot stops), or relaxed, "
                "the paper's, grown with the distance still to go; auto: strict with --sensing "
                "ideal, relaxed through a camera."
            )
        },
    )
    # a replan from within this distance (m) and turn (rad) of where a push failed — it left
    # the object short of where the plan needed it — plans without that push: replaying it
    # from the same rest pose does the same (a nudge that did not move the object, pushed
    # 10–19 times in a row until the replan limit, was most failed runs of the bench on
    # libraries recorded with other seeds)
    repeat_distance: float = 0.05
    repeat_turn: float = math.radians(5.0)
    max_repeats: int = 3  # how often a failed push is tried again when nothing else is
    # each executed push (at rest, no contact with an obstacle) is a trial of its sequence:
    # merged into the run's working copy of the library (build-library --update's rule), so
    # the rest of the run plans and monitors with what the pushes did here
    learn: bool = field(
        default=True,
        metadata={
            "help": (
                "Merge each executed push (at rest, no contact) into the run's working copy of the"
                " library, so that the rest of the run plans and monitors with what it did here."
            )
        },
    )

    def __post_init__(self) -> None:
        """Hold the modes as their enums (a suite or a Python caller may pass the words).

        Raises:
            ConfigError: on a word that is not one of a mode's values, or an aim outside
                (0, 1].
        """
        if not 0.0 < self.aim <= 1.0:  # also NaN
            raise ConfigError(
                "--aim", f"aim {self.aim!r} is not a fraction in (0, 1]", "e.g. --aim 0.5"
            )
        for name, enum in _MODES:
            value = getattr(self, name)
            if not isinstance(value, enum):
                try:
                    object.__setattr__(self, name, enum(value))
                except ValueError:
                    raise ConfigError(
                        f"--{name.replace('_', '-')}",
                        f"{name} {value!r} is not one of {choices(enum)}",
                        "use one of those",
                    ) from None


_MODES: tuple[tuple[str, type[StrEnum]], ...] = (
    ("monitor", Monitor),
    ("planner", Planner),
    ("sensing", Sensing),
    ("replan_goal", ReplanGoal),
)
