"""Executor benchmark: one worker vs the local pool vs Ray, same results.

    .venv/bin/python benchmarks/bench_parallel.py [--workers 2] [--tasks-per-scene 2] [--no-ray]

1. ``evaluate``, 200 tasks (20 goals × 10 attempts, one batch) of a 7-sequence chair
   library in the cluttered room: one worker (in process), the local pool, and Ray on a
   local instance started before the clock (``ray.init(num_cpus=workers)``; its start-up
   is printed apart). Rows must be identical (measured planning times aside).
2. ``bench`` on the shipped suite's object and scenes with ``--tasks-per-scene`` tasks
   (the shipped suite has 4): one worker vs the local pool (and Ray), identical rows.

Prints wall times, the pool's speedup over one worker, and Ray's overhead over the pool.
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from pushlog.apps.bench import run_suite
from pushlog.apps.evaluate import evaluate
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.params import EvaluateParams
from pushlog.io.maps import load_world
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library
from pushlog.parallel import Executor, LocalExecutor, RayExecutor
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.types.library import Library

ROOT = Path(__file__).resolve().parent.parent


def _library() -> Library:
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "chair.mcap"
        record(RecordParams(configs=7, trials=4, seed=0), log, LogFormat.MCAP)
        return build_library(
            ingest([log], TopicMap().with_object("chair"), IngestParams()), BuildParams()
        )


def _evaluate(lib: Library, ex: Executor) -> tuple[list[dict[str, Any]], float]:
    world = load_world(ROOT / "datasets" / "maps" / "cluttered_room.yaml")
    t0 = time.perf_counter()
    ev = evaluate(
        world, lib, None, EvaluateParams(goals=20, attempts=10, target_share=0.0), executor=ex
    )
    wall = time.perf_counter() - t0
    rows = [{**dataclasses.asdict(r), "median_time_ms": None} for r in ev.rows]
    return rows, wall


def _bench(suite: dict[str, Any], ex: Executor) -> tuple[list[dict[str, Any]], float]:
    t0 = time.perf_counter()
    runs = run_suite(suite, executor=ex)
    wall = time.perf_counter() - t0
    return [{**dataclasses.asdict(r), "planning_time_s": None} for r in runs], wall


def _noop() -> int:
    return 0


def main() -> None:
    """Run the benchmark and print its numbers."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--tasks-per-scene", type=int, default=2)
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--skip-bench", action="store_true")
    args = ap.parse_args()
    executors: list[tuple[str, Executor]] = [
        ("1 worker", LocalExecutor(1)),
        (f"local pool ({args.workers})", LocalExecutor(args.workers)),
    ]
    lib = _library()
    suite = yaml.safe_load((ROOT / "datasets" / "bench" / "suite.yaml").read_text())
    suite["scenes"] = [str(ROOT / s) for s in suite["scenes"]]
    suite["tasks_per_scene"] = args.tasks_per_scene
    evals = [(name, *_evaluate(lib, ex)) for name, ex in executors]
    benches = [] if args.skip_bench else [(name, *_bench(suite, ex)) for name, ex in executors]
    # Ray last: a process connected to Ray spawns its pool workers instead of forking them.
    if not args.no_ray:
        import ray  # noqa: PLC0415 - optional extra

        t0 = time.perf_counter()
        ray.init(
            num_cpus=args.workers,
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
        # a running instance has its workers up: wait for them with no-op tasks (which do
        # not import pushlog, so the clock below still pays that first import)
        noop = ray.remote(_noop)
        ray.get([noop.remote() for _ in range(4 * args.workers)])
        print(
            f"ray.init + workers up (local instance, {args.workers} CPUs): "
            f"{time.perf_counter() - t0:.1f} s"
        )
        ray_ex = RayExecutor(workers=args.workers)

        name = f"ray ({args.workers})"
        evals.append((name, *_evaluate(lib, ray_ex)))
        if not args.skip_bench:
            benches.append((name, *_bench(suite, ray_ex)))
    print(f"library: {len(lib.kept)} reliable sequences; evaluate: 200 tasks")
    _report("evaluate", evals)
    if benches:
        n = 2 * len(suite["scenes"]) * args.tasks_per_scene
        print(f"bench: {n} runs (shipped suite, {args.tasks_per_scene} tasks per scene)")
        _report("bench", benches)


def _report(what: str, results: list[tuple[str, list[dict[str, Any]], float]]) -> None:
    base_rows, serial = results[0][1], results[0][2]
    pool = results[1][2]
    for name, rows, wall in results:
        same = "identical" if rows == base_rows else "DIFFERENT"
        extra = f", {serial / wall:.2f}× one worker"
        if name.startswith("ray"):
            extra += f", overhead {100 * (wall - pool) / pool:+.0f} % of the local pool"
        print(f"  {what:8s} {name:16s} {wall:7.1f} s  rows {same}{extra}")


if __name__ == "__main__":
    main()
