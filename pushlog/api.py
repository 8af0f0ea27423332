"""The Python API behind the CLI: one function per command, from paths in to artifacts out.

Each function loads its inputs, checks them, calls one stage and saves its output
atomically; the CLI only parses arguments and reports what came back, so a Python user gets
exactly what ``pushlog <command>`` does::

    from pushlog import api
    plan = api.plan_to_file(Path("libs/chair"), Path("datasets/maps/small_room.yaml"),
                            (1.5, 1.5, 0.0), (4.2, 2.0, 1.0), out=Path("plan.mcap"))

The simulator (pybullet) is imported only by the functions that run it.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

import pushlog
from pushlog.errors import OutputExistsError, PushlogError
from pushlog.io.atomic import OutputKindError, check_target
from pushlog.io.store import content_hash
from pushlog.io.store.library import (
    load_library,
    load_library_snapshot,
    require_kept,
    save_library,
)
from pushlog.io.store.plan import plan_inputs, provenance, read_plan, write_plan
from pushlog.planning.planner import plan_shortest
from pushlog.planning.rrt import PlanParams
from pushlog.planning.world import World, load_world
from pushlog.shipped import resolve, shipped
from pushlog.types.library import Library
from pushlog.types.plan import Plan, Status

# each command's own stages are imported by its function: `pushlog plan` does not load the
# ingest stages (scipy.stats alone takes a second to import) nor pandas
if TYPE_CHECKING:
    from pushlog.evaluate import EvaluateParams, Evaluation
    from pushlog.execution.policy import ExecuteParams, Execution
    from pushlog.ingest import IngestParams
    from pushlog.io.live import LiveLog
    from pushlog.io.topicmap import TopicMap
    from pushlog.library.build import BuildParams
    from pushlog.parallel import Executor
    from pushlog.pipeline import Report, Runner
    from pushlog.types.trials import TrialsDataset

Pose = tuple[float, float, float]
DEMO_PIPELINE = shipped("pipelines/demo.yaml")  # in the package: the demo runs anywhere
DEMO_MARKER = "pushlog-demo.json"  # marks a directory `pushlog demo --force` may replace


def ingest_logs(
    patterns: Iterable[str],
    topic_map: TopicMap,
    out: Path,
    params: IngestParams,
    *,
    executor: Executor | None = None,
    force: bool = False,
    progress: Callable[[str, int, int], None] | None = None,
    started: Callable[[int], None] | None = None,
) -> TrialsDataset:
    """Ingest logs (files, bag directories, directories of logs, globs) into ``out``.

    ``started`` is told how many logs there are before the first is read.
    """
    from pushlog.ingest import ingest  # noqa: PLC0415
    from pushlog.io.reader import expand_logs  # noqa: PLC0415
    from pushlog.io.store.trials import save_trials  # noqa: PLC0415

    check_target(out, overwrite=force)
    paths = expand_logs(patterns)
    if started is not None:
        started(len(paths))
    ds = ingest(paths, topic_map, params, progress=progress, executor=executor)
    ds.params = {"ingest": asdict(params), "topic_map": asdict(topic_map)}
    save_trials(ds, out, overwrite=force)
    return ds


def build_library_dir(
    trials: Path, out: Path, params: BuildParams, *, force: bool = False
) -> Library:
    """Build a library from a trials dataset into ``out``."""
    from pushlog.io.store.trials import load_trials  # noqa: PLC0415
    from pushlog.library.build import build_library  # noqa: PLC0415

    check_target(out, overwrite=force)
    lib = build_library(load_trials(trials), params)
    save_library(lib, out, overwrite=force)
    return lib


def update_library_dir(
    library: Path, new_trials: Path, params: BuildParams, out: Path | None, *, force: bool = False
) -> Library:
    """Merge a trials dataset into a library, in place or into ``out``."""
    from pushlog.io.store.trials import load_trials  # noqa: PLC0415
    from pushlog.library.build import update_library  # noqa: PLC0415

    lib = update_library(load_library(library), load_trials(new_trials), params)
    save_library(lib, out or library, overwrite=True if out is None else force)
    return lib


def load_planning_inputs(library_path: Path, map_path: Path) -> tuple[Library, World]:
    """Load a library that has reliable sequences, and the map to plan in.

    Raises:
        PushlogError: on a missing, damaged or unusable library or map.
    """
    lib = load_library(library_path)
    require_kept(lib, library_path)
    return lib, load_world(map_path)


def _finite_pose(name: str, pose: Sequence[float]) -> None:
    if not all(math.isfinite(v) for v in pose):
        raise PushlogError(f"{name} must be finite numbers, got {list(pose)}; pass X Y THETA")


def plan_to_file(
    library_path: Path,
    map_path: Path,
    start: Pose,
    goal: Pose,
    params: PlanParams | None = None,
    seed: int = 0,
    tries: int = 1,
    robot_start: Pose | None = None,
    out: Path | None = None,
    *,
    tree: bool = False,
    force: bool = False,
) -> Plan:
    """Plan from ``start`` to ``goal``; write an EXACT plan to ``out`` with its provenance."""
    if out is not None:
        check_target(out, overwrite=force)
    for name, pose in (("--start", start), ("--goal", goal), ("--robot-start", robot_start)):
        if pose is not None:
            _finite_pose(name, pose)
    # the library with the hash of exactly what was read: a `build-library --force` that
    # replaces it meanwhile must not give a plan one library's steps and the other's hash
    lib, library_sha256 = load_library_snapshot(library_path)
    require_kept(lib, library_path)
    world = load_world(map_path)
    result = plan_shortest(
        world, lib, start, goal, params or PlanParams(), seed, tries, robot_start=robot_start
    )
    if out is not None and result.status is Status.EXACT:
        meta = provenance(
            library_path, map_path, lib.object_name, result.params, library_sha256=library_sha256
        )
        write_plan(out, result, lib, world, meta, tree=tree, overwrite=force)
    return result


def execute_plan(
    plan_file: Path | None,
    params: ExecuteParams,
    *,
    library_path: Path | None = None,
    map_path: Path | None = None,
    start: Pose | None = None,
    goal: Pose | None = None,
    seed: int = 0,
    out: Path | None = None,
    force: bool = False,
    plan_params: PlanParams | None = None,
    live: LiveLog | None = None,
) -> Execution:
    """Execute a plan file (or plan from ``start`` to ``goal`` first) in pybullet.

    A plan file's library and map are found and verified (:func:`plan_inputs`); ``out`` is
    the execution log; ``plan_params`` are the (re)planner's (default: the paper's);
    ``live`` an open :class:`pushlog.io.live.LiveLog` the run is published to.

    Raises:
        PushlogError: on missing inputs, a library that is not the plan's, or no first plan.
    """
    from pushlog.execution.policy import first_plan  # noqa: PLC0415
    from pushlog.sim.executor import execute  # noqa: PLC0415 - imports pybullet

    if out is not None:
        check_target(out, overwrite=force)
    first: Plan | None = None
    if plan_file is not None:
        stored = read_plan(plan_file)
        library_path, map_path = plan_inputs(plan_file, stored, library_path, map_path)
        first = stored.to_plan(seed)
        s, g = first.start, first.goal
    elif library_path is None or map_path is None or start is None or goal is None:
        raise PushlogError("give a PLAN file, or --library, --map, --start and --goal")
    else:
        s, g = np.array(start), np.array(goal)
    for name, p in (("library", library_path), ("map", map_path)):
        if not p.exists():
            raise PushlogError(f"{p}: the {name} does not exist; pass --{name}")
    lib, sha = load_library_snapshot(library_path)
    require_kept(lib, library_path)
    world = load_world(map_path)
    recorded = stored.metadata.get("library_sha256") if plan_file is not None else None
    if recorded and sha != recorded and content_hash(library_path / "manifest.json") != recorded:
        # verified by plan_inputs, then replaced before it was read (a `build-library --force`)
        raise PushlogError(
            f"{library_path}: the library changed after it was checked against {plan_file} "
            "(another pushlog replaced it); run the command again, or plan again"
        )
    plan_params = plan_params or PlanParams()
    if first is None:
        first = first_plan(world, lib, s, g, plan_params, params, seed)
        if first.status is not Status.EXACT:
            raise PushlogError(f"no plan to execute: {first.status.value}: {first.message}")
    return execute(
        world, lib, s, g, first, params, plan_params, seed, out, overwrite=force, live=live
    )


def evaluate_to_dir(
    library_path: Path,
    map_path: Path,
    out: Path,
    start: Pose | None,
    params: EvaluateParams,
    *,
    executor: Executor,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> Evaluation:
    """Run the proficiency evaluation of a library in a map and write it into ``out``."""
    from pushlog.evaluate import evaluate, write_evaluation  # noqa: PLC0415

    check_target(out, overwrite=force)
    lib, world = load_planning_inputs(library_path, map_path)
    ev = evaluate(world, lib, start, params, progress=progress, executor=executor)
    ev.params.update(
        {
            "library": str(library_path),
            "map": str(map_path),
            "executor": executor.name,
            "workers": executor.workers,
        }
    )
    write_evaluation(ev, out, overwrite=force)
    return ev


def demo(
    out: Path,
    runner: Runner,
    report: Report,
    *,
    trials: int = 8,
    quick: bool = False,
    force: bool = False,
) -> dict[str, list[str]]:
    """Run the demo pipeline (``pipelines/demo.yaml``) into ``out``, from scratch.

    ``quick`` selects the pipeline's ``quick`` profile; ``runner`` runs one pushlog command
    line (the CLI passes itself).

    Raises:
        OutputExistsError: if ``out`` exists and not ``force``.
        PushlogError: if the demo's pipeline or one of its inputs is missing from the package.
    """
    from pushlog.pipeline import load_pipeline, run_pipeline  # noqa: PLC0415

    if not DEMO_PIPELINE.is_file():
        raise PushlogError(
            f"{DEMO_PIPELINE}: the demo's pipeline is missing from the installed package; "
            "reinstall pushlog (pip install --force-reinstall pushlog)"
        )
    overrides: dict[str, str | list[str]] = {"dir": str(out)}
    if not quick:
        overrides["trials"] = str(trials)
    stages = load_pipeline(DEMO_PIPELINE, profile="quick" if quick else None, overrides=overrides)
    # every input first: nothing is removed for a demo that cannot run
    made = {s.out for s in stages if s.out is not None}
    for dep in (d for s in stages for d in s.deps if d not in made):
        if not resolve(dep).exists():
            raise PushlogError(
                f"{dep}: an input of the demo is missing from the installed package; "
                "reinstall pushlog (pip install --force-reinstall pushlog)"
            )
    marker = out / DEMO_MARKER
    if out.exists() or out.is_symlink():
        if not force:
            raise OutputExistsError(out)
        if not out.is_dir() or (any(out.iterdir()) and not marker.is_file()):
            raise OutputKindError(out, f"it is not a pushlog demo directory (no {DEMO_MARKER})")
        report(f"replacing {out}/ (--force)")
        shutil.rmtree(out)
    out.mkdir(parents=True)
    marker.write_text(
        json.dumps({"pushlog_version": pushlog.__version__, "quick": quick, "trials": trials})
        + "\n"
    )
    return run_pipeline(stages, runner, report)


def export_tum(source: Path, out: Path, topic_map: TopicMap, *, force: bool = False) -> list[Path]:
    """Export the robot's and the object's trajectories in the map frame as TUM files.

    ``source`` is a trials dataset (``trial_0000_robot.tum``, ``trial_0000_chair.tum``, … per
    kept trial) or a log (``robot.tum`` and ``OBJECT.tum`` over the whole log, the roles
    found by ``topic_map``; a log with resets between trials gives ``robot_000.tum``,
    ``robot_001.tum``, … one per stretch of motion). Returns the files written.

    Raises:
        PushlogError: on an unreadable source or an existing ``out`` without ``force``.
    """
    from pushlog.geometry.se2 import motion_segments  # noqa: PLC0415
    from pushlog.io.detect import topic_map_of  # noqa: PLC0415
    from pushlog.io.extract import extract  # noqa: PLC0415
    from pushlog.io.reader import open_log  # noqa: PLC0415
    from pushlog.io.store.trials import load_trials  # noqa: PLC0415
    from pushlog.io.tum import Track, write_tum_dir  # noqa: PLC0415

    check_target(out, overwrite=force)
    if (source / "manifest.json").is_file():
        ds = load_trials(source)
        name = ds.obj.name if ds.obj is not None else "object"
        tracks = [
            Track(f"trial_{k:04d}_{role}", t.t_ns, poses)
            for k, t in enumerate(ds.trials)
            for role, poses in (("robot", t.robot_in_map), (name, t.object_in_map))
        ]
    else:
        with open_log(source) as reader:
            ex = extract(reader, topic_map_of(topic_map, reader)[0])
        tracks = []
        for name, track in (("robot", ex.robot), (ex.object_name, ex.object)):
            # one file per stretch of motion: a reset between trials (a gap, a teleport) is
            # not motion, and a trajectory tool reads one file as one continuous path
            parts = motion_segments(track.t_ns, track.poses)
            for k, seg in enumerate(parts):
                label = name if len(parts) == 1 else f"{name}_{k:03d}"
                tracks.append(Track(label, track.t_ns[seg], track.poses[seg]))
    return write_tum_dir(out, tracks, overwrite=force)
