"""Push configurations: initiation poses around the object, durations, demonstrations.

The recorder's parameters (:class:`RecordParams`) and the m configurations it draws
(docs/method.md, "Learning").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt
import shapely
from shapely.affinity import affine_transform

from pushlog.errors import ConfigError
from pushlog.geometry import se2
from pushlog.limits import parse_yaml, read_capped
from pushlog.models import FLOORS, OBJECTS, ROBOT, ObjectModel
from pushlog.sim.sensing import SensingParams
from pushlog.sim.ticks import (
    LOG_RATE_HZ,
)

FloatArray = npt.NDArray[np.float64]


APPROACH_SPEED: Final = 0.3
MAX_PUSH_S: Final = 60.0  # a push lasts 1–3 s in the paper; longer ones are a typo
MAX_SPEED: Final = 2.0  # m/s, the base's push speed
MAX_COUNT: Final = 10_000  # configurations or trials per configuration
MAX_TURN: Final = 3.0  # rad/s, the base's fastest turn while pushing
MAX_REACH: Final = 5.0  # m: a push starts next to the object, not across the room


def _number(value: object) -> float:
    """Return a YAML value as a float; booleans and huge integers are not push numbers.

    Raises:
        TypeError: for a boolean or a non-number (a string is parsed as float() does).
        ValueError: for text that is not a number, or an integer too large for a float.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise TypeError(f"{value!r:.40} is not a number")
    try:
        return float(value)
    except OverflowError as err:
        raise ValueError(f"{value!r:.40} is too large") from err


def _in_reach(pose: tuple[float, ...]) -> bool:
    return (
        len(pose) == 3
        and all(math.isfinite(v) for v in pose)
        and math.hypot(pose[0], pose[1]) <= MAX_REACH
        and abs(pose[2]) <= 2 * math.pi
    )


@dataclass(frozen=True, slots=True)
class PushConfiguration:
    """A push configuration ς: where the robot starts relative to the object and what it does.

    ``commands`` (N, 3) body-frame (vx, vy, ω) at 30 Hz, generated on the first trial.
    """

    config_id: int
    robot_in_object: tuple[float, float, float]
    duration_s: float
    speed: float
    demonstration: bool = False
    commands: tuple[tuple[float, float, float], ...] = ()

    def command_profile(self) -> FloatArray:
        """Return the commands (N, 3): given ones, else a straight push with 0.2 s ramps."""
        if self.commands:
            return np.array(self.commands, dtype=np.float64)
        n = max(1, round(self.duration_s * LOG_RATE_HZ))
        ramp = max(1, round(0.2 * LOG_RATE_HZ))
        k = np.arange(n)
        scale = np.minimum(1.0, np.minimum((k + 1) / ramp, (n - k) / ramp))
        out = np.zeros((n, 3))
        out[:, 0] = self.speed * scale
        return out


@dataclass(frozen=True, slots=True)
class RecordParams:
    """Parameters of a recording; stored in the log's metadata."""

    object_name: str = "chair"
    configs: int = 7
    trials: int = 5
    seed: int = 0
    floor: str = "hard"
    duration_range: tuple[float, float] = (1.0, 3.0)
    speed: float = 0.3
    noise_xy: float = 0.01
    noise_yaw_deg: float = 1.0
    gap_range: tuple[float, float] = (0.03, 0.08)
    session: int = 0  # of `record --sessions N`: same configurations, own noise
    sensing: str = "ideal"  # ideal: true poses; tags: localization + fiducials (sensing.py)
    # configurations in mirrored pairs: each drawn one and its mirror across the object's
    # x axis (for objects symmetric about it), so that every push that drifts one way has a
    # recorded twin that drifts the other — an object resting along a wall can then be
    # pushed off it from the free side whichever side the wall is on
    mirror: bool = False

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
        SensingParams(self.sensing).validate()
        if self.mirror and not OBJECTS[self.object_name].mirror_symmetric():
            raise ConfigError(
                "--mirror",
                f"the {self.object_name} is not symmetric about its x axis",
                "record it without --mirror",
            )


