"""The trial-log writer's output formats, apart from the writer (a light import for the CLI)."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path


class LogFormat(StrEnum):
    """Output formats of the trial-log writer."""

    MCAP = "mcap"
    ROS1 = "ros1"
    ROS2 = "ros2"


def format_for_path(path: Path) -> LogFormat:
    """Guess the output format from a path: ``.mcap``, ``.bag``, otherwise a ROS 2 bag dir."""
    if path.suffix == ".mcap":
        return LogFormat.MCAP
    if path.suffix == ".bag":
        return LogFormat.ROS1
    return LogFormat.ROS2
