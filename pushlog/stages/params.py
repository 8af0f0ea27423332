"""The reliability filter's parameters.

Apart from the statistics so that the command line reads their defaults without numpy
(``build-library``'s options are bound to these fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class ReliabilityParams:
    """The reliability filter: standard deviations compared with the goal tolerances.

    The paper calls its thresholds maximum *variances* but sets them to δmax = 0.2 m and
    ωmax = π/9 rad, the goal tolerances, which are lengths and angles; pushlog compares the
    standard deviations (√ of the variances) of x, y and θ with them.
    """

    max_std_xy: float = field(
        default=0.2, metadata={"help": "Reliability: largest std of final x and y, m."}
    )
    max_std_theta: float = field(
        default=math.pi / 9, metadata={"help": "Reliability: largest std of final heading, rad."}
    )
    min_trials: int = field(
        default=2, metadata={"help": "Fewest trials for a sequence to be judged."}
    )
    # a push whose mean moves the object less than this (m) and turns it less than this
    # (rad) is no move: its outcome is the floor's noise. Kept, the planner strung dozens of
    # such 2 cm "pushes" into a crawl (a trolley recording's sequence of mean 2 cm, σ 3 mm,
    # 40 times in a row in one plan), which executed did nothing (0–1 mm each time)
    min_motion_xy: float = field(
        default=0.05,
        metadata={
            "help": (
                "Reliability: a push whose mean moves the object less than this (m) and turns it "
                "less than --min-motion-theta is no move (its outcome is the floor's noise)."
            )
        },
    )
    min_motion_theta: float = field(
        default=math.radians(5.0),
        metadata={
            "help": (
                "Reliability: the turn (rad) below which a push that also moves the object less "
                "than --min-motion-xy is no move."
            )
        },
    )


@dataclass(frozen=True, slots=True)
class ResampleParams:
    """Grid rate, the longest pose gap interpolated over, and the command timeout.

    A grid stamp whose bracketing pose samples lie more than ``max_gap_s`` apart is marked
    invalid (a pose gap). Commands are held (zero-order) until the next one, and fall to zero
    ``command_timeout_s`` after the last one, as a base controller's cmd_vel watchdog does.
    """

    rate_hz: float = field(default=30.0, metadata={"help": "Resampling rate, Hz (at most 1000)."})
    max_gap_s: float = 0.25
    command_timeout_s: float = 0.5
