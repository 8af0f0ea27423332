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
import itertools
import json
import math
import re
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import binomtest

import pushlog
from pushlog.apps.evaluate import random_free_poses
from pushlog.apps.ingest import IngestParams, LogPart, ingest, ingest_log, merge_parts
from pushlog.errors import ConfigError
from pushlog.execution.params import ExecuteParams
from pushlog.execution.policy import (
    MONITORS,
    REPLAN_CAUSES,
    REPLAN_GOALS,
    Execution,
    first_plan,
)
from pushlog.execution.predict import predict_execution
from pushlog.io.maps import load_world
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library, merge_libraries, update_library
from pushlog.library.mirror import planning_library
from pushlog.limits import load_yaml
from pushlog.modes import Monitor, Planner, ReplanGoal, Sensing, choices
from pushlog.parallel import Executor, LocalExecutor, Task
from pushlog.planning.baseline import baseline_plan
from pushlog.planning.collision import Footprint
from pushlog.planning.params import PlanParams
from pushlog.planning.scenes import connected, generated_world, spec_from
from pushlog.planning.world import World
from pushlog.shipped import resolve
from pushlog.sim.executor import execute
from pushlog.sim.params import RecordParams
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
    family: str
    object: str
    task: int
    start: list[float]
    goal: list[float]
    planned: bool
    success: bool
    pushes: int
    first_plan_pushes: int
    replans: int
    collisions: int
    approach_collisions: int
    push_collisions: int
    hits: str  # each onset as phase:body>obstacle@step (clearance planned), "; "-separated
    planning_time_s: float
    position_error_m: float
    reason: str
    wall_time_s: float = math.nan  # planning and simulation of this run, on its worker
    round: int = 0  # --rounds: the learning round (1, 2, …), 0 without rounds
    task_set: str = ""  # --rounds: "same" (the suite's tasks every round) or "fresh"
    d2: str = ""  # each push's sequence and d² of its outcome, "seq:d2; …"
    replan_causes: str = ""  # why each replan was made, in order, "; "-separated
    library_seed: int = 0  # the seed the object's library was recorded with
    # suite predict: N — the first plan's execution predicted over N model runs
    predicted_pushes: float = math.nan
    predicted_p: float = math.nan  # the predicted probability to place
    hemmed_in: bool = False  # no achievable push from where the last plan started


def load_suite(path: Path) -> dict[str, Any]:
    """Read and check a suite file.

    Raises:
        ConfigError: on a malformed suite.
    """
    doc = load_yaml(resolve(path), "the suite", "see datasets/bench/suite.yaml")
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
    world: World,
    lib: Library,
    n: int,
    distance: tuple[float, float],
    seed: int,
    clearance: float = 0.0,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Draw ``n`` seeded start/goal pairs ``distance`` apart.

    Start and goal are collision-free for the object with at least ``clearance`` m to every
    obstacle, and connected through free space wide enough for the object's circumradius
    (a task no planner could solve measures nothing).

    Raises:
        ConfigError: when the scene does not give ``n`` such pairs in 4000 draws.
    """
    rng = np.random.default_rng(seed)
    radius = Footprint.of(lib.object_footprint).radius
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(4000):
        if len(out) == n:
            break
        a, b = random_free_poses(world, lib, 2, rng, margin=1.0)
        if not distance[0] <= math.hypot(*(a[:2] - b[:2])) <= distance[1]:
            continue
        if clearance > 0 and min(world.clearance_of(lib.object_footprint, p) for p in (a, b)) < (
            clearance
        ):
            continue
        if connected(world, a, b, radius):
            out.append((a, b))
    if len(out) < n:
        raise ConfigError(
            world.source,
            f"only {len(out)} of {n} tasks {distance[0]}–{distance[1]} m apart in 4000 draws",
            "ask for fewer tasks or a shorter distance, or use a scene with more free space",
        )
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
                sensing=str(spec.get("sensing", Sensing.IDEAL)),
                duration_range=_durations(name, spec),
                mirror=bool(spec.get("mirror", False)),
            ),
            log,
            LogFormat.MCAP,
        )
        topic_map = TopicMap.for_sensing(name, str(spec.get("sensing", "ideal")))
        return build_library(ingest([log], topic_map, IngestParams()), BuildParams())


def _durations(name: str, spec: dict[str, Any]) -> tuple[float, float]:
    """Return an object's push durations in the suite (``duration_range: [0.4, 3.0]``)."""
    value = spec.get("duration_range", RecordParams().duration_range)
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise ConfigError(
            f"suite objects.{name}.duration_range",
            f"expected two numbers, got {value!r:.60}",
            "e.g. duration_range: [0.4, 3.0]",
        ) from err
    return (lo, hi)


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
class LibraryDraw:
    """One library a suite runs: an object recorded with one seed (``library_seeds``)."""

    key: str  # the object's name, or ``name@seed`` when the suite has library_seeds
    name: str
    spec: dict[str, Any]
    seed: int


