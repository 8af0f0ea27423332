"""Trajectories as TUM text files, the format evo, the TUM RGB-D tools and others read.

One line per pose: ``timestamp tx ty tz qx qy qz qw`` (seconds, metres, a unit quaternion),
space-separated; planar poses get z = 0 and a rotation about z. Written by hand: the format
is eight numbers a line and the tools that read it (evo) are heavy to install for that.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from pushlog.io.atomic import atomic_path


def tum_lines(t_ns: npt.ArrayLike, poses: npt.ArrayLike) -> list[str]:
    """Return the TUM lines of stamped planar poses ``(x, y, theta)`` (N, 3)."""
    t = np.asarray(t_ns, dtype=np.int64)
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    lines = []
    for ti, (x, y, th) in zip(t, p, strict=True):
        sec, ns = divmod(int(ti), 1_000_000_000)
        qz, qw = math.sin(th / 2.0), math.cos(th / 2.0)
        # shortest round-trip decimals: the values read back are the values written
        lines.append(f"{sec}.{ns:09d} {float(x)!r} {float(y)!r} 0 0 0 {qz!r} {qw!r}")
    return lines


@dataclass(frozen=True, slots=True)
class Track:
    """One trajectory to export: its file name, stamps and planar poses."""

    name: str
    t_ns: npt.NDArray[np.int64]
    poses: npt.NDArray[np.float64]


def write_tum_dir(out: Path, tracks: Sequence[Track], *, overwrite: bool = False) -> list[Path]:
    """Write each track as ``OUT/NAME.tum`` (the directory atomically); return the files."""
    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        for track in tracks:
            lines = tum_lines(track.t_ns, track.poses)
            (tmp / f"{track.name}.tum").write_text("\n".join(lines) + ("\n" if lines else ""))
    return [out / f"{t.name}.tum" for t in tracks]
