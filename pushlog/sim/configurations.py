"""Push configurations: initiation poses around the object, durations, demonstrations.

The recorder's parameters (:class:`RecordParams`) and the m configurations it draws
(docs/method.md, "Learning").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.affinity import affine_transform

from pushlog.errors import ConfigError
from pushlog.geometry import se2
from pushlog.limits import parse_yaml, read_capped
from pushlog.models import OBJECTS, ROBOT, ObjectModel
from pushlog.sim.params import (
    MAX_PUSH_S,
    MAX_REACH,
    MAX_SPEED,
    MAX_TURN,
    RecordParams,
)
from pushlog.sim.ticks import (
    LOG_RATE_HZ,
)

FloatArray = npt.NDArray[np.float64]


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