def library_draws(suite: dict[str, Any]) -> list[LibraryDraw]:
    """Return the libraries a suite runs: each object once, or once per ``library_seeds``.

    A user's recording is one draw of the trials; ``library_seeds: [1, 2, 3, 4, 5]`` runs
    every task with each object's library recorded from each of those seeds (the object's
    own ``seed`` is then unused), so a result is judged over several draws, not one.

    Raises:
        ConfigError: on malformed seeds, or seeds with an object given as a library.
    """
    objects = {n: dict(spec or {}) for n, spec in suite["objects"].items()}
    seeds = suite.get("library_seeds")
    if seeds is None:
        return [LibraryDraw(n, n, spec, int(spec.get("seed", 0))) for n, spec in objects.items()]
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in seeds)
        or len(set(seeds)) != len(seeds)
    ):
        raise ConfigError(
            "suite library_seeds",
            f"expected distinct seeds ≥ 0, got {seeds!r:.60}",
            "e.g. library_seeds: [1, 2, 3, 4, 5]",
        )
    given = [n for n, spec in objects.items() if "library" in spec]
    if given:
        raise ConfigError(
            f"suite objects.{given[0]}",
            "a library given as a directory has no seed to draw it again with",
            "drop library_seeds, or let the suite record the object (configs, trials, …)",
        )
    return [
        LibraryDraw(f"{n}@{s}", n, {**spec, "seed": s}, s)
        for n, spec in objects.items()
        for s in seeds
    ]


@dataclass(frozen=True, slots=True)
class _Context:
    libraries: dict[str, Library]  # by library key (LibraryDraw.key)
    worlds: dict[str, World]  # by scene name
    families: dict[str, str]  # by scene name: a generated scene's family, else its name
    params: ExecuteParams
    sensing: dict[str, str]  # per object: how it was recorded and how the executor sees it
    plan: PlanParams  # the suite's planner parameters (extra_std set per object)
    draws: dict[str, LibraryDraw]  # by library key
    predict: int = 0  # model runs per first plan (suite ``predict``)


def _learning_task(
    ctx: _Context,
    key: str,
    scene: str,
    k: int,
    start: list[float],
    goal: list[float],
    seed: int,
) -> tuple[Run, LogPart | None]:
    """Plan and execute one task with pushlog, logging it; return the row and its trials.

    The execution log is ingested as a user would (``pushlog ingest``): its pushes come
    back as trials of the sequences they replayed, to update the library.
    """
    with tempfile.TemporaryDirectory(prefix="pushlog-bench-round-") as tmp:
        log = Path(tmp) / "run.mcap"
        row = _run_task(ctx, key, scene, k, start, goal, "pushlog", seed, log)
        if not log.exists():
            return row, None
        topic_map = TopicMap.for_sensing(ctx.draws[key].name, "ideal")
        return row, ingest_log(log, topic_map, IngestParams())


def _run_task(
    ctx: _Context,
    key: str,
    scene: str,
    k: int,
    start: list[float],
    goal: list[float],
    planner: str,
    seed: int,
    log_path: Path | None = None,
) -> Run:
    """Plan and execute one task with one planner (writing the execution to ``log_path``).

    ``key``: the library's (:class:`LibraryDraw`).
    """
    t0 = time.perf_counter()
    name = ctx.draws[key].name
    world, lib = ctx.worlds[scene], ctx.libraries[key]
    s, g = np.array(start), np.array(goal)
    plan_params = replace(ctx.plan, extra_std=execution_std(ctx.sensing[name]))
    if planner == Planner.PUSHLOG:
        first = first_plan(world, lib, s, g, plan_params, ctx.params, seed, tries=8)
    else:
        first = baseline_plan(world, lib, s, g, plan_params, seed)
    row = Run(
        planner, scene, ctx.families[scene], name, k, start, goal,
        first.status is Status.EXACT, False, 0, len(first.steps), 0, 0, 0, 0, "",
        first.planning_time_s, math.nan, first.message,
        library_seed=ctx.draws[key].seed, hemmed_in=first.hemmed_in,
    )  # fmt: skip
    if first.status is Status.EXACT and planner == Planner.PUSHLOG and ctx.predict > 0:
        pred = predict_execution(
            world, lib, first, replace(ctx.params, sensing=Sensing(ctx.sensing[name])), ctx.plan,
            ctx.predict, seed,
        )  # fmt: skip
        row.predicted_pushes, row.predicted_p = pred.mean_pushes, pred.p_place
    if first.status is Status.EXACT:
        params = replace(ctx.params, planner=Planner(planner), sensing=Sensing(ctx.sensing[name]))
        _executed(row, execute(world, lib, s, g, first, params, ctx.plan, seed, log_path))
    row.wall_time_s = time.perf_counter() - t0
    return row


