"""``pushlog serve`` against ``pushlog plan``: the time of one plan request, warm vs. cold.

    .venv/bin/python benchmarks/bench_serve.py [--library pushlog-demo/libs/chair] [--runs 20]

The demo's query (the cluttered room, 4.5 5.2 0 -> 8.5 4.8 0, ``--improve 3000``) with
seeds 0..runs-1: each as a whole ``pushlog plan --json`` command (a fresh process: start-up,
loading the library and the map, planning), and all of them as JSON lines to one ``pushlog
serve`` (loaded once; each request timed from writing its line to reading its answer).
Prints the median and p90 of each, and checks that both gave the same plans. ``make demo``
records the library.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

PUSHLOG = Path(sys.executable).with_name("pushlog")
ROOT = Path(__file__).resolve().parent.parent
MAP = ROOT / "datasets" / "maps" / "cluttered_room.yaml"
START, GOAL = [4.5, 5.2, 0.0], [8.5, 4.8, 0.0]


def _p90(values: list[float]) -> float:
    return sorted(values)[max(0, round(0.9 * len(values)) - 1)]


def main() -> None:
    """Run both ways and print their times."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--library", type=Path, default=ROOT / "pushlog-demo" / "libs" / "chair")
    parser.add_argument("--runs", type=int, default=20)
    args = parser.parse_args()
    if not (args.library / "manifest.json").is_file():
        sys.exit(f"{args.library}: no library there; run `make demo` (or pass --library DIR)")
    base = [str(PUSHLOG), "plan", "--library", str(args.library), "--map", str(MAP), "--json"]
    poses = ["--start", *map(str, START), "--goal", *map(str, GOAL), "--improve", "3000"]
    subprocess.run([*base, *poses], capture_output=True, check=False)  # compile once, untimed
    cold, cold_plans = [], []
    for seed in range(args.runs):
        t0 = time.perf_counter()
        cmd = [*base, *poses, "--seed", str(seed)]
        run = subprocess.run(cmd, capture_output=True, text=True, check=True)
        cold.append(time.perf_counter() - t0)
        cold_plans.append([s["sequence_id"] for s in json.loads(run.stdout)["steps"]])
    serve = subprocess.Popen(
        [str(PUSHLOG), "-q", "serve", "--library", str(args.library), "--map", str(MAP)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert serve.stdin is not None
    assert serve.stdout is not None
    t_start = time.perf_counter()
    warm, warm_plans = [], []
    for seed in range(args.runs):
        request = {"id": seed, "start": START, "goal": GOAL, "improve": 3000, "seed": seed}
        t0 = time.perf_counter()
        serve.stdin.write(json.dumps(request) + "\n")
        serve.stdin.flush()
        answer = json.loads(serve.stdout.readline())
        warm.append(time.perf_counter() - t0)
        warm_plans.append([s["sequence_id"] for s in answer["steps"]])
    serve.stdin.close()
    serve.wait()
    total = time.perf_counter() - t_start
    print(f"query: {MAP.name} {START} -> {GOAL}, --improve 3000, seeds 0..{args.runs - 1}")
    print(
        f"pushlog plan (a process each): median {statistics.median(cold):.3f} s, "
        f"p90 {_p90(cold):.3f} s"
    )
    print(
        f"pushlog serve (one process):   median {statistics.median(warm):.3f} s, "
        f"p90 {_p90(warm):.3f} s; first request {warm[0]:.3f} s (its imports and caches); "
        f"{total:.1f} s for all"
    )
    print(f"same plans both ways: {cold_plans == warm_plans}")


if __name__ == "__main__":
    main()
