"""Sensing benchmark: tag and depth object poses against ground truth, and closed loop.

    .venv/bin/python benchmarks/bench_sensing.py [--trials 8] [--skip-closed-loop]
        [--modes tags depth] [--seeds 0 1] [--tasks-per-scene 4] [--task-seeds 0 1 2 3]
        [--replan-goal strict|relaxed|auto]

1. Records the chair (7 configurations × ``--trials``) with ``--sensing tags`` and with
   ``--sensing depth`` (point clouds registered with the chair's model), and scores
   the ingest path against the log's ground truth: raw detections (each composed through
   the drifting localization), tracked frames that rest on detections, the localization
   itself, and gap bridging: for every push, all detections are removed for 1 s starting
   0.3 s after the push starts, and the tracker's estimates in that hole are scored (also
   without the tracker's contact model, for comparison).
2. Ingest drop-outs: trials kept and dropped (with reasons) from each log.
3. Closed loop: the shipped bench suite with the chair's library built from ``ideal``,
   ``tags`` and ``depth`` logs of the same sessions, each executed seeing the object the
   same way; success rates side by side. ``--task-seeds`` draws more tasks: one row of 16
   runs moves by ±2 runs when the library changes by a few millimetres. ``--replan-goal``
   sets the replans' goal tolerances (the suite key ``replan_goal``).
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from pushlog.apps.bench import run_suite, summary
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.score import Errors, score_log
from pushlog.execution.policy import REPLAN_GOALS
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import PoseSource, TopicMap
from pushlog.io.writer import LogFormat
from pushlog.parallel import LocalExecutor
from pushlog.sim import sensing
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.stages.tracker import TrackerParams
from pushlog.types import EventKind

ROOT = Path(__file__).resolve().parent.parent


def _fmt(name: str, e: Errors) -> str:
    if e.position.size == 0:
        return f"  {name:34s} (none)"
    p95 = float(np.percentile(e.position, 95))
    return (
        f"  {name:34s} n={e.position.size:6d}  median {100 * e.median()[0]:5.2f} cm "
        f"{math.degrees(e.median()[1]):5.2f}°   p95 {100 * p95:5.2f} cm   "
        f"max {100 * e.max()[0]:5.2f} cm {math.degrees(e.max()[1]):5.2f}°"
    )


def _registration_timing(log: Path, tm: TopicMap, n: int = 100) -> None:
    """Time one cloud's registration from the last fix and globally (first ``n`` clouds)."""
    from scipy.spatial.transform import Rotation  # noqa: PLC0415

    from pushlog.io.extract import _registrar, scan  # noqa: PLC0415 - the stage's own parts

    assert tm.object.cloud is not None
    with open_log(log) as reader:
        sc = scan(reader, tm)
        reg = _registrar(reader, tm.object.cloud, "chair")
    chain = sc.buffer.chain(tm.frame, sensing.CAMERA_OPTICAL)
    assert chain is not None
    prior_s, global_s, last = [], [], None
    clouds = sorted(sc.clouds, key=lambda c: c.t_ns)[:n]
    for c in clouds:
        tf, _ = sc.buffer.lookup(chain, np.array([c.t_ns]))
        pts = Rotation.from_quat(tf.rotation[0]).apply(c.points) + tf.translation[0]
        t0 = time.perf_counter()
        fit = reg.register(pts, tf.translation[0], None)
        global_s.append(time.perf_counter() - t0)
        if last is not None:
            t0 = time.perf_counter()
            reg.register(pts, tf.translation[0], last)
            prior_s.append(time.perf_counter() - t0)
        last = fit.pose if fit.ok else last
    pts_n = float(np.median([len(c.points) for c in clouds]))
    print(
        f"  registration of one cloud ({pts_n:.0f} points, open3d on one thread): from the "
        f"last fix median {1000 * np.median(prior_s):.1f} ms, global median "
        f"{1000 * np.median(global_s):.0f} ms (p90 {1000 * np.percentile(global_s, 90):.0f} ms)"
    )