def _executed(row: Run, ex: Execution) -> None:
    """Fill a run's row with what its execution did."""
    row.d2 = "; ".join(f"{st.sequence_id}:{st.d2:.3f}" for st in ex.steps)
    row.replan_causes = "; ".join(ex.replan_causes)
    row.success, row.pushes, row.replans, row.collisions = (
        ex.success,
        ex.pushes,
        ex.replans,
        ex.collisions,
    )
    log = ex.collision_log
    row.approach_collisions = sum(c.phase == "approach" for c in log)
    row.push_collisions = sum(c.phase == "push" for c in log)
    row.hits = "; ".join(
        f"{c.phase}:{c.body}>{c.obstacle}@{c.step} ({c.planned_clearance_m:.2f} m)" for c in log
    )
    row.planning_time_s, row.position_error_m, row.reason = (
        ex.planning_time_s,
        ex.position_error_m,
        ex.reason,
    )
    row.hemmed_in = ex.hemmed_in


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
    (lo, hi), params, sensing, n_tasks, clearance = _suite_setup(suite)
    count = [0, 0]

    def one_done(key: str, _result: object) -> None:
        count[0] += 1
        if progress is not None:
            progress(key, count[0], count[1])

    draws = {d.key: d for d in library_draws(suite)}
    plan = plan_params(suite)
    recorded = suite_libraries(suite, executor, count, one_done)
    libs = {k: planning_library(lib, plan.mirror_twins) for k, lib in recorded.items()}
    planners = _planners(suite)
    worlds, families = suite_scenes(suite)
    jobs: list[Task] = []
    for key, lib in libs.items():
        for scene, world in worlds.items():
            for k, (start, goal) in enumerate(
                tasks(world, lib, n_tasks, (lo, hi), seed, clearance)
            ):
                jobs.extend(
                    Task(
                        f"{key}/{scene}/task{k}/{planner}",
                        (key, scene, k, start.tolist(), goal.tolist(), planner, seed + k),
                    )
                    for planner in planners
                )
    count[:] = [count[0], count[1] + len(jobs)]
    ctx = _Context(libs, worlds, families, params, sensing, plan, draws, _predict_runs(suite))
    with executor.bind(ctx) as pool:
        res = pool.map(_run_task, jobs, on_done=one_done)
    return [res[t.key] for t in jobs]


def _predict_runs(suite: dict[str, Any]) -> int:
    """Return the suite's ``predict`` (model runs per first plan; 0: no prediction)."""
    n = suite.get("predict", 0)
    if not isinstance(n, int) or isinstance(n, bool) or not 0 <= n <= 10_000:
        raise ConfigError(
            "suite predict", f"{n!r:.40} is not a count of model runs", "e.g. predict: 20"
        )
    return n


def suite_libraries(
    suite: dict[str, Any],
    executor: Executor,
    count: list[int],
    on_done: Callable[[str, object], None],
) -> dict[str, Library]:
    """Record (one task per session) and build each library, or load a given one.

    Returns them by library key (:func:`library_draws`: the object's name, or
    ``name@seed`` per library seed). ``count`` = [done, total] is advanced for the
    progress display.
    """
    draws = library_draws(suite)
    given = {d.key: _given_library(d.name, d.spec) for d in draws if "library" in d.spec}
    sessions = [
        Task(f"library/{d.key}/session{k}", (d.name, d.spec, k))
        for d in draws
        if d.key not in given
        for k in range(_check_sessions(d.name, d.spec))
    ]
    count[1] += len(sessions)
    with executor.bind(None) as pool:
        built = pool.map(_session_task, sessions, on_done=on_done)
    return {
        d.key: given[d.key]
        if d.key in given
        else merge_libraries(
            [built[t.key] for t in sessions if t.key.startswith(f"library/{d.key}/")],
            BuildParams(),
        )
        for d in draws
    }


def _suite_setup(
    suite: dict[str, Any],
) -> tuple[tuple[float, float], ExecuteParams, dict[str, str], int, float]:
    """Return the suite's task distance, execution limits, sensing, tasks and clearance."""
    lo, hi = (float(v) for v in suite.get("distance", [3.0, 5.0]))
    monitor = str(suite.get("monitor", ExecuteParams().monitor))
    if monitor not in MONITORS:
        raise ConfigError("the suite", f"monitor {monitor!r} is not one of {MONITORS}", "fix it")
    replan_goal = str(suite.get("replan_goal", ExecuteParams().replan_goal))
    if replan_goal not in REPLAN_GOALS:
        raise ConfigError(
            "the suite",
            f"replan_goal {replan_goal!r} is not one of {REPLAN_GOALS}",
            "set replan_goal: strict (or relaxed, auto)",
        )
    learn = suite.get("learn", ExecuteParams().learn)
    if not isinstance(learn, bool):
        raise ConfigError("the suite", f"learn {learn!r:.40} is not true or false", "fix it")
    default = ExecuteParams()
    params = ExecuteParams(
        learn=learn,
        max_pushes=int(suite.get("max_pushes", default.max_pushes)),
        max_replans=int(suite.get("max_replans", default.max_replans)),
        monitor=Monitor(monitor),
        replan_goal=ReplanGoal(replan_goal),
        aim=float(suite.get("aim", default.aim)),
    )
    sensing = {
        n: str((spec or {}).get("sensing", Sensing.IDEAL)) for n, spec in suite["objects"].items()
    }
    return (
        (lo, hi),
        params,
        sensing,
        int(suite.get("tasks_per_scene", 4)),
        float(suite.get("clearance", 0.0)),
    )


