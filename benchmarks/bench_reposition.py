"""Robot repositioning benchmark: the raster search against OMPL, and whole plans with it.

    .venv/bin/python benchmarks/bench_reposition.py [--pairs 10] [--keep DIR]

The chair library of ``bench_plan.py`` (35 sequences, cached in --keep). On the four shipped
15 m maps and two generated scenes (office-0, doorways-0), --pairs start/goal pairs each:

1. the object-level plan (sequence-RRT, no repositioning), then every robot query it needs
   (from where the previous push leaves the robot to the next push's start, around the
   object at rest), answered twice: as pushlog plans them (raster A* on the robot's disk,
   the robot's (x, y, θ) lattice where that finds nothing, no OMPL) and by OMPL's
   RRTConnect alone — time per query, the shares the raster and the lattice answered, path
   lengths, failures;
2. the whole plan with repositioning (``plan(..., reposition=True)``), wall time per plan.

Prints medians and p90s per map; the target is a whole plan in ≤ 100 ms median. *raster%*,
*lattice%*: of the queries a straight move does not answer, the shares each answered.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_plan import library

from pushlog.geometry import se2
from pushlog.io.maps import load_world
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.robot import RobotPlanner, seed_ompl
from pushlog.planning.scenes import SceneSpec, generated_world
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


class OmplOnly(RobotPlanner):
    """The same planner with the raster search switched off: every query goes to OMPL."""

    def _grid_path(self, a: np.ndarray, b: np.ndarray, obj: object) -> None:  # type: ignore[override]
        del a, b, obj


def worlds() -> dict[str, World]:
    out = {n: load_world(MAPS / f"{n}.yaml") for n in ("empty_15x15", "random_rects", "doorways")}
    out["cluttered_room"] = load_world(MAPS / "cluttered_room.yaml")
    out["office-0"] = generated_world(SceneSpec("office", 0))
    out["doorways-0"] = generated_world(SceneSpec("doorways", 0))
    return out


def pairs(world: World, lib: Library, n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    checker = Checker(world.grid)
    fp = Footprint.of(lib.object_footprint)
    x0, y0, x1, y1 = world.bounds
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        a, b = (
            np.array([rng.uniform(x0 + 0.5, x1 - 0.5), rng.uniform(y0 + 0.5, y1 - 0.5),
                      rng.uniform(-math.pi, math.pi)])
            for _ in range(2)
        )  # fmt: skip
        if math.hypot(*(a[:2] - b[:2])) >= 4.0 and checker.free(fp, np.stack([a, b])).all():
            out.append((a, b))
    return out


def queries(
    lib: Library, world: World, a: np.ndarray, b: np.ndarray, seed: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Return the robot queries (from, to, object pose) of the object-level plan a → b."""
    r = plan(world, lib, a, b, PlanParams(), seed=seed, reposition=False)
    if r.status is not Status.EXACT:
        return []
    by_id = {q.sequence_id: q.sequence for q in lib.kept}
    out = []
    previous = None
    for step in r.steps:
        seq = by_id[step.sequence_id]
        kf = seq.keyframes
        robot_kf = se2.compose(seq.object_in_start[kf], seq.robot_in_object[kf])
        target = se2.compose(step.start, robot_kf[0])
        if previous is not None:
            out.append((previous, target, np.asarray(step.start)))
        previous = se2.compose(step.start, robot_kf[-1])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--pairs", type=int, default=10)
    ap.add_argument("--keep", type=Path, default=Path(tempfile.gettempdir()) / "pushlog-bench-plan")
    args = ap.parse_args()
    lib = library(args.keep)
    robot_fp = Footprint.of(lib.robot_footprint)
    print(f"library: {len(lib.sequences)} sequences, {len(lib.kept)} reliable")
    print(
        "map             queries  raster%  lattice%  ours ms (med/p90)  OMPL-only ms (med/p90)  "
        "path m ours/OMPL  failed o/O  pruned  whole plan ms (med/p90)"
    )
    for name, world in worlds().items():
        ours, ompl = (
            RobotPlanner(world, robot_fp, lib.object_footprint, ompl=False),  # the planner's
            OmplOnly(world, robot_fp, lib.object_footprint),
        )
        t_ours, t_ompl, len_ours, len_ompl, fail = [], [], [], [], [0, 0]
        plans_ms = []
        for k, (a, b) in enumerate(pairs(world, lib, args.pairs, 0)):
            for q_from, q_to, obj in queries(lib, world, a, b, k):
                for planner, times, lengths, slot in (
                    (ours, t_ours, len_ours, 0),
                    (ompl, t_ompl, len_ompl, 1),
                ):
                    seed_ompl(k)
                    t0 = time.perf_counter()
                    path = planner.path(q_from, q_to, obj)
                    times.append(1e3 * (time.perf_counter() - t0))
                    if path is None:
                        fail[slot] += 1
                    else:
                        lengths.append(float(np.hypot(*np.diff(path[:, :2], axis=0).T).sum()))
            t0 = time.perf_counter()
            plan(world, lib, a, b, PlanParams(), seed=k, reposition=True)
            plans_ms.append(1e3 * (time.perf_counter() - t0))
        n = len(t_ours)
        searched = ours.raster_queries + ours.lattice_queries + fail[0]
        raster = 100.0 * ours.raster_queries / max(searched, 1)
        lattice = 100.0 * ours.lattice_queries / max(searched, 1)
        print(
            f"{name:15s} {n:7d} {raster:7.0f}  {lattice:8.0f}  "
            f"{np.median(t_ours):8.1f} / {np.percentile(t_ours, 90):6.1f}"
            f"       {np.median(t_ompl):8.1f} / {np.percentile(t_ompl, 90):6.1f}"
            f"      {np.median(len_ours):5.2f} / {np.median(len_ompl):5.2f}"
            f"      {fail[0]:3d}/{fail[1]:<3d}   {ours.pruned_queries:5d}"
            f"   {np.median(plans_ms):7.0f} / {np.percentile(plans_ms, 90):6.0f}"
        )


if __name__ == "__main__":
    main()
