"""The data pushlog ships inside the package: maps, bench suites, pipelines, object models.

The files live in ``pushlog/data/`` (installed with the wheel); a checkout shows them under
their familiar names too (``datasets/maps`` → ``pushlog/data/maps`` and so on, symlinks).
Commands take a shipped file by either name, from any directory:

- as a path that exists (``./my_map.yaml``, ``datasets/maps/small_room.yaml`` inside the
  checkout) — used as given;
- as a checkout path that does not exist here (``datasets/maps/small_room.yaml`` outside the
  checkout) — the shipped copy;
- as a ROS-style package URL, ``package://pushlog/maps/small_room.yaml``.

So every example in the README and in ``--help`` works after ``pip install pushlog``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Final

DATA: Final = Path(__file__).resolve().parent / "data"

#: checkout name → folder under :data:`DATA`
CHECKOUT_NAMES: Final = {
    "datasets/maps": "maps",
    "datasets/bench": "bench",
    "datasets/objects": "objects",
    "pipelines": "pipelines",
    "foxglove": "foxglove",
}
PACKAGE_URL: Final = "package://pushlog/"


def shipped(name: str) -> Path:
    """Return a shipped file by its name under ``pushlog/data`` (``maps/small_room.yaml``)."""
    return DATA / name


def resolve(path: Path | str) -> Path:
    """Return ``path`` if it exists, else its shipped copy if there is one, else ``path``.

    A path that names no file anywhere is returned unchanged, so that errors name the path
    the user gave.
    """
    text = str(path)
    if text.startswith(PACKAGE_URL):
        return DATA / text.removeprefix(PACKAGE_URL)
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    parts = p.parts
    for prefix, folder in CHECKOUT_NAMES.items():
        n = len(Path(prefix).parts)
        if parts[:n] == Path(prefix).parts and len(parts) > n:
            candidate = DATA / folder / Path(*parts[n:])
            if candidate.exists():
                return candidate
    return p


def catalogue() -> dict[str, list[str]]:
    """Return the shipped files by folder, as names for :func:`resolve` (checkout paths)."""
    back = {folder: prefix for prefix, folder in CHECKOUT_NAMES.items()}
    out: dict[str, list[str]] = {}
    for folder, prefix in sorted(back.items()):
        root = DATA / folder
        out[folder] = sorted(
            f"{prefix}/{f.relative_to(root).as_posix()}"
            for f in root.rglob("*")
            if f.is_file() and f.suffix in {".yaml", ".json", ".urdf", ".ply", ".pgm"}
        )
    return out
