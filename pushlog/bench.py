"""``pushlog bench``: pushlog's planner against the achievability-unaware baseline.

A suite (YAML, ``datasets/bench/suite.yaml``) names objects (each recorded and built into a
library first), scenes, and how many seeded start/goal tasks to draw per scene. Every task
is planned and executed twice in pybullet, by pushlog (the sequence-RRT, best of 8 plans)
and by the baseline (:mod:`pushlog.planning.baseline`), with the same executor and
monitoring. Output: ``runs.csv`` (one row per execution) and ``summary.md`` (success rate
with its 95 % Wilson interval, pushes, replans, collisions, planning time per planner).
"""

from __future__ import annotations

import csv
import math
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.stats import binomtest

from pushlog.errors import ConfigError
from pushlog.evaluate import random_free_poses
from pushlog.execution.policy import ExecuteParams
from pushlog.ingest import IngestParams, ingest
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library, merge_libraries
from pushlog.parallel import Executor, LocalExecutor, Task
from pushlog.planning.baseline import baseline_plan
from pushlog.planning.planner import plan_shortest
from pushlog.planning.rrt import PlanParams
from pushlog.planning.world import World, load_world
from pushlog.sim.configurations import RecordParams
from pushlog.sim.executor import execute
from pushlog.sim.recorder import record
from pushlog.sim.sensing import execution_std
from pushlog.types.library import Library
from pushlog.types.plan import Status

PAPER_MEAN_REPLANS = 4.33


@dataclass
class Run:
    """One execution of one task by one planner."""

    planner: str
    scene: str
    object: str
    task: int
    start: list[float]
    goal: list[float]
    planned: bool
    success: bool
    pushes: int
    replans: int
    collisions: int
    planning_time_s: float
    position_error_m: float
    reason: str


def load_suite(path: Path) -> dict[str, Any]:
    """Read and check a suite file.

    Raises:
        ConfigError: on a malformed suite.
    """
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(
            path, f"cannot read the suite ({err})", "see datasets/bench/suite.yaml"
        ) from err
    if not isinstance(doc, dict) or not doc.get("objects") or not doc.get("scenes"):
        raise ConfigError(
            path, "a suite needs 'objects' and 'scenes'", "see datasets/bench/suite.yaml"
        )
    return doc


def wilson(successes: int, n: int) -> tuple[float, float]:
    """Return the 95 % Wilson score interval of a success rate (scipy's binomtest)."""
    if n == 0:
        return (math.nan, math.nan)
    ci = binomtest(successes, n).proportion_ci(confidence_level=0.95, method="wilson")
    return (float(ci.low), float(ci.high))


