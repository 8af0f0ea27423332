"""Generate the sample logs in datasets/samples/ (deterministic; run `make samples`).

Each file holds the same scripted session (three pushes of a chair from three
configurations, see pushlog.apps.samples) in another format:

  chair_pushes.mcap           MCAP, ROS 2 profile (the canonical trial log)
  chair_pushes.bag            ROS 1 bag, LZ4 chunks
  chair_pushes_ros2/          ROS 2 bag directory, mcap storage
  chair_pushes_sqlite3/       ROS 2 bag directory, sqlite3 storage
  chair_pushes_foxglove.mcap  Foxglove protobuf FrameTransforms/PoseInFrame + JSON commands
  chair_joystick.bag          ROS 1 bag without trial events (a joystick session)
"""

from __future__ import annotations

import sys
from pathlib import Path

from pushlog.apps.samples import write_foxglove_protobuf, write_session

OUT = Path(__file__).resolve().parent / "samples"


def main() -> None:
    """Write every sample, replacing old ones."""
    OUT.mkdir(parents=True, exist_ok=True)
    write_session(OUT / "chair_pushes.mcap", overwrite=True)
    write_session(OUT / "chair_pushes.bag", overwrite=True)
    write_session(OUT / "chair_pushes_ros2", "ros2", overwrite=True)
    write_session(OUT / "chair_pushes_sqlite3", "ros2", storage="sqlite3", overwrite=True)
    write_session(OUT / "chair_joystick.bag", overwrite=True, events=False, pose_topics=False)
    fox = OUT / "chair_pushes_foxglove.mcap"
    fox.unlink(missing_ok=True)
    write_foxglove_protobuf(fox)
    for p in sorted(OUT.iterdir()):
        print(p.relative_to(OUT.parent))


if __name__ == "__main__":
    sys.exit(main())