# ----------------------------------------------------------------------------------------
# Push configurations: pure functions of a seeded generator


def _polygon(points: Sequence[tuple[float, float]], pose: npt.ArrayLike) -> shapely.Polygon:
    p = np.asarray(pose, dtype=np.float64)
    c, s = math.cos(p[2]), math.sin(p[2])
    return affine_transform(shapely.Polygon(points), [c, -s, s, c, float(p[0]), float(p[1])])


def initiation_pose(
    model: ObjectModel, direction: float, heading_offset: float, lateral: float, gap: float
) -> FloatArray:
    """Return a robot pose facing the object from ``direction`` with ``gap`` metres clearance.

    The robot heads at ``direction + π + heading_offset``, its line of travel passes
    ``lateral`` metres beside the object's centre, and it stands where its footprint is
    ``gap`` metres from the object's footprint (bisection on the exact polygon distance).
    """
    heading = float(se2.wrap(direction + math.pi + heading_offset))
    fwd = np.array([math.cos(heading), math.sin(heading)])
    side = np.array([-fwd[1], fwd[0]])
    obj = shapely.Polygon(model.footprint)
    lo, hi = 0.0, 5.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        xy = -fwd * mid + side * lateral
        dist = _polygon(ROBOT.footprint, (xy[0], xy[1], heading)).distance(obj)
        if dist < gap:
            lo = mid
        else:
            hi = mid
    xy = -fwd * hi + side * lateral
    return np.array([xy[0], xy[1], heading])


