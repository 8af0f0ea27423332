"""Regenerate ``pushlog/io/msg/ros1_definitions.json`` from an installed ROS 1.

Run with the Python that has ROS 1's message packages (Debian's ``python3-*-msgs``)::

    /usr/bin/python3 tools/ros1_definitions.py

ROS 1's rosbag compares the message definition a bag's connection header carries with the
installed class's full text, comments included (``rosbag check`` asks for a migration when
they differ, even with equal md5 sums). rosbags generates definitions without comments, so
pushlog ships each standard type's own text as ROS 1 distributes it and composes the full
text itself (:func:`pushlog.io.typestores.ros1_full_text`). This script collects those own
texts from the genpy classes: a class's ``_full_text`` is its own text followed by each
dependency's, each after a line of 80 ``=`` and ``MSG: package/Type``.

It is a maintainer's tool, not used at run time; it does not run in pushlog's virtualenv.
"""

from __future__ import annotations

import importlib
import inspect
import json
import sys
from pathlib import Path

PACKAGES = (
    "std_msgs",
    "geometry_msgs",
    "nav_msgs",
    "sensor_msgs",
    "tf2_msgs",
    "visualization_msgs",
)
SEPARATOR = "\n" + "=" * 80 + "\n"
OUT = Path(__file__).resolve().parents[1] / "pushlog" / "io" / "msg" / "ros1_definitions.json"


def own_texts(cls: type) -> dict[str, str]:
    """Return each type's own text in a genpy class's full text, by type name."""
    full: str = cls._full_text  # type: ignore[attr-defined]
    parts = full.split(SEPARATOR)
    texts = {cls._type: parts[0]}  # type: ignore[attr-defined]
    for part in parts[1:]:
        head, _, text = part.partition("\n")
        if not head.startswith("MSG: "):
            sys.exit(f"{cls._type}: unexpected part {head!r}")  # type: ignore[attr-defined]
        texts[head.removeprefix("MSG: ")] = text
    return texts


def main() -> None:
    """Collect the own texts of every type in :data:`PACKAGES` and write them to :data:`OUT`."""
    found: dict[str, str] = {}
    for package in PACKAGES:
        module = importlib.import_module(f"{package}.msg")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if not hasattr(cls, "_full_text"):
                continue
            for name, text in own_texts(cls).items():
                if found.setdefault(name, text) != text:
                    sys.exit(f"{name}: two different texts")
    OUT.write_text(json.dumps(dict(sorted(found.items())), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {OUT}: {len(found)} message types of {', '.join(PACKAGES)}")


if __name__ == "__main__":
    main()
