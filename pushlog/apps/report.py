"""Inspecting a library: ``library show``, ``library export`` and ``library plot``.

The plot is the paper's Fig. 2(b).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from pushlog.geometry import se2
from pushlog.io.atomic import OutputPathError, atomic_path
from pushlog.io.store.library import FORMAT_VERSION, describe
from pushlog.planning.world import World
from pushlog.types.library import Library, LibrarySequence

EXPORT_FORMAT_VERSION = 1


def show_rows(lib: Library) -> list[dict[str, Any]]:
    """Return one summary row per sequence (id, batch, trials, mean, stds, kept, why)."""
    rows = []
    for s in lib.sequences:
        std = s.stats.std if s.stats.n >= 2 else np.full(3, np.nan)
        rows.append(
            {
                "id": s.sequence_id,
                "batch": s.batch,
                "trials": s.stats.n,
                "outliers": s.outliers,
                "executed": sum(t.origin == "executed" for t in s.trials),
                "mean": [round(float(v), 4) for v in s.stats.mean],
                "std": [None if math.isnan(v) else round(float(v), 4) for v in std],
                "kept": s.kept,
                "reason": s.reason,
                "duration_s": round(float(s.sequence.t_ns[-1]) / 1e9, 3),
            }
        )
    return rows


def export(lib: Library) -> dict[str, Any]:
    """Return the library's public interchange form (schema in the README)."""
    seqs = []
    for s in lib.sequences:
        q = s.sequence
        k = q.keyframes
        cov = s.stats.covariance
        seqs.append(
            {
                "id": s.sequence_id,
                "batch": s.batch,
                "kept": s.kept,
                "reason": s.reason,
                "n": s.stats.n,
                "mean": s.stats.mean.tolist(),
                "covariance": None if s.stats.n < 2 else cov.tolist(),
                "m2": s.stats.m2.tolist(),
                "keyframes": {
                    "index": k.tolist(),
                    "t_rel_s": (q.t_ns[k] / 1e9).tolist(),
                    "object_in_start": q.object_in_start[k].tolist(),
                    "robot_in_object": q.robot_in_object[k].tolist(),
                },
                "commands": {
                    "rate_hz": round(1e9 / float(np.median(np.diff(q.t_ns)))) if len(q) > 1 else 30,
                    "t_rel_s": (q.t_ns / 1e9).tolist(),
                    "values": q.command.tolist(),
                },
                "source": {
                    "log": s.source_log,
                    "configuration": s.source_configuration,
                    "trial": s.source_trial,
                },
                "trials": [
                    {
                        "log": t.log,
                        "trial": t.log_trial,
                        "final": list(t.final),
                        "used": t.used,
                        "reason": t.reason,
                        "origin": t.origin,
                    }
                    for t in s.trials
                ],
            }
        )
    return {
        "export_format_version": EXPORT_FORMAT_VERSION,
        "library_format_version": FORMAT_VERSION,
        **describe(lib),
        "sequences": seqs,
    }


def _draw_sequence(ax: Any, s: LibrarySequence, mpl: Any) -> None:  # noqa: ANN401 - matplotlib
    """Draw one sequence: robot start and path, object path, mean, 3σ ellipse, ids."""
    q = s.sequence
    alpha, ls = (1.0, "-") if s.kept else (0.35, "--")
    # ℘O₁ is the identity, so the robot's start pose in S is ℘R₁
    robot0 = se2.compose(q.object_in_start[0], q.robot_in_object[0])
    ax.add_patch(mpl.patches.Circle((robot0[0], robot0[1]), 0.05, color="#1f77b4", alpha=alpha))
    ax.arrow(
        robot0[0],
        robot0[1],
        0.12 * math.cos(robot0[2]),
        0.12 * math.sin(robot0[2]),
        width=0.008,
        color="#1f77b4",
        alpha=alpha,
    )
    ax.text(
        robot0[0] - 0.07,
        robot0[1] - 0.07,
        str(s.sequence_id),
        color="#1f77b4",
        fontsize=8,
        ha="center",
        va="center",
    )
    k = q.keyframes
    robot_path = se2.compose(q.object_in_start[k], q.robot_in_object[k])
    ax.plot(robot_path[:, 0], robot_path[:, 1], color="#1f77b4", lw=0.6, alpha=alpha, ls=ls)
    ax.plot(
        q.object_in_start[k, 0],
        q.object_in_start[k, 1],
        color="#2ca02c",
        lw=1.0,
        alpha=alpha,
        ls=ls,
    )
    mean = s.stats.mean
    ax.add_patch(
        mpl.patches.Rectangle(
            (mean[0] - 0.04, mean[1] - 0.04), 0.08, 0.08, color="#2ca02c", alpha=alpha
        )
    )
    ax.arrow(
        mean[0],
        mean[1],
        0.12 * math.cos(mean[2]),
        0.12 * math.sin(mean[2]),
        width=0.008,
        color="#bcbd22",
        alpha=alpha,
    )
    if s.stats.n >= 2:
        e = se2.covariance_ellipse(mean, s.stats.covariance, n=64)
        ax.plot(e[:, 0], e[:, 1], color="#d62728", lw=1.0, alpha=alpha, ls=ls)
    ax.text(mean[0], mean[1] + 0.08, str(s.sequence_id), color="#2ca02c", fontsize=8, ha="center")


