"""The lattice handover of a stalled sequence-RRT: narrow passages with few sequences.

    .venv/bin/python benchmarks/bench_handover.py [--pairs 20] [--gaps 0.9 1.0] [--keep DIR]

A chair library of 7 configurations × 4 trials (``bench_plan.py``'s smallest, cached in
--keep), maps cut in two by a wall with one gap, starts left of it and goals right (the
queries of ``bench_plan.py --vs-ompl``'s narrow map), and the shipped maps' queries; each
query planned with the handover (``PlanParams.handover_nodes`` = 8 000) and without it (0:
the paper's planner alone), robot repositioning off. Prints per map the queries solved,
median and worst planning time and median pushes of each, and on how many queries both
gave the same plan (a query solved before the handover point must be unchanged).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_plan import narrow_passage, pairs, sized_library

from pushlog.io.maps import load_world
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def gap_queries(world: World, lib: Library, n: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Starts left of the wall, goals right of it, 4–11 m up (bench_plan's narrow queries)."""
    checker, fp = Checker(world.grid), Footprint.of(lib.object_footprint)
    rng = np.random.default_rng(0)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        a = np.array([rng.uniform(3, 6), rng.uniform(4, 11), rng.uniform(-math.pi, math.pi)])
        b = np.array([rng.uniform(9, 12), rng.uniform(4, 11), rng.uniform(-math.pi, math.pi)])
        if checker.free(fp, np.stack([a, b])).all():
            out.append((a, b))
    return out


def main() -> None:
    """Plan every query both ways and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=20)
    parser.add_argument("--gaps", type=float, nargs="+", default=[0.9, 1.0])
    parser.add_argument("--keep", type=Path, default=None)
    args = parser.parse_args()
    cache = args.keep or Path(tempfile.mkdtemp(prefix="pushlog-bench-"))
    cache.mkdir(parents=True, exist_ok=True)
    lib = sized_library(cache, 7)
    maps = [(f"gap {g:g} m", narrow_passage(g), None) for g in args.gaps]
    maps += [
        (name, load_world(MAPS / f"{name}.yaml"), name) for name in ("doorways", "cluttered_room")
    ]
    print(f"library: {len(lib.kept)} sequences; {args.pairs} queries per map")
    print(
        "map              handover: solved  median s  worst s  pushes |"
        " alone: solved  median s  worst s  pushes | same plan"
    )
    for label, world, shipped in maps:
        rng = np.random.default_rng(0)
        queries = (
            gap_queries(world, lib, args.pairs)
            if shipped is None
            else pairs(shipped, lib, args.pairs, rng)
        )
        rows = {}
        for way, params in (("handover", PlanParams()), ("alone", PlanParams(handover_nodes=0))):
            times, pushes, plans = [], [], []
            for k, (a, b) in enumerate(queries):
                t0 = time.perf_counter()
                r = plan(world, lib, a, b, params, seed=k, reposition=False)
                times.append(time.perf_counter() - t0)
                ok = r.status is Status.EXACT
                pushes += [len(r.steps)] if ok else []
                plans.append([s.sequence_id for s in r.steps] if ok else None)
            rows[way] = (len(pushes), statistics.median(times), max(times),
                         statistics.median(pushes) if pushes else float("nan"), plans)  # fmt: skip
        same = sum(x == y for x, y in zip(rows["handover"][4], rows["alone"][4], strict=True))
        h, a = rows["handover"], rows["alone"]
        print(
            f"{label:16s} {h[0]:6d}/{args.pairs:<3d} {h[1]:8.2f} {h[2]:8.2f} {h[3]:7.1f} |"
            f" {a[0]:6d}/{args.pairs:<3d} {a[1]:8.2f} {a[2]:8.2f} {a[3]:7.1f} |"
            f" {same}/{args.pairs}",
            flush=True,
        )


if __name__ == "__main__":
    main()
