"""Predicted against executed: `plan --predict` on the first plans of a bench's runs.

Takes a `pushlog bench` output (its runs.csv, the suite it ran) and, for the runs of the
chosen library seeds, records those libraries again (the same seeds give the same
libraries), makes each run's first plan again (checked: the same number of pushes) and
predicts its execution over N model executions; prints the predicted pushes and placed
share against the executed ones, the Brier score and a reliability table. The same numbers
as a suite with `predict: N`, without running pybullet's executions a second time.

    python benchmarks/bench_predict.py --suite datasets/bench/seeds.yaml \
        --runs bench-seeds/runs.csv --library-seeds 1 2 --predict 10
"""

from __future__ import annotations

import argparse
import ast
import itertools
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from pushlog.apps.bench import (
    PREDICTED_BINS,
    _suite_setup,
    load_suite,
    plan_params,
    suite_libraries,
    suite_scenes,
)
from pushlog.execution.policy import first_plan
from pushlog.execution.predict import predict_execution
from pushlog.parallel import LocalExecutor
from pushlog.sim.sensing import execution_std


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", type=Path, required=True)
    ap.add_argument("--runs", type=Path, required=True, help="runs.csv of that suite's bench")
    ap.add_argument("--library-seeds", type=int, nargs="+", required=True)
    ap.add_argument("--predict", type=int, default=10)
    args = ap.parse_args()
    suite = {**load_suite(args.suite), "library_seeds": args.library_seeds}
    libs = suite_libraries(suite, LocalExecutor(0), [0, 0], lambda _k, _r: None)
    worlds, _ = suite_scenes(suite)
    _, params, _, _, _ = _suite_setup(suite)
    pp = plan_params(suite)
    base_seed = int(suite.get("seed", 0))
    runs = pd.read_csv(args.runs)
    runs = runs[(runs.planner == "pushlog") & runs.library_seed.isin(args.library_seeds)]
    rows = []
    t0 = time.perf_counter()
    for _, r in runs.iterrows():
        key = f"{r.object}@{r.library_seed}"
        world, lib = worlds[r.scene], libs[key]
        start, goal = np.array(ast.literal_eval(r.start)), np.array(ast.literal_eval(r.goal))
        seed = base_seed + int(r.task)
        plan_with = replace(pp, extra_std=execution_std("ideal"))
        first = first_plan(world, lib, start, goal, plan_with, params, seed, tries=8)
        if len(first.steps) != r.first_plan_pushes:
            raise SystemExit(f"{key} {r.scene} task {r.task}: not the bench's first plan")
        pred = predict_execution(world, lib, first, params, pp, args.predict, seed)
        rows.append((pred.p_place, pred.mean_pushes, float(r.success), float(r.pushes)))
    p, pushes, ok, executed = (np.array(c) for c in zip(*rows, strict=True))
    print(
        f"{len(rows)} runs, {args.predict} model executions each, {time.perf_counter() - t0:.0f} s"
    )
    print(
        f"pushes: predicted {pushes.mean():.2f}, executed {executed.mean():.2f} "
        f"(ratio {pushes.mean() / executed.mean():.3f}); correlation per run "
        f"{np.corrcoef(pushes, executed)[0, 1]:.2f}"
    )
    print(
        f"placed: predicted {p.mean():.3f}, executed {ok.mean():.3f}; "
        f"Brier score {np.mean((p - ok) ** 2):.4f}"
    )
    for lo, hi in itertools.pairwise(PREDICTED_BINS):
        inside = (p >= lo) & (p < hi)
        if inside.any():
            print(
                f"  P {lo:.2f}–{min(hi, 1.0):.2f}: {inside.sum()} runs, predicted "
                f"{p[inside].mean():.3f}, placed {ok[inside].mean():.3f}"
            )


if __name__ == "__main__":
    main()
