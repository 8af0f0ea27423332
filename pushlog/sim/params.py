"""The recorder's parameters and limits.

Apart from the recorder so that the command line reads their defaults without loading
pybullet or numpy (``record``'s options are bound to these fields).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final

from pushlog.errors import ConfigError
from pushlog.models import FLOORS, OBJECTS
from pushlog.modes import Sensing

APPROACH_SPEED: Final = 0.3
MAX_PUSH_S: Final = 60.0  # a push lasts 1–3 s in the paper; longer ones are a typo
MAX_SPEED: Final = 2.0  # m/s, the base's push speed
MAX_COUNT: Final = 10_000  # configurations or trials per configuration
MAX_TURN: Final = 3.0  # rad/s, the base's fastest turn while pushing
MAX_REACH: Final = 5.0  # m: a push starts next to the object, not across the room


@dataclass(frozen=True, slots=True)
class RecordParams:
    """Parameters of a recording; stored in the log's metadata."""

    object_name: str = field(default="chair", metadata={"help": "Object to push."})
    configs: int = field(
        default=7,
        metadata={"help": "Random push configurations m (m + demonstrations must be prime)."},
    )
    trials: int = field(default=5, metadata={"help": "Trials per configuration n."})
    seed: int = field(default=0, metadata={"help": "Seed of configurations and noise."})
    floor: str = field(default="hard", metadata={"help": "Floor: hard or carpet."})
    duration_range: tuple[float, float] = field(
        default=(1.0, 3.0), metadata={"help": "Push durations, seconds."}
    )
    speed: float = field(default=0.3, metadata={"help": "Push speed, m/s."})
    noise_xy: float = 0.01
    noise_yaw_deg: float = 1.0
    gap_range: tuple[float, float] = (0.03, 0.08)
    session: int = 0  # of `record --sessions N`: same configurations, own noise
    sensing: str = field(  # ideal: true poses; tags: localization + fiducials (sensing.py)
        default=Sensing.IDEAL,
        metadata={
            "help": (
                "ideal: true poses on tf; tags: noisy localization and fiducial detections from "
                "the robot's camera; depth: noisy localization and the camera's point clouds "
                "(PointCloud2, 3 Hz); ground truth on /ground_truth/* (README, 'From a real "
                "robot')."
            )
        },
    )
    # configurations in mirrored pairs: each drawn one and its mirror across the object's
    # x axis (for objects symmetric about it), so that every push that drifts one way has a
    # recorded twin that drifts the other — an object resting along a wall can then be
    # pushed off it from the free side whichever side the wall is on
    mirror: bool = field(
        default=False,
        metadata={
            "help": (
                "Draw the configurations in mirrored pairs (each and its mirror across the "
                "object's x axis): pushes that drift either way, for objects parked along walls."
            )
        },
    )

    def validate(self) -> None:
        """Check the parameters; raise a one-line error with the fix."""
        if self.object_name not in OBJECTS:
            raise ConfigError(
                "--object", f"unknown object {self.object_name!r}", f"use one of {sorted(OBJECTS)}"
            )
        if self.floor not in FLOORS:
            raise ConfigError(
                "--floor", f"unknown floor {self.floor!r}", f"use one of {sorted(FLOORS)}"
            )
        lo, hi = self.duration_range
        if not (0 < lo <= hi <= MAX_PUSH_S):
            raise ConfigError(
                "--duration-range",
                f"bad range {lo}..{hi} s",
                f"give 0 < MIN <= MAX <= {MAX_PUSH_S:.0f}, e.g. 1 3",
            )
        if not (0 < self.speed <= MAX_SPEED):
            raise ConfigError(
                "--speed", f"{self.speed} m/s is out of range", f"give 0 < speed <= {MAX_SPEED}"
            )
        if not (1 <= self.trials <= MAX_COUNT and 0 <= self.configs <= MAX_COUNT):
            raise ConfigError(
                "--trials/--configs",
                f"{self.configs} configurations × {self.trials} trials is out of range",
                f"give at most {MAX_COUNT} of each, e.g. --configs 7 --trials 5",
            )
        if not (0 <= self.noise_xy < math.inf and 0 <= self.noise_yaw_deg < math.inf):
            raise ConfigError("--noise", "noise must be >= 0", "pass e.g. --noise 0.01 1.0")
        from pushlog.sim.sensing import SensingParams  # noqa: PLC0415 - numpy, only to check

        SensingParams(self.sensing).validate()
        if self.mirror and not OBJECTS[self.object_name].mirror_symmetric():
            raise ConfigError(
                "--mirror",
                f"the {self.object_name} is not symmetric about its x axis",
                "record it without --mirror",
            )