def random_configurations(
    params: RecordParams, rng: np.random.Generator, count: int, first_id: int = 0
) -> list[PushConfiguration]:
    """Draw ``count`` random push configurations around the object.

    With ``params.mirror`` half as many are drawn, each followed by its mirror image across
    the object's x axis (robot pose (x, −y, −θ); the push itself is straight ahead).
    """
    model = OBJECTS[params.object_name]
    drawn = -(-count // 2) if params.mirror else count
    poses: list[tuple[tuple[float, float, float], float]] = []
    for _ in range(drawn):
        direction = float(rng.uniform(-math.pi, math.pi))
        heading_offset = float(rng.uniform(-math.radians(20), math.radians(20)))
        lateral = float(rng.uniform(-0.12, 0.12))
        gap = float(rng.uniform(*params.gap_range))
        duration = float(rng.uniform(*params.duration_range))
        pose = initiation_pose(model, direction, heading_offset, lateral, gap)
        x, y, th = (round(float(v), 6) for v in pose)
        poses.append(((x, y, th), duration))
        if params.mirror:
            poses.append(((x, -y, -th), duration))
    return [
        PushConfiguration(first_id + k, pose, round(duration, 3), params.speed)
        for k, (pose, duration) in enumerate(poses[:count])
    ]


def load_configurations(paths: Sequence[Path], first_id: int) -> list[PushConfiguration]:
    """Read ``record --commands`` files: demonstrations, or lists of push configurations.

    A list file (``pushlog library suggest`` writes one) is YAML
    ``{configurations: [{robot_in_object: [x, y, θ], duration_s: T, speed: v}, …]}``: each
    entry is a straight push of the recorder's kind from that start. Any other file is one
    demonstration (:func:`load_demonstration`). Ids follow in file order from ``first_id``.
    """
    out: list[PushConfiguration] = []
    for path in paths:
        listed = _listed(path, first_id + len(out))
        out.extend(
            listed if listed is not None else [load_demonstration(path, first_id + len(out))]
        )
    return out


def _listed(path: Path, first_id: int) -> list[PushConfiguration] | None:
    """Return a list file's configurations, or None if ``path`` is not a list file."""
    if path.suffix == ".csv":
        return None
    data = read_capped(path, "the configurations", "check the path")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(path, f"not UTF-8 text ({err})", "give a YAML file") from err
    doc: Any = parse_yaml(text, path, "the configurations", "fix the YAML")
    if not isinstance(doc, dict) or "configurations" not in doc:
        return None
    fix = "write {configurations: [{robot_in_object: [x, y, theta], duration_s: T, speed: v}]}"
    entries = doc["configurations"]
    if not isinstance(entries, list) or not entries:
        raise ConfigError(path, "'configurations' is not a non-empty list", fix)
    out = []
    for k, e in enumerate(entries):
        try:
            pose = tuple(_number(v) for v in e["robot_in_object"])
            duration, speed = _number(e["duration_s"]), _number(e["speed"])
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(path, f"configuration {k}: {type(err).__name__}: {err}", fix) from err
        if not _in_reach(pose) or not 0 < duration <= MAX_PUSH_S or not 0 < speed <= MAX_SPEED:
            raise ConfigError(
                path,
                f"configuration {k}: pose {pose}, {duration} s, {speed} m/s out of range",
                f"give robot_in_object within {MAX_REACH:.0f} m of the object, "
                f"0 < duration_s <= {MAX_PUSH_S:.0f}, 0 < speed <= {MAX_SPEED}",
            )
        out.append(PushConfiguration(first_id + k, (pose[0], pose[1], pose[2]), duration, speed))
    return out


def load_demonstration(path: Path, config_id: int) -> PushConfiguration:
    """Read a demonstration (joystick command profile) as a push configuration.

    YAML/JSON: ``{robot_in_object: [x, y, θ], commands: [[vx, vy, ω], ...]}`` at 30 Hz, or
    CSV with a header ``vx,vy,omega`` (the robot then starts straight behind the object).
    """
    data = read_capped(path, "the demonstration", "check the path")
    try:
        text = data.decode("utf-8")
        if path.suffix == ".csv":
            rows = [line.split(",") for line in text.strip().splitlines()]
            header = [h.strip() for h in rows[0]]
            idx = [header.index(h) for h in ("vx", "vy", "omega")]
            commands = [tuple(_number(r[i]) for i in idx) for r in rows[1:]]
            start = tuple(initiation_pose(OBJECTS["chair"], math.pi, 0.0, 0.0, 0.03))
        else:
            doc: Any = parse_yaml(text, path, "the demonstration", "fix the YAML")
            commands = [tuple(_number(v) for v in c) for c in doc["commands"]]
            start = tuple(_number(v) for v in doc["robot_in_object"])
    except (ValueError, KeyError, IndexError, TypeError, AttributeError, ConfigError) as err:
        raise ConfigError(
            path,
            f"not a demonstration ({type(err).__name__}: {err})",
            "write {robot_in_object: [x, y, theta], commands: [[vx, vy, omega], ...]} "
            "or a CSV with columns vx,vy,omega",
        ) from err
    if (
        not commands
        or any(len(c) != 3 or not all(math.isfinite(v) for v in c) for c in commands)
        or not _in_reach(start)
    ):
        raise ConfigError(
            path,
            f"needs a start pose of 3 numbers within {MAX_REACH:.0f} m of the object and "
            "finite (vx, vy, omega) rows",
            "fix the file",
        )
    fastest = max(math.hypot(c[0], c[1]) for c in commands)
    turn = max(abs(c[2]) for c in commands)
    if fastest > MAX_SPEED or turn > MAX_TURN or len(commands) > MAX_PUSH_S * LOG_RATE_HZ:
        raise ConfigError(
            path,
            f"commands beyond the robot: {fastest:.3g} m/s, {turn:.3g} rad/s, "
            f"{len(commands) / LOG_RATE_HZ:.3g} s",
            f"keep |v| <= {MAX_SPEED} m/s, |omega| <= {MAX_TURN} rad/s and at most "
            f"{MAX_PUSH_S:.0f} s of commands at {LOG_RATE_HZ:.0f} Hz",
        )
    return PushConfiguration(
        config_id,
        (start[0], start[1], start[2]),
        len(commands) / LOG_RATE_HZ,
        0.0,
        demonstration=True,
        commands=tuple((c[0], c[1], c[2]) for c in commands),
    )