def _open_loop(mode: str, trials: int, seed: int) -> None:
    """Record the chair with ``--sensing mode`` and score ingest against the ground truth."""
    tm = TopicMap.for_sensing("chair", mode)
    gap = tm.tracker.max_gap_s
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / f"chair_{mode}.mcap"
        t0 = time.perf_counter()
        record(RecordParams(trials=trials, sensing=mode, seed=seed), log, LogFormat.MCAP)
        wall = time.perf_counter() - t0
        size = log.stat().st_size / 1e6
        print(
            f"recorded {7 * trials} trials with --sensing {mode} --seed {seed} in {wall:.1f} s "
            f"({size:.0f} MB)"
        )
        truth, robot_truth = sensing.ground_truth_topic("chair"), sensing.GROUND_TRUTH_ROBOT
        t0 = time.perf_counter()
        sc = score_log(log, tm, truth, robot_truth)
        print(f"  extract + track: {time.perf_counter() - t0:.1f} s")
        if mode == "depth":
            _registration_timing(log, tm)
        with open_log(log) as reader:
            events = extract(reader, replace(tm, object=PoseSource(topic=truth))).events
        starts = [e.t_ns for e in events if e.kind == EventKind.PUSH_START]
        holes = tuple((s + 300_000_000, s + 1_300_000_000) for s in starts)
        # 1 s without detections: the gap between the detections around it is 1 s plus up
        # to one detection period (1/15 s for tags, 1/3 s for clouds), which the tracker
        # is allowed to bridge here
        period = 1 / 15 if mode == "tags" else 1 / 3
        bridging = replace(tm, tracker=TrackerParams(max_gap_s=max(gap, 1.0 + period + 0.01)))
        holed = score_log(log, bridging, truth, robot_truth, holes=holes)
        # the same without the contact model: one noise for touched and untouched objects
        flat = replace(bridging.tracker, untouched_scale=1.0, touched_scale=1.0)
        flat_holed = score_log(
            log, replace(bridging, tracker=flat), truth, robot_truth, holes=holes
        )
        print(f"object pose error against ground truth ({mode}):")
        print(_fmt("raw measurements (through tf)", sc.detections))
        print(_fmt("tracked, observed frames", sc.observed))
        print(_fmt(f"tracked, 1 s holes in {len(holes)} pushes", holed.bridged))
        print(_fmt("  the same, no contact model", flat_holed.bridged))
        print(_fmt("localization (robot)", sc.robot))
        print(f"  measurements rejected by the gate: {sc.rejected}")
        ds = ingest([log], tm, IngestParams())
        reasons = Counter(d.reason for d in ds.dropped)
        print(f"ingest: {len(ds.trials)} trials kept, {len(ds.dropped)} dropped {dict(reasons)}")


def main() -> None:
    """Run the benchmark and print its numbers."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--skip-closed-loop", action="store_true")
    ap.add_argument("--skip-ideal", action="store_true", help="no closed-loop ideal row")
    ap.add_argument("--skip-open-loop", action="store_true", help="closed loop only")
    ap.add_argument("--tasks-per-scene", type=int, default=4)
    ap.add_argument("--modes", nargs="+", default=["tags", "depth"], choices=["tags", "depth"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0], help="open loop: record seeds")
    ap.add_argument(
        "--task-seeds", nargs="+", type=int, default=[0], help="closed loop: task draws (seeds)"
    )
    ap.add_argument(
        "--replan-goal",
        choices=REPLAN_GOALS,
        default=None,
        help="closed loop: the replans' goal tolerances (default: pushlog execute's)",
    )
    args = ap.parse_args()
    for seed in [] if args.skip_open_loop else args.seeds:
        for mode in args.modes:
            _open_loop(mode, args.trials, seed)
    if args.skip_closed_loop:
        return
    suite = yaml.safe_load((ROOT / "datasets" / "bench" / "suite.yaml").read_text())
    suite["scenes"] = [str(ROOT / s) for s in suite["scenes"]]
    suite["tasks_per_scene"] = args.tasks_per_scene
    if args.replan_goal is not None:
        suite["replan_goal"] = args.replan_goal
    for mode in ([] if args.skip_ideal else ["ideal"]) + args.modes:
        suite["objects"]["chair"]["sensing"] = mode
        t0 = time.perf_counter()
        runs = []
        for task_seed in args.task_seeds:  # one suite of tasks per seed, the same library
            runs += run_suite({**suite, "seed": task_seed}, executor=LocalExecutor(0))
        rows = summary(runs)
        p = rows[0]
        lo, hi = p["ci95"]
        print(
            f"closed loop, library from {mode:5s} logs: pushlog {100 * p['success']:.0f} % "
            f"({100 * lo:.0f}–{100 * hi:.0f} %) of {p['runs']}, {p['mean_pushes']:.1f} pushes, "
            f"{p['mean_replans']:.2f} replans, {p['collisions']} collisions "
            f"({time.perf_counter() - t0:.0f} s)"
        )


if __name__ == "__main__":
    main()
