"""The applications' parameters that commands bind their options to.

Apart from the applications so that the command line reads their defaults without numpy
(``evaluate``'s options are bound to these fields).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pushlog.planning.params import PlanParams


@dataclass(frozen=True, slots=True)
class EvaluateParams:
    """The proficiency evaluation's design (defaults: the paper's)."""

    goals: int = field(default=20, metadata={"help": "Random collision-free goals per batch."})
    attempts: int = field(default=10, metadata={"help": "Planning attempts per goal."})
    target_share: float = field(
        default=0.9, metadata={"help": "Stop adding batches once this share of goals is reached."}
    )
    seed: int = field(default=0, metadata={"help": "Seed of start and goals."})
    # a safety net only (None: none); the node cap decides
    time_limit_s: float | None = field(
        default=120.0,
        metadata={
            "help": (
                "Safety net, seconds per planning attempt (the node cap decides; never reached "
                "normally)."
            )
        },
    )
    node_cap: int = PlanParams().node_cap  # the planner's own
