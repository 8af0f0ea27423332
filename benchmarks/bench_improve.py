"""Plan length: the first solution, --improve, and the lattice reference (the fewest pushes).

    .venv/bin/python benchmarks/bench_improve.py [--pairs 15] [--budget 3000] [--keep DIR]

The chair library of ``bench_plan.py`` (35 sequences, cached in --keep). On the four shipped
15 m maps and one generated scene of each family (office, ward, doorways, corridor), --pairs
start/goal pairs 4–7 m apart (both free for the object), three plans each:

- *first*: ``pushlog plan`` as the paper's planner returns it (the sequence-RRT's first
  solution, robot repositioning included);
- *improve*: the same with ``--improve BUDGET`` (lattice nodes expanded after the first);
- *reference*: the lattice search alone, weight 1 on a fine lattice (5 cm, 5°), bounded by the
  improved plan, 300 000 nodes: the fewest pushes it finds (object level: the robot's
  reachability is not checked). Where it proves that nothing is shorter, the improved plan
  is the reference; a query where it neither finds nor proves is counted as *open* and its
  reference is the shortest found.

Prints per map the medians of pushes/reference for the first and the improved plans, whole-plan
times (repositioning included) and their ratio, and the robot's approach distance per plan.
Targets: improved ≤ 1.2 × reference (median) at ≤ 3 × the first solution's time.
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

from pushlog.io.maps import load_world
from pushlog.planning import lattice
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.index import build_index
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.scenes import SceneSpec, generated_world
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"
REFERENCE = PlanParams(lattice_cell=0.05, lattice_bins=72)


def worlds() -> dict[str, World]:
    out = {
        n: load_world(MAPS / f"{n}.yaml")
        for n in ("empty_15x15", "random_rects", "doorways", "cluttered_room")
    }
    for family in ("office", "ward", "doorways", "corridor"):
        out[f"{family}-0"] = generated_world(SceneSpec(family, 0))
    return out


def pairs(
    world: World, lib: Library, n: int, rng: np.random.Generator
) -> list[tuple[np.ndarray, np.ndarray]]:
    checker = Checker(world.grid)
    fp = Footprint.of(lib.object_footprint)
    x0, y0, x1, y1 = world.bounds
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        a, b = (
            np.array([rng.uniform(x0 + 0.5, x1 - 0.5), rng.uniform(y0 + 0.5, y1 - 0.5), th])
            for th in rng.uniform(-math.pi, math.pi, 2)
        )
        if 4.0 <= math.hypot(*(a[:2] - b[:2])) <= 7.0 and checker.free(fp, np.stack([a, b])).all():
            out.append((a, b))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--pairs", type=int, default=15)
    ap.add_argument("--budget", type=int, default=3000)
    ap.add_argument("--keep", type=Path, default=Path(tempfile.gettempdir()) / "pushlog-bench-plan")
    args = ap.parse_args()
    lib = library(args.keep)
    index = build_index(lib, 3.0)
    ob, rb = Footprint.of(lib.object_footprint), Footprint.of(lib.robot_footprint)
    print(f"library: {len(lib.kept)} reliable sequences; --improve {args.budget}")
    print(
        "map             solved  first/ref  improve/ref  open   first ms  improve ms "
        "(med / p90)  time ratio  approach m (first → improve)"
    )
    all_first, all_imp, all_ratio, all_t = [], [], [], []
    for name, world in worlds().items():
        rows: list[tuple[float, float, bool, float, float, float, float] | None] = []
        for seed, (a, b) in enumerate(pairs(world, lib, args.pairs, np.random.default_rng(0))):
            t0 = time.perf_counter()
            first = plan(world, lib, a, b, PlanParams(), seed)
            t_first = time.perf_counter() - t0
            if first.status is not Status.EXACT:
                rows.append(None)
                continue
            t0 = time.perf_counter()
            imp = plan(world, lib, a, b, PlanParams(improve=args.budget), seed)
            t_imp = time.perf_counter() - t0
            ref = lattice.search(
                world, ob, rb, index, a, b, REFERENCE, max_expansions=300_000, bound=len(imp.steps)
            )
            best = ref.pushes if ref.found else len(imp.steps)
            rows.append(
                (
                    len(first.steps) / best,
                    len(imp.steps) / best,
                    not (ref.found or ref.complete),
                    t_first,
                    t_imp,
                    first.approach_m,
                    imp.approach_m,
                )
            )
        done = [r for r in rows if r is not None]
        if not done:
            print(f"{name:15s} 0/{len(rows)}")
            continue
        col = np.array(done, dtype=float)
        all_first += col[:, 0].tolist()
        all_imp += col[:, 1].tolist()
        all_ratio += (col[:, 4] / col[:, 3]).tolist()
        all_t += col[:, 4].tolist()
        print(
            f"{name:15s} {len(done):3d}/{len(rows):<3d} {np.median(col[:, 0]):9.2f} "
            f"{np.median(col[:, 1]):12.2f} {int(col[:, 2].sum()):5d} "
            f"{np.median(col[:, 3]) * 1e3:10.0f} {np.median(col[:, 4]) * 1e3:8.0f} / "
            f"{np.percentile(col[:, 4], 90) * 1e3:<6.0f} "
            f"{np.median(col[:, 4] / col[:, 3]):11.2f}  "
            f"{np.median(col[:, 5]):6.1f} → {np.median(col[:, 6]):.1f}"
        )
    print(
        f"all maps: first/ref median {np.median(all_first):.2f}, improve/ref median "
        f"{np.median(all_imp):.2f} (p90 {np.percentile(all_imp, 90):.2f}), time ratio median "
        f"{np.median(all_ratio):.2f} (p90 {np.percentile(all_ratio, 90):.2f}); whole plan with "
        f"--improve {np.median(all_t) * 1e3:.0f} ms median, "
        f"p90 {np.percentile(all_t, 90) * 1e3:.0f} ms"
    )


if __name__ == "__main__":
    main()