FIGURE_FORMATS = (".png", ".svg", ".pdf")


def check_figure_path(out: Path) -> None:
    """Refuse a figure path whose suffix names no format pushlog draws.

    Raises:
        OutputPathError: naming the path and the formats.
    """
    if out.suffix.lower() not in FIGURE_FORMATS:
        raise OutputPathError(
            out,
            f"a figure needs the suffix of its format ({', '.join(FIGURE_FORMATS)}), "
            f"not {out.suffix or 'none'!r}; e.g. --out {out.name or 'figure'}.png",
        )


def plot(lib: Library, out: Path, *, show_dropped: bool = True, overwrite: bool = True) -> None:
    """Draw robot start poses, object trajectories, mean final poses with 3σ ellipses, ids.

    Raises:
        OutputPathError: if ``out`` names no figure format (:data:`FIGURE_FORMATS`).
        OutputExistsError: if ``out`` exists and not ``overwrite``.
    """
    import matplotlib as mpl  # noqa: PLC0415 - plotting is optional at import time

    mpl.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(9, 9), dpi=110)
    fp = np.vstack([lib.object_footprint, lib.object_footprint[:1]])
    ax.fill(fp[:, 0], fp[:, 1], color="#d62728", alpha=0.35, label=f"{lib.object_name} at S")
    for s in lib.sequences:
        if s.kept or show_dropped:
            _draw_sequence(ax, s, mpl)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.set_xlabel("x in S (m)")
    ax.set_ylabel("y in S (m)")
    kept = len(lib.kept)
    ax.set_title(
        f"{lib.object_name}: {len(lib.sequences)} sequences, {kept} reliable (solid), "
        f"{len(lib.sequences) - kept} dropped (faded)\nblue: robot start pose ℘R₁ and path; "
        "green: object path ℘O and mean final pose; red: 3σ ellipse",
        fontsize=9,
    )
    fig.tight_layout()
    check_figure_path(out)
    with atomic_path(out, overwrite=overwrite) as tmp:
        fig.savefig(tmp, format=out.suffix[1:].lower())
    plt.close(fig)


def draw_world(world: World, out: Path, title: str) -> None:
    """Draw a planning world top-down (obstacles in grey, parked objects in orange) to a PNG."""
    import matplotlib as mpl  # noqa: PLC0415 - plotting is optional at import time

    mpl.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, ax = plt.subplots(figsize=(7, 7 * world.height / world.width), dpi=110)
    n_scene = len(world.obstacles) - len(world.objects)
    for k, poly in enumerate(world.obstacles):
        xy = np.asarray(poly.exterior.coords)
        parked = k >= n_scene
        ax.fill(xy[:, 0], xy[:, 1], color="#ff7f0e" if parked else "#555555", alpha=0.8)
        if not parked:
            c = poly.representative_point()
            ax.annotate(str(k), (c.x, c.y), color="white", fontsize=7, ha="center", va="center")
    x0, y0, x1, y1 = world.bounds
    ax.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="black", lw=2)
    ax.set_aspect("equal")
    ax.set_xlim(x0 - 0.2, x1 + 0.2)
    ax.set_ylim(y0 - 0.2, y1 + 0.2)
    ax.grid(True, lw=0.3)
    ax.set_xlabel("x (m, map frame)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{title}: obstacles numbered as in collision logs; parked objects orange")
    fig.tight_layout()
    fig.savefig(out, format="png")
    plt.close(fig)