def tasks(
    world: World, lib: Library, n: int, distance: tuple[float, float], seed: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Draw ``n`` seeded start/goal pairs, collision-free, ``distance`` apart."""
    rng = np.random.default_rng(seed)
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(2000):
        if len(out) == n:
            break
        a, b = random_free_poses(world, lib, 2, rng, margin=1.0)
        if distance[0] <= math.hypot(*(a[:2] - b[:2])) <= distance[1]:
            out.append((a, b))
    return out


ProgressFn = Callable[[str, int, int], None]


def _session_task(_ctx: object, name: str, spec: dict[str, Any], session: int) -> Library:
    """Record one session of an object in a scratch directory and build its library."""
    sessions = int(spec.get("sessions", 1))
    with tempfile.TemporaryDirectory(prefix=f"pushlog-bench-{name}-") as tmp:
        log = Path(tmp) / f"{name}-{session}.mcap"
        record(
            RecordParams(
                object_name=name,
                configs=int(spec.get("configs", 7)),
                trials=int(spec.get("trials", 8)) // sessions,
                seed=int(spec.get("seed", 0)),
                session=session,
                sensing=str(spec.get("sensing", "ideal")),
            ),
            log,
            LogFormat.MCAP,
        )
        topic_map = TopicMap.for_sensing(name, str(spec.get("sensing", "ideal")))
        return build_library(ingest([log], topic_map, IngestParams()), BuildParams())


def _check_sessions(name: str, spec: dict[str, Any]) -> int:
    sessions, trials = int(spec.get("sessions", 1)), int(spec.get("trials", 8))
    if sessions < 1 or trials % sessions:
        raise ConfigError(
            "suite",
            f"object {name!r}: {trials} trials do not split into {sessions} sessions",
            "give trials as a multiple of sessions, e.g. trials: 8, sessions: 2",
        )
    return sessions


@dataclass(frozen=True, slots=True)
class _Context:
    libraries: dict[str, Library]
    worlds: dict[str, World]
    params: ExecuteParams
    sensing: dict[str, str]  # per object: how it was recorded and how the executor sees it


def _run_task(
    ctx: _Context,
    name: str,
    scene: str,
    k: int,
    start: list[float],
    goal: list[float],
    planner: str,
    seed: int,
) -> Run:
    """Plan and execute one task with one planner."""
    world, lib = ctx.worlds[scene], ctx.libraries[name]
    s, g = np.array(start), np.array(goal)
    plan_params = PlanParams(extra_std=execution_std(ctx.sensing[name]))
    if planner == "pushlog":
        first = plan_shortest(world, lib, s, g, plan_params, seed, tries=8)
    else:
        first = baseline_plan(world, lib, s, g, plan_params, seed)
    row = Run(
        planner,
        Path(scene).stem,
        name,
        k,
        start,
        goal,
        first.status is Status.EXACT,
        False,
        0,
        0,
        0,
        first.planning_time_s,
        math.nan,
        first.message,
    )
    if first.status is Status.EXACT:
        ex = execute(
            world,
            lib,
            s,
            g,
            first,
            replace(ctx.params, planner=planner, sensing=ctx.sensing[name]),
            PlanParams(),
            seed,
        )
        row.success, row.pushes, row.replans, row.collisions = (
            ex.success,
            ex.pushes,
            ex.replans,
            ex.collisions,
        )
        row.planning_time_s, row.position_error_m, row.reason = (
            ex.planning_time_s,
            ex.position_error_m,
            ex.reason,
        )
    return row


def run_suite(
    suite: dict[str, Any],
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> list[Run]:
    """Record the libraries, draw the tasks, and run both planners on every task.

    Two fan-outs on ``executor`` (default: this process): one task per recording session
    of each object (``sessions`` in the suite: the object's trials split over independent
    sessions, whose libraries are merged with the parallel Welford merge), then one per
    (object, scene, task, planner). A task's seed is the
    suite's seed plus its task number, whichever worker runs it; rows come back in suite
    order.
    """
    executor = executor or LocalExecutor(1)
    seed = int(suite.get("seed", 0))
    lo, hi = (float(v) for v in suite.get("distance", [3.0, 5.0]))
    params = ExecuteParams(
        max_pushes=int(suite.get("max_pushes", 60)), max_replans=int(suite.get("max_replans", 20))
    )
    objects = dict(suite["objects"].items())
    count = [0, 0]

    def one_done(key: str, _result: object) -> None:
        count[0] += 1
        if progress is not None:
            progress(key, count[0], count[1])

    sessions = [
        Task(f"library/{n}/session{k}", (n, dict(spec or {}), k))
        for n, spec in objects.items()
        for k in range(_check_sessions(n, dict(spec or {})))
    ]
    count[1] = len(sessions)
    with executor.bind(None) as pool:
        built = pool.map(_session_task, sessions, on_done=one_done)
    libs = {
        n: merge_libraries([built[t.key] for t in sessions if t.args[0] == n], BuildParams())
        for n in objects
    }
    worlds = {str(scene): load_world(Path(scene)) for scene in suite["scenes"]}
    jobs: list[Task] = []
    for name, lib in libs.items():
        for scene, world in worlds.items():
            for k, (start, goal) in enumerate(
                tasks(world, lib, int(suite.get("tasks_per_scene", 4)), (lo, hi), seed)
            ):
                for planner in ("pushlog", "baseline"):
                    key = f"{name}/{Path(scene).stem}/task{k}/{planner}"
                    jobs.append(
                        Task(
                            key,
                            (name, scene, k, start.tolist(), goal.tolist(), planner, seed + k),
                        )
                    )
    count[:] = [count[0], count[1] + len(jobs)]
    sensing = {n: str((spec or {}).get("sensing", "ideal")) for n, spec in objects.items()}
    with executor.bind(_Context(libs, worlds, params, sensing)) as pool:
        res = pool.map(_run_task, jobs, on_done=one_done)
    return [res[t.key] for t in jobs]


def summary(runs: list[Run]) -> list[dict[str, Any]]:
    """Return one summary row per planner."""
    out = []
    for planner in ("pushlog", "baseline"):
        rs = [r for r in runs if r.planner == planner]
        ok = sum(r.success for r in rs)
        lo, hi = wilson(ok, len(rs))
        out.append(
            {
                "planner": planner,
                "runs": len(rs),
                "success": ok / len(rs) if rs else math.nan,
                "ci95": [lo, hi],
                "mean_pushes": float(np.mean([r.pushes for r in rs])) if rs else math.nan,
                "mean_replans": float(np.mean([r.replans for r in rs])) if rs else math.nan,
                "collisions": int(sum(r.collisions for r in rs)),
                "mean_planning_time_s": float(np.mean([r.planning_time_s for r in rs]))
                if rs
                else math.nan,
            }
        )
    return out


def _markdown_row(s: dict[str, Any]) -> str:
    lo, hi = s["ci95"]
    ci = f"{100 * s['success']:.0f} % ({100 * lo:.0f}–{100 * hi:.0f} %)"
    return (
        f"| {s['planner']} | {s['runs']} | {ci} | {s['mean_pushes']:.1f} "
        f"| {s['mean_replans']:.2f} | {s['collisions']} | {s['mean_planning_time_s']:.2f} s |"
    )


def write_bench(runs: list[Run], out: Path, *, overwrite: bool = False) -> list[dict[str, Any]]:
    """Write ``runs.csv`` and ``summary.md`` into ``out``; return the summary rows."""
    from pushlog.io.atomic import atomic_path  # noqa: PLC0415

    rows = summary(runs)
    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        with (tmp / "runs.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(asdict(runs[0]).keys()) if runs else ["planner"])
            w.writeheader()
            for r in runs:
                w.writerow(asdict(r))
        header = (
            "| planner | runs | success (95 % CI) | mean pushes | mean replans | collisions "
            "| mean planning time |"
        )
        lines = [header, "|---|---|---|---|---|---|---|"]
        lines.extend(_markdown_row(s) for s in rows)
        lines.append("")
        lines.append(
            f"The paper's robot replanned {PAPER_MEAN_REPLANS} times on average in its three "
            "showcase runs."
        )
        (tmp / "summary.md").write_text("\n".join(lines) + "\n")
    return rows