FRESH_SEED = 7919  # round r's fresh tasks are drawn with the suite's seed + r × this


@dataclass
class Rounds:
    """What ``pushlog bench --rounds N`` produced: every run, and each round's libraries.

    ``libraries[name][r]`` is the library round r + 1 planned with (index 0: as recorded);
    the last one has every round's executions merged in.
    """

    runs: list[Run]
    libraries: dict[str, list[Library]]


def run_rounds(
    suite: dict[str, Any],
    rounds: int,
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> Rounds:
    """Learn from use: run the suite's tasks ``rounds`` times, updating the libraries.

    Each round runs pushlog's planner on the suite's tasks (the same every round) and on
    as many fresh ones (drawn anew each round), every execution logged and ingested; then
    each object's library is updated with that round's executed pushes (``build-library
    --update``: each push merges into the sequence it replayed) and the next round plans
    with the updated libraries. Task seeds are as in :func:`run_suite`; rows come in round,
    then suite order.

    Raises:
        ConfigError: on a malformed suite or ``rounds`` < 1.
    """
    _check_rounds(suite, rounds)
    executor = executor or LocalExecutor(1)
    seed = int(suite.get("seed", 0))
    distance, params, sensing, n_tasks, clearance = _suite_setup(suite)
    count = [0, 0]

    def one_done(key: str, _result: object) -> None:
        count[0] += 1
        if progress is not None:
            progress(key, count[0], count[1])

    libs = suite_libraries(suite, executor, count, one_done)
    history = {n: [lib] for n, lib in libs.items()}
    worlds, families = suite_scenes(suite)
    same = {
        (n, scene): tasks(world, lib, n_tasks, distance, seed, clearance)
        for n, lib in libs.items()
        for scene, world in worlds.items()
    }
    count[1] += rounds * 2 * n_tasks * len(same)
    runs: list[Run] = []
    draws, plan = {d.key: d for d in library_draws(suite)}, plan_params(suite)
    for r in range(1, rounds + 1):
        fresh = {
            (name, scene): tasks(
                worlds[scene], libs[name], n_tasks, distance, seed + r * FRESH_SEED, clearance
            )
            for name, scene in same
        }
        jobs, task_set_of = _round_jobs(r, same, fresh, seed)
        ctx = _Context(libs, worlds, families, params, sensing, plan, draws)
        with executor.bind(ctx) as pool:
            res = pool.map(_learning_task, jobs, on_done=one_done)
        parts: dict[str, list[LogPart]] = {n: [] for n in libs}
        for job in jobs:
            row, part = res[job.key]
            row.round, row.task_set = r, task_set_of[job.key]
            runs.append(row)
            if part is not None and part.trials:
                parts[row.object].append(part)
        _learn_round(libs, history, parts)
    return Rounds(runs, history)


def _check_rounds(suite: dict[str, Any], rounds: int) -> None:
    """Refuse what ``--rounds`` cannot learn from: no round, or a library per seed."""
    if rounds < 1:
        raise ConfigError("--rounds", f"{rounds} rounds", "pass --rounds 1 or more")
    if "library_seeds" in suite:
        raise ConfigError(
            "suite library_seeds",
            "--rounds learns one library per object; library seeds would need one curve each",
            "drop library_seeds from the suite for --rounds (or run one suite per seed)",
        )


def _learn_round(
    libs: dict[str, Library],
    history: dict[str, list[Library]],
    parts: dict[str, list[LogPart]],
) -> None:
    """Update each object's library with its round's executed pushes (``--update``'s rule)."""
    for name, got in parts.items():
        if got:
            ds = merge_parts(got, IngestParams())
            libs[name] = update_library(libs[name], ds, BuildParams())
        history[name].append(libs[name])


TaskPairs = list[tuple[np.ndarray, np.ndarray]]


def _round_jobs(
    r: int,
    same: dict[tuple[str, str], TaskPairs],
    fresh: dict[tuple[str, str], TaskPairs],
    seed: int,
) -> tuple[list[Task], dict[str, str]]:
    """Return round ``r``'s jobs (the suite's tasks, then fresh ones) and each one's task set."""
    jobs: list[Task] = []
    task_set_of: dict[str, str] = {}  # job key -> "same" or "fresh"
    for (name, scene), drawn in same.items():
        for task_set, pairs, task_seed in (
            ("same", drawn, seed),
            ("fresh", fresh[name, scene], seed + r * FRESH_SEED),
        ):
            for k, (start, goal) in enumerate(pairs):
                key = f"round{r}/{name}/{scene}/{task_set}{k}"
                task_set_of[key] = task_set
                jobs.append(
                    Task(key, (name, scene, k, start.tolist(), goal.tolist(), task_seed + k))
                )
    return jobs, task_set_of


def _given_library(name: str, spec: dict[str, Any]) -> Library:
    """Load an object's library named in the suite (``library: DIR``) instead of recording."""
    from pushlog.io.store.library import load_library, require_kept  # noqa: PLC0415

    lib = load_library(Path(str(spec["library"])))
    require_kept(lib, str(spec["library"]))
    if lib.object_name != name:
        raise ConfigError(
            f"suite objects.{name}",
            f"the library {spec['library']} is of the {lib.object_name}, not the {name}",
            f"name the object {lib.object_name} or give a library of the {name}",
        )
    return lib


def plan_params(suite: dict[str, Any]) -> PlanParams:
    """Return the planner parameters of a suite (``plan: {clearance: 0.1, …}``).

    Raises:
        ConfigError: on an unknown or malformed parameter.
    """
    given = suite.get("plan") or {}
    known = {f for f in PlanParams.__dataclass_fields__ if f not in ("extra_std", "time_limit_s")}
    if not isinstance(given, dict) or set(given) - known:
        raise ConfigError(
            "suite plan", f"unknown planner parameters in {given!r:.80}", f"use {sorted(known)}"
        )
    flags = [k for k, v in given.items() if isinstance(getattr(PlanParams(), k), bool)]
    if any(not isinstance(given[k], bool) for k in flags):  # bool("false") is True
        raise ConfigError("suite plan", f"{flags} take true or false", "e.g. mirror_twins: true")
    try:
        values = {k: type(getattr(PlanParams(), k))(v) for k, v in given.items()}
    except (TypeError, ValueError) as err:
        raise ConfigError("suite plan", f"malformed value ({err})", "give numbers") from err
    return PlanParams(**values)


def _planners(suite: dict[str, Any]) -> tuple[str, ...]:
    planners = suite.get("planners", list(PLANNERS))
    if not isinstance(planners, list) or not planners or set(planners) - set(PLANNERS):
        raise ConfigError(
            "suite planners", f"unknown planners {planners!r:.80}", f"use some of {PLANNERS}"
        )
    return tuple(p for p in PLANNERS if p in planners)


def suite_scenes(suite: dict[str, Any]) -> tuple[dict[str, World], dict[str, str]]:
    """Return the suite's worlds and families by scene name (files and generated scenes).

    Raises:
        ConfigError: on a missing scene file, a malformed generated scene or a name twice.
    """
    worlds: dict[str, World] = {}
    families: dict[str, str] = {}
    for k, entry in enumerate(suite["scenes"]):
        if isinstance(entry, dict):
            spec = spec_from(entry, f"suite scenes[{k}]")
            name, world, family = spec.name, generated_world(spec), spec.family
        else:
            world = load_world(Path(str(entry)))
            name = family = Path(str(entry)).stem
        if name in worlds:
            raise ConfigError(
                f"suite scenes[{k}]", f"scene {name!r} is listed twice", "give each once"
            )
        worlds[name], families[name] = world, family
    return worlds, families


PLANNERS = tuple(choices(Planner))


def _rate(rs: list[Run]) -> dict[str, Any]:
    ok = sum(r.success for r in rs)
    lo, hi = wilson(ok, len(rs))
    return {
        "runs": len(rs),
        "placed": ok,
        "success": ok / len(rs) if rs else math.nan,
        "ci95": [lo, hi],
    }


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def summary(runs: list[Run]) -> list[dict[str, Any]]:
    """Return one summary row per planner."""
    out = []
    for planner in dict.fromkeys(r.planner for r in runs):
        rs = [r for r in runs if r.planner == planner]
        executed = [r for r in rs if r.planned and r.first_plan_pushes > 0]
        out.append(
            {
                "planner": planner,
                **_rate(rs),
                "mean_pushes": _mean([r.pushes for r in rs]),
                "pushes_over_first_plan": _mean(
                    [r.pushes / r.first_plan_pushes for r in executed if r.success]
                ),
                "mean_replans": _mean([r.replans for r in rs]),
                "replans_by_cause": {
                    k: v for k, v in replan_causes(rs)[0].items() if k != "planner"
                },
                "collisions": int(sum(r.collisions for r in rs)),
                "approach_collisions": int(sum(r.approach_collisions for r in rs)),
                "push_collisions": int(sum(r.push_collisions for r in rs)),
                "mean_planning_time_s": _mean([r.planning_time_s for r in rs]),
            }
        )
    return out


def breakdown(runs: list[Run], key: str) -> list[dict[str, Any]]:
    """Return placed rates and collisions per value of ``key`` (object, family) and planner."""
    out: list[dict[str, Any]] = []
    for value in dict.fromkeys(getattr(r, key) for r in runs):
        for planner in PLANNERS:
            rs = [r for r in runs if r.planner == planner and getattr(r, key) == value]
            if rs:
                out.append(
                    {
                        key: value,
                        "planner": planner,
                        **_rate(rs),
                        "collisions": int(sum(r.collisions for r in rs)),
                        "mean_replans": _mean([r.replans for r in rs]),
                    }
                )
    return out


def per_seed(runs: list[Run]) -> list[dict[str, Any]]:
    """Return, per object and planner, the placed share of each library seed and its spread.

    Each row: the rate over all seeds, ``seeds`` (seed → placed share, runs, mean replans)
    and the lowest and highest share over the seeds. Empty when the runs have one seed.
    """
    if len({r.library_seed for r in runs}) < 2:
        return []
    out: list[dict[str, Any]] = []
    for name in dict.fromkeys(r.object for r in runs):
        for planner in PLANNERS:
            rs = [r for r in runs if r.planner == planner and r.object == name]
            if not rs:
                continue
            seeds = {
                seed: {**_rate(group), "mean_replans": _mean([r.replans for r in group])}
                for seed in sorted({r.library_seed for r in rs})
                for group in [[r for r in rs if r.library_seed == seed]]
            }
            shares = [v["success"] for v in seeds.values()]
            out.append(
                {
                    "object": name,
                    "planner": planner,
                    **_rate(rs),
                    "seeds": seeds,
                    "lowest": min(shares),
                    "highest": max(shares),
                }
            )
    return out


PREDICTED_BINS = (0.0, 0.5, 0.8, 0.95, 1.0 + 1e-9)  # reliability table of predicted P(place)


def calibration(runs: list[Run]) -> dict[str, Any] | None:
    """Return predicted against executed over the runs with a prediction (None: no run).

    Pushes: the mean predicted and the mean executed (every run, placed or not), their
    ratio; placing: the mean predicted probability, the placed share, the Brier score
    (mean squared difference of predicted probability and outcome) and a reliability table
    (runs, mean predicted, placed share per bin of predicted probability).
    """
    rs = [r for r in runs if not math.isnan(r.predicted_p)]
    if not rs:
        return None
    p = np.array([r.predicted_p for r in rs])
    ok = np.array([float(r.success) for r in rs])
    predicted = float(np.mean([r.predicted_pushes for r in rs]))
    executed = float(np.mean([r.pushes for r in rs]))
    table = []
    for lo, hi in itertools.pairwise(PREDICTED_BINS):
        inside = (p >= lo) & (p < hi)
        if inside.any():
            table.append(
                {
                    "from": lo,
                    "to": min(hi, 1.0),
                    "runs": int(inside.sum()),
                    "predicted": float(p[inside].mean()),
                    "placed": float(ok[inside].mean()),
                }
            )
    return {
        "runs": len(rs),
        "predicted_pushes": predicted,
        "executed_pushes": executed,
        "pushes_ratio": predicted / executed if executed else math.nan,
        "predicted_p": float(p.mean()),
        "placed": float(ok.mean()),
        "brier": float(np.mean((p - ok) ** 2)),
        "reliability": table,
    }


def _calibration_lines(runs: list[Run]) -> list[str]:
    cal = calibration(runs)
    if cal is None:
        return []
    lines = [
        "",
        "## Predicted against executed",
        "",
        (
            f"{cal['runs']} runs, each first plan predicted over the suite's `predict` model "
            f"executions: pushes {cal['predicted_pushes']:.1f} predicted, "
            f"{cal['executed_pushes']:.1f} executed (× {cal['pushes_ratio']:.2f}); placed "
            f"{100 * cal['predicted_p']:.0f} % predicted, {100 * cal['placed']:.0f} % "
            f"executed; Brier score {cal['brier']:.3f}."
        ),
        "",
        "| predicted P(place) | runs | mean predicted | placed |",
        "|---|---|---|---|",
    ]
    lines += [
        f"| {b['from']:.2f}–{b['to']:.2f} | {b['runs']} | {100 * b['predicted']:.0f} % "
        f"| {100 * b['placed']:.0f} % |"
        for b in cal["reliability"]
    ]
    return lines


def replan_causes(runs: list[Run]) -> list[dict[str, Any]]:
    """Return the mean replans per run by cause (REPLAN_CAUSES), per planner."""
    out: list[dict[str, Any]] = []
    for planner in dict.fromkeys(r.planner for r in runs):
        rs = [r for r in runs if r.planner == planner]
        counts = Counter(c for r in rs for c in filter(None, r.replan_causes.split("; ")))
        out.append({"planner": planner, **{c: counts[c] / len(rs) for c in REPLAN_CAUSES}})
    return out


def failure_reason(r: Run) -> str:
    """Return a failed run's reason with its numbers removed, so that equal causes count once."""
    text = r.reason if r.planned else f"no first plan: {r.reason}"
    if r.hemmed_in:  # the planner's long explanation, shortened
        text = text.partition("(")[0].rstrip() + ": hemmed in (no sequence achievable from it)"
    text = re.sub(r"-?\d+(\.\d+)?", "#", text)
    return text[:120]


def failures(runs: list[Run]) -> list[dict[str, Any]]:
    """Return failed runs counted by reason, per planner, most frequent first."""
    out: list[dict[str, Any]] = []
    for planner in PLANNERS:
        counts = Counter(failure_reason(r) for r in runs if r.planner == planner and not r.success)
        out.extend({"planner": planner, "reason": k, "runs": n} for k, n in counts.most_common())
    return out


def collisions(runs: list[Run]) -> list[dict[str, Any]]:
    """Return collision onsets counted by planner, phase, body and what was hit."""
    counts: Counter[tuple[str, str, str, str]] = Counter()
    for r in runs:
        for hit in filter(None, r.hits.split("; ")):
            m = re.match(r"(\w+):(\w+)>(.+?)(?: \d+)?@", hit)
            if m:
                counts[(r.planner, m[1], m[2], m[3])] += 1
    return [
        {"planner": p, "phase": ph, "body": b, "hit": h, "onsets": n}
        for (p, ph, b, h), n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
    ]


def paired(runs: list[Run]) -> dict[str, Any]:
    """Compare the planners on the same tasks: placed by both, by one, by neither.

    The p-value is McNemar's exact test (a two-sided binomial test on the tasks only one
    planner placed).
    """
    by_task: dict[tuple[str, int, str, int], dict[str, bool]] = {}
    for r in runs:
        by_task.setdefault((r.object, r.library_seed, r.scene, r.task), {})[r.planner] = r.success
    both = [t for t in by_task.values() if len(t) == len(PLANNERS)]
    only_p = sum(t["pushlog"] and not t["baseline"] for t in both)
    only_b = sum(t["baseline"] and not t["pushlog"] for t in both)
    p = binomtest(only_p, only_p + only_b).pvalue if only_p + only_b else 1.0
    return {
        "tasks": len(both),
        "both": sum(t["pushlog"] and t["baseline"] for t in both),
        "only_pushlog": only_p,
        "only_baseline": only_b,
        "neither": sum(not t["pushlog"] and not t["baseline"] for t in both),
        "mcnemar_p": float(p),
    }


def _ci(s: dict[str, Any]) -> str:
    lo, hi = s["ci95"]
    return f"{100 * s['success']:.0f} % ({100 * lo:.0f}–{100 * hi:.0f} %)"


def _seed_lines(runs: list[Run]) -> list[str]:
    """Return the summary's per-library-seed section (none for a single seed)."""
    spread = per_seed(runs)
    if not spread:
        return []
    lines: list[str] = []
    seeds = list(spread[0]["seeds"])
    lines += [
        "",
        "## Per library seed",
        "",
        "| object | planner | all seeds (95 % CI) | "
        + " | ".join(f"seed {k}" for k in seeds)
        + " | spread |",
        "|---|---|---|" + "---|" * (len(seeds) + 1),
    ]
    lines += [
        f"| {b['object']} | {b['planner']} | {_ci(b)} | "
        + " | ".join(
            f"{100 * b['seeds'][k]['success']:.0f} % ({b['seeds'][k]['runs']})"
            if k in b["seeds"]
            else "–"
            for k in seeds
        )
        + f" | {100 * b['lowest']:.0f}–{100 * b['highest']:.0f} % |"
        for b in spread
    ]
    lines += [
        "",
        (
            "Each object's library recorded once per seed (`library_seeds`), the same tasks "
            "with each; placed share per seed (runs), and its lowest–highest over the seeds."
        ),
    ]
    return lines


def summary_markdown(runs: list[Run]) -> str:
    """Return ``summary.md``: overall, per object and family, failures, collisions, pairs."""
    lines = [
        *_overall_lines(runs),
        *_breakdown_lines(runs),
        *_seed_lines(runs),
        *_calibration_lines(runs),
        *_cause_lines(runs),
        *_pair_lines(runs),
        *_failure_lines(runs),
    ]
    return "\n".join(lines) + "\n"


def _overall_lines(runs: list[Run]) -> list[str]:
    """Return the table of each planner's totals and its note."""
    rows = summary(runs)
    lines = [
        (
            "| planner | runs | placed (95 % CI) | mean pushes | executed / first plan "
            "| mean replans | collisions (approach + push) | mean planning time |"
        ),
        "|---|---|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {s['planner']} | {s['runs']} | {_ci(s)} | {s['mean_pushes']:.1f} "
        f"| {s['pushes_over_first_plan']:.2f} | {s['mean_replans']:.2f} "
        f"| {s['collisions']} ({s['approach_collisions']} + {s['push_collisions']}) "
        f"| {s['mean_planning_time_s']:.2f} s |"
        for s in rows
    ]
    lines += [
        "",
        (
            f"The paper's robot replanned {PAPER_MEAN_REPLANS} times on average in its three "
            "showcase runs. *executed / first plan*: pushes executed over the first plan's, "
            "mean over placed runs."
        ),
    ]
    return lines


def _breakdown_lines(runs: list[Run]) -> list[str]:
    """Return the per-object and per-family tables."""
    lines: list[str] = []
    for key, title in (("object", "Per object"), ("family", "Per scene family")):
        lines += [
            "",
            f"## {title}",
            "",
            f"| {key} | planner | runs | placed (95 % CI) | mean replans | collisions |",
            "|---|---|---|---|---|---|",
        ]
        lines += [
            f"| {b[key]} | {b['planner']} | {b['runs']} | {_ci(b)} | {b['mean_replans']:.2f} "
            f"| {b['collisions']} |"
            for b in breakdown(runs, key)
        ]
    return lines


def _cause_lines(runs: list[Run]) -> list[str]:
    """Return the table of replans by cause."""
    lines: list[str] = []
    lines += [
        "",
        "## Replans by cause",
        "",
        "| planner | " + " | ".join(REPLAN_CAUSES) + " |",
        "|---|" + "---|" * len(REPLAN_CAUSES),
    ]
    lines += [
        f"| {c['planner']} | " + " | ".join(f"{c[k]:.2f}" for k in REPLAN_CAUSES) + " |"
        for c in replan_causes(runs)
    ]
    lines += [
        "",
        (
            "Mean per run. *deviation*: the monitor flagged the outcome; *not achievable*: the "
            "next step failed the achievability test from where the object rested; "
            "*unreachable*: the robot found no path to the next push's start; *plan used up*: "
            "the plan ended short of the goal."
        ),
    ]
    return lines


def _pair_lines(runs: list[Run]) -> list[str]:
    """Return the paired comparison of the planners on the same tasks."""
    pair = paired(runs)
    return [
        "",
        "## Paired on the same tasks",
        "",
        (
            f"{pair['tasks']} tasks: both placed {pair['both']}, only pushlog "
            f"{pair['only_pushlog']}, only the baseline {pair['only_baseline']}, neither "
            f"{pair['neither']} (McNemar exact p = {pair['mcnemar_p']:.2g})."
        ),
    ]


def _failure_lines(runs: list[Run]) -> list[str]:
    """Return the failures by reason and the collision onsets."""
    lines = ["", "## Failures by reason", "", "| planner | runs | reason |", "|---|---|---|"]
    lines += [f"| {f['planner']} | {f['runs']} | {f['reason']} |" for f in failures(runs)]
    lines += [
        "",
        "## Collision onsets",
        "",
        "| planner | phase | body | hit | onsets |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {c['planner']} | {c['phase']} | {c['body']} | {c['hit']} | {c['onsets']} |"
        for c in collisions(runs)
    ]
    lines += ["", "Each onset with its step and the clearance the plan left: `hits` in runs.csv."]
    return lines


def write_runs_csv(runs: list[Run], path: Path) -> None:
    """Write one row per run (every field of :class:`Run`)."""
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(asdict(runs[0]).keys()) if runs else ["planner"])
        w.writeheader()
        for r in runs:
            w.writerow(asdict(r))


def write_bench(
    runs: list[Run],
    out: Path,
    *,
    overwrite: bool = False,
    suite: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Write ``runs.csv``, ``summary.md`` and ``bench.json`` into ``out``; return the summary.

    ``bench.json``: the suite as run (``suite``), the pushlog version and the versions of
    the packages results depend on (:func:`pushlog.package_versions`).
    """
    from pushlog.io.atomic import atomic_path  # noqa: PLC0415

    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        write_runs_csv(runs, tmp / "runs.csv")
        (tmp / "summary.md").write_text(summary_markdown(runs))
        made = {"packages": pushlog.package_versions(), "suite": suite}
        (tmp / "bench.json").write_text(json.dumps(made, indent=2, sort_keys=True, default=str))
    return {
        "summary": summary(runs),
        "per_object": breakdown(runs, "object"),
        "per_family": breakdown(runs, "family"),
        "per_library_seed": per_seed(runs),
        "calibration": calibration(runs),
        "paired": paired(runs),
        "failures": failures(runs),
        "collisions": collisions(runs),
    }
