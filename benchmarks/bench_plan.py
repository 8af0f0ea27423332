"""Planner benchmark: success, planning time and pushes per map; side by side with OMPL.

    .venv/bin/python benchmarks/bench_plan.py [--pairs 20] [--keep DIR]
    .venv/bin/python benchmarks/bench_plan.py --vs-ompl [--sizes 7 31 61 127] [--pairs 15]

Builds a chair library of 35 sequences (5 recorded sessions of 7 configurations × 5 trials,
cached in --keep), then for each shipped 15 m × 15 m map plans 20 start/goal pairs at least
6 m apart (both free for the object), first solution of the sequence-RRT (robot
repositioning off, as in the reference figures; one extra pass with it on), and prints the
success rate, median and p90 planning time, and median pushes. Finally one query whose
goal is enclosed (unreachable) runs to the 33 750-node cap.

With --vs-ompl: chair libraries recorded with a prime number of configurations (7, 31, 61,
127; 4 trials each, cached in --keep), and on the same maps, sequences and queries pushlog's
object-level plan against OMPL's ``oc.RRT`` with goal bias (``ompl_control.py``: the same
achievability test as the propagator's edge check): per size and map solved queries, median
time (pushlog's whole in-process call against OMPL's ``solve()`` alone), median pushes on
the queries both solved and their ratios (pushlog's first solution, and with --improve 3000,
over OMPL's), OMPL's propagations and pushlog's tree nodes; a narrow passage (a wall across
the map with one 1 m gap, starts on one side, goals on the other) next to the shipped maps;
then the node-cap query per size.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.io.maps import load_world
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import Grid, World, scene_world
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.types.library import Library
from pushlog.types.plan import Status

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def _record(args: tuple[Path, int]) -> Path:
    out, seed = args
    if not out.exists():
        record(RecordParams(configs=7, trials=5, seed=100 + seed), out, LogFormat.MCAP)
    return out


def library(cache: Path) -> Library:
    cache.mkdir(parents=True, exist_ok=True)
    with ProcessPoolExecutor(max_workers=2) as pool:
        logs = list(pool.map(_record, [(cache / f"plan_lib_{k}.mcap", k) for k in range(5)]))
    return build_library(ingest(logs, TopicMap(), IngestParams()), BuildParams())


def pairs(
    world_name: str, lib: Library, n: int, rng: np.random.Generator
) -> list[tuple[np.ndarray, np.ndarray]]:
    world = load_world(MAPS / f"{world_name}.yaml")
    checker = Checker(world.grid)
    fp = Footprint.of(lib.object_footprint)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    while len(out) < n:
        a, b = (
            np.array([*rng.uniform(0.5, 14.5, 2), rng.uniform(-math.pi, math.pi)]) for _ in range(2)
        )
        if math.hypot(*(a[:2] - b[:2])) >= 6.0 and checker.free(fp, np.stack([a, b])).all():
            out.append((a, b))
    return out


def sized_library(cache: Path, configs: int) -> Library:
    """Return a chair library recorded with ``configs`` configurations × 4 trials."""
    log = cache / f"plan_size_{configs}.mcap"
    if not log.exists():
        record(RecordParams(configs=configs, trials=4, seed=700 + configs), log, LogFormat.MCAP)
    return build_library(ingest([log], TopicMap(), IngestParams()), BuildParams())


def _pocket() -> World:
    """Return a 15 m map whose goal pocket is free but unreachable (the node-cap query)."""
    enclosed = scene_world(
        {
            "size": [15.0, 15.0],
            "obstacles": [{"polygon": {"points": [[9, 9], [13, 9], [13, 13], [9, 13]]}}],
        },
        Path("enclosed"),
    )
    hole = enclosed.grid.occupied.copy()
    res = enclosed.grid.resolution
    i0, i1 = int(10.2 / res), int(11.8 / res)
    hole[i0:i1, i0:i1] = False
    return World(15.0, 15.0, Grid.from_occupied((0.0, 0.0), res, hole), (), "pocket")


def narrow_passage(gap: float) -> World:
    """Return a 15 m map cut in two by a wall across x = 7.5 m with one gap of ``gap`` m."""
    lo, hi = 7.5 - gap / 2, 7.5 + gap / 2
    return scene_world(
        {
            "size": [15.0, 15.0],
            "obstacles": [
                {"box": {"center": [7.5, lo / 2], "size": [0.3, lo], "yaw": 0.0}},
                {"box": {"center": [7.5, (15 + hi) / 2], "size": [0.3, 15 - hi], "yaw": 0.0}},
            ],
        },
        Path(f"narrow-{gap:g}"),
    )


def _comparison_maps(
    lib: Library, n: int
) -> list[tuple[str, World, list[tuple[np.ndarray, np.ndarray]]]]:
    """Return the shipped maps with their queries, and the narrow passage (1 m) with its own:
    starts left of the wall, goals right of it, 4–11 m up."""
    out = [
        (name, load_world(MAPS / f"{name}.yaml"), pairs(name, lib, n, np.random.default_rng(0)))
        for name in ("empty_15x15", "random_rects", "doorways", "cluttered_room")
    ]
    world = narrow_passage(1.0)
    checker, fp = Checker(world.grid), Footprint.of(lib.object_footprint)
    rng = np.random.default_rng(0)
    queries: list[tuple[np.ndarray, np.ndarray]] = []
    while len(queries) < n:
        a = np.array([rng.uniform(3, 6), rng.uniform(4, 11), rng.uniform(-math.pi, math.pi)])
        b = np.array([rng.uniform(9, 12), rng.uniform(4, 11), rng.uniform(-math.pi, math.pi)])
        if checker.free(fp, np.stack([a, b])).all():
            queries.append((a, b))
    out.append(("narrow-1m", world, queries))
    return out


def vs_ompl(cache: Path, sizes: list[int], n_pairs: int) -> None:
    """Print pushlog against OMPL's oc.RRT on the same sequences, maps and queries."""
    from ompl_control import solve  # noqa: PLC0415 - imports OMPL's control module

    from pushlog.planning.index import build_index  # noqa: PLC0415

    with ProcessPoolExecutor(max_workers=2) as pool:
        libs = dict(zip(sizes, pool.map(sized_library, [cache] * len(sizes), sizes), strict=True))
    params = PlanParams()
    print(
        "size kept  map             pushlog ok  OMPL ok  pushlog ms  OMPL ms  time ratio  "
        "pushes ratio  improve ratio  OMPL propagations  pushlog nodes"
    )
    cap_rows = []
    for size, lib in libs.items():
        index = build_index(lib, params.zeta)
        ob_, rb = Footprint.of(lib.object_footprint), Footprint.of(lib.robot_footprint)
        for name, world, queries in _comparison_maps(lib, n_pairs):
            rows = []
            for k, (a, b) in enumerate(queries):
                r = plan(world, lib, a, b, params, seed=k, reposition=False)
                imp = plan(world, lib, a, b, replace(params, improve=3000), k, reposition=False)
                o = solve(world, ob_, rb, index, a, b, params, seed=k)
                rows.append(
                    (
                        r.status is Status.EXACT,
                        o.solved,
                        r.planning_time_s,
                        o.time_s,
                        len(r.steps),
                        o.pushes,
                        o.propagations,
                        len(imp.steps),
                        r.nodes,
                    )
                )
            col = np.array(rows, dtype=float)
            both = (col[:, 0] > 0) & (col[:, 1] > 0)
            ratio = np.median(col[both, 4] / col[both, 5]) if both.any() else float("nan")
            improved = np.median(col[both, 7] / col[both, 5]) if both.any() else float("nan")
            tp, to = np.median(col[:, 2]) * 1e3, np.median(col[:, 3]) * 1e3
            print(
                f"{size:4d} {len(lib.kept):4d}  {name:15s} {int(col[:, 0].sum()):5d}/{n_pairs:<4d}"
                f" {int(col[:, 1].sum()):4d}/{n_pairs:<4d} {tp:9.1f} {to:9.1f} {tp / to:10.2f} "
                f"{ratio:12.2f} {improved:14.2f} {np.median(col[:, 6]):12.0f} "
                f"{np.median(col[:, 8]):13.0f}",
                flush=True,
            )
        t0 = time.perf_counter()
        r = plan(
            _pocket(), lib, (3.0, 3.0, 0.0), (11.0, 11.0, 0.0), params, seed=0, reposition=False
        )
        cap_rows.append((size, len(lib.kept), r.status.value, r.nodes, time.perf_counter() - t0))
    for size, kept, status, nodes, took in cap_rows:
        print(
            f"node-cap query, {size} configurations ({kept} kept): {status} after {nodes} "
            f"nodes, {took:.2f} s (target <= 2 s at 127)"
        )


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--pairs", type=int, default=20)
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--keep", type=Path, default=Path(tempfile.gettempdir()) / "pushlog-bench-plan")
    ap.add_argument("--vs-ompl", action="store_true", help="Only the comparison with OMPL.")
    ap.add_argument("--sizes", type=int, nargs="+", default=[7, 31, 61, 127])
    args = ap.parse_args()
    if args.vs_ompl:
        args.keep.mkdir(parents=True, exist_ok=True)
        vs_ompl(args.keep, args.sizes, args.pairs)
        sys.stdout.flush()
        os._exit(0)  # OMPL's nanobind bindings report leaked callbacks at interpreter exit
    lib = library(args.keep)
    print(f"library: {len(lib.sequences)} sequences, {len(lib.kept)} reliable")
    print("map              success  median ms   p90 ms  median pushes  median nodes")
    params = PlanParams(time_limit_s=args.time_limit)
    for name in ("empty_15x15", "random_rects", "doorways", "cluttered_room"):
        world = load_world(MAPS / f"{name}.yaml")
        times, pushes, nodes, ok = [], [], [], 0
        for k, (a, b) in enumerate(pairs(name, lib, args.pairs, np.random.default_rng(0))):
            r = plan(world, lib, a, b, params, seed=k, reposition=False)
            times.append(r.planning_time_s * 1e3)
            nodes.append(r.nodes)
            if r.status is Status.EXACT:
                ok += 1
                pushes.append(len(r.steps))
        med, p90 = np.median(times), np.percentile(times, 90)
        pushes_med = np.median(pushes) if pushes else float("nan")
        print(
            f"{name:16s} {ok:3d}/{args.pairs:<3d} {med:9.0f} {p90:8.0f} "
            f"{pushes_med:12.0f} {np.median(nodes):12.0f}"
        )
    world = load_world(MAPS / "cluttered_room.yaml")
    with_robot = []
    for k, (a, b) in enumerate(pairs("cluttered_room", lib, 5, np.random.default_rng(1))):
        t0 = time.perf_counter()
        r = plan(world, lib, a, b, params, seed=k, robot_start=None)
        with_robot.append((r.status.value, len(r.steps), time.perf_counter() - t0))
    print(
        "cluttered_room with OMPL repositioning (5 queries):",
        [(s, n, round(t, 2)) for s, n, t in with_robot],
    )
    # the goal sits in a pocket cut out of a solid block: free itself, unreachable from outside
    pocket = _pocket()
    t0 = time.perf_counter()
    r = plan(
        pocket, lib, (3.0, 3.0, 0.0), (11.0, 11.0, 0.0), PlanParams(), seed=0, reposition=False
    )
    took = time.perf_counter() - t0
    print(f"node-cap query: {r.status.value} after {r.nodes} nodes, {took:.2f} s (target <= 2 s)")


if __name__ == "__main__":
    main()
