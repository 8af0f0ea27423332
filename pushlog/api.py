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
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import pushlog
from pushlog.errors import OutputExistsError, PushlogError
from pushlog.execution import EXECUTE_IMPROVE, EXECUTE_RISK_WEIGHT
from pushlog.io.atomic import OutputKindError, atomic_path, check_target
from pushlog.io.logformat import LogFormat, format_for_path
from pushlog.io.maps import load_world
from pushlog.io.store import content_hash
from pushlog.io.store.library import (
    load_library,
    load_library_snapshot,
    require_kept,
    save_library,
)
from pushlog.io.store.plan import plan_inputs, provenance, read_plan, write_plan
from pushlog.library.gaps import library_gaps
from pushlog.library.mirror import planning_library
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan_shortest
from pushlog.planning.world import World
from pushlog.shipped import resolve, shipped
from pushlog.types.library import TWIN_ID_OFFSET, Library
from pushlog.types.plan import Plan, Status

# each command's own stages are imported by its function: `pushlog plan` does not load the
# ingest stages (scipy.stats alone takes a second to import) nor pandas
if TYPE_CHECKING:
    from pushlog.apps.evaluate import Evaluation
    from pushlog.apps.ingest import IngestParams
    from pushlog.apps.params import EvaluateParams
    from pushlog.apps.pipeline import Report, Runner
    from pushlog.apps.review import Review
    from pushlog.execution.params import ExecuteParams
    from pushlog.execution.policy import Execution
    from pushlog.io.live import LiveLog
    from pushlog.io.topicmap import TopicMap
    from pushlog.library.build import BuildParams
    from pushlog.parallel import Executor
    from pushlog.planning.scenes import SceneSpec
    from pushlog.sim.params import RecordParams
    from pushlog.sim.suggest import Suggestion
    from pushlog.types.trials import TrialsDataset

Pose = tuple[float, float, float]
DEMO_PIPELINE = shipped("pipelines/demo.yaml")  # in the package: the demo runs anywhere
DEMO_MARKER = "pushlog-demo.json"  # marks a directory `pushlog demo --force` may replace


def _log_fields(out: Path, fmt: LogFormat, storage: str) -> dict[str, object]:
    ros2 = fmt is LogFormat.ROS2
    return {"out": str(out), "format": fmt.value, **({"storage": storage} if ros2 else {})}


def record_log(
    params: RecordParams,
    out: Path,
    fmt: LogFormat | None = None,
    demonstrations: Sequence[Path] = (),
    *,
    resume: bool = False,
    force: bool = False,
    storage: str = "mcap",
    live: LiveLog | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, object]:
    """``pushlog record``: one session into the log ``out``; return its summary.

    ``fmt`` None: from the name of ``out``. The summary is what ``--json`` prints (the
    log, its format, trials, configurations, messages, wall time).
    """
    from pushlog.sim.configurations import load_configurations  # noqa: PLC0415
    from pushlog.sim.recorder import check_record_args, record  # noqa: PLC0415 - pybullet

    n_given = len(load_configurations(demonstrations, 0))
    check_record_args(params, out, n_given, resume=resume, overwrite=force)
    log_format = fmt or format_for_path(out)
    session, messages, wall = record(
        params,
        out,
        log_format,
        resume=resume,
        overwrite=force,
        demonstrations=demonstrations,
        progress=progress,
        storage=storage,
        live=live,
    )
    return _log_fields(out, log_format, storage) | {
        "trials": session.done,
        "configurations": len(session.configurations),
        "messages": messages,
        "wall_time_s": round(wall, 3),
    }


def record_log_sessions(
    params: RecordParams,
    sessions: int,
    out: Path,
    executor: Executor,
    fmt: LogFormat | None = None,
    demonstrations: Sequence[Path] = (),
    *,
    resume: bool = False,
    force: bool = False,
    storage: str = "mcap",
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, object]:
    """``pushlog record --sessions N``: N sessions in parallel, one log each in the folder ``out``.

    Returns the summary ``--json`` prints (the logs, their format, trials).
    """
    from pushlog.sim.recorder import record_sessions  # noqa: PLC0415 - imports pybullet

    log_format = fmt or LogFormat.MCAP
    done = record_sessions(
        params,
        sessions,
        out,
        log_format,
        executor,
        resume=resume,
        overwrite=force,
        demonstrations=demonstrations,
        progress=progress,
        storage=storage,
    )
    return _log_fields(out, log_format, storage) | {
        "sessions": [str(d[0]) for d in done],
        "trials": sum(d[1] for d in done),
    }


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
    from pushlog.apps.ingest import ingest  # noqa: PLC0415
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
    predict: int = 0,
) -> Plan:
    """Plan from ``start`` to ``goal``; write an EXACT plan to ``out`` with its provenance.

    ``predict`` > 0: the plan's ``params["prediction"]`` is what executing it takes over that
    many model executions (:func:`pushlog.execution.predict.predict_execution`, with
    ``pushlog execute``'s parameters).
    """
    if out is not None:
        check_target(out, overwrite=force)
    for name, pose in (("--start", start), ("--goal", goal), ("--robot-start", robot_start)):
        if pose is not None:
            _finite_pose(name, pose)
    service = PlanService(library_path, map_path)
    return service.plan(
        start, goal, params, seed, tries, robot_start, out, tree=tree, force=force, predict=predict
    )


def execute_plan_params() -> PlanParams:
    """Return the (re)planner parameters of ``pushlog execute``.

    The anytime mode with a push-risk cost (:data:`pushlog.execution.EXECUTE_IMPROVE`,
    ``EXECUTE_RISK_WEIGHT``): what plan --predict's model executions replan with too.
    """
    return PlanParams(improve=EXECUTE_IMPROVE, risk_weight=EXECUTE_RISK_WEIGHT)


def _predict(world: World, lib: Library, plan: Plan, runs: int, seed: int) -> dict[str, object]:
    """Return the prediction of ``plan``'s execution with ``pushlog execute``'s parameters."""
    from pushlog.execution.params import ExecuteParams  # noqa: PLC0415
    from pushlog.execution.predict import predict_execution  # noqa: PLC0415

    made = predict_execution(world, lib, plan, ExecuteParams(), execute_plan_params(), runs, seed)
    return {**made.to_json(), "execute": "pushlog execute's defaults"}


# what a request to PlanService.answer may hold (`pushlog serve`), with the plan options'
# limits of `pushlog plan`
_INT_FIELDS = {"seed": (0, 2**32 - 1), "tries": (1, 100), "improve": (0, 10_000_000)}
_INT_FIELDS["node_cap"] = (1, 10_000_000)
_FLOAT_FIELDS = {"risk_weight": (0.0, 100.0), "time_limit": (1e-3, 3600.0)}
_FLOAT_FIELDS["clearance"] = (0.0, 5.0)
_POSE_FIELDS = ("start", "goal", "robot_start")
REQUEST_FIELDS = frozenset(
    {"id", "out", "force", "tree", *_POSE_FIELDS, *_INT_FIELDS, *_FLOAT_FIELDS}
)


@dataclass(frozen=True, slots=True)
class _Request:
    start: Pose
    goal: Pose
    robot_start: Pose | None
    params: PlanParams
    seed: int
    tries: int
    out: Path | None
    force: bool
    tree: bool


class PlanService:
    """A planner with its library and map loaded once: what ``pushlog serve`` runs.

    For a robot's driver that plans again and again in one map: the library, the map and
    its distance field are read and checked once, and each :meth:`plan` costs only the
    planning. :meth:`plan` is :func:`plan_to_file`'s planning (the same result for the same
    arguments); :meth:`answer` takes a request as JSON data (``pushlog serve``'s protocol,
    docs/commands.md) and always returns an answer, an ``error`` for bad input::

        service = api.PlanService(Path("libs/chair"), Path("datasets/maps/small_room.yaml"))
        plan = service.plan((1.5, 1.5, 0.0), (4.2, 2.0, 1.0))
        service.answer({"id": 7, "start": [1.5, 1.5, 0], "goal": [4.2, 2, 1], "improve": 3000})

    Raises (constructor):
        PushlogError: a missing or damaged library or map, a library with no reliable push.
    """

    def __init__(self, library_path: Path, map_path: Path) -> None:
        """Load and check the library and the map."""
        self.library_path, self.map_path = Path(library_path), Path(map_path)
        # the library with the hash of exactly what was read: a `build-library --force` that
        # replaces it meanwhile must not give a plan one library's steps and the other's hash
        self.library, self.library_sha256 = load_library_snapshot(self.library_path)
        require_kept(self.library, self.library_path)
        self.world = load_world(self.map_path)
        self.requests = 0
        # what the library lacks for the closed loop: in every plan's params (and its file)
        self.gaps = [asdict(g) for g in library_gaps(self.library)]

    def plan(
        self,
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
        predict: int = 0,
    ) -> Plan:
        """Plan from ``start`` to ``goal``; write an EXACT plan to ``out`` (atomically).

        ``predict`` > 0: predict the plan's execution over that many model runs
        (:func:`plan_to_file`).
        """
        if out is not None:
            check_target(out, overwrite=force)
        for name, pose in (("start", start), ("goal", goal), ("robot_start", robot_start)):
            if pose is not None:
                _finite_pose(name, pose)
        params = params or PlanParams()
        lib, world = planning_library(self.library, params.mirror_twins), self.world
        result = plan_shortest(
            world, lib, start, goal, params, seed, tries, robot_start=robot_start
        )
        if self.gaps:
            result = replace(result, params={**result.params, "library_gaps": self.gaps})
        if predict > 0 and result.status is Status.EXACT:
            result = replace(
                result,
                params={**result.params, "prediction": _predict(world, lib, result, predict, seed)},
            )
        if out is not None and result.status is Status.EXACT:
            meta = provenance(
                self.library_path,
                self.map_path,
                lib.object_name,
                result.params,
                library_sha256=self.library_sha256,
            )
            write_plan(out, result, lib, world, meta, tree=tree, overwrite=force)
        return result

    def answer(self, request: object) -> dict[str, object]:
        """Answer one request: the plan's ``pushlog plan --json`` summary, or an ``error``.

        ``request`` is a JSON object: ``start`` and ``goal`` ([x, y, θ], map frame), and
        optionally ``id`` (echoed), ``seed``, ``tries``, ``improve``, ``risk_weight``,
        ``node_cap``, ``time_limit``, ``clearance``, ``robot_start``, ``out`` (a plan file
        to write), ``force``, ``tree``. The answer has ``ok`` (an EXACT plan), and the
        plan's fields, or ``error``: one line naming the field, the value and the fix.
        """
        self.requests += 1
        ident = request.get("id") if isinstance(request, dict) else None
        try:
            req = self._parse(request)
            out = req.out
            plan = self.plan(
                req.start, req.goal, req.params, req.seed, req.tries, req.robot_start, out,
                tree=req.tree, force=req.force,
            )  # fmt: skip
        except PushlogError as err:
            return {"id": ident, "ok": False, "error": " ".join(str(err).split())}
        return {
            "id": ident,
            "ok": plan.status is Status.EXACT,
            **plan.to_json(),
            "out": str(out) if out is not None and plan.status is Status.EXACT else None,
        }

    def _parse(self, request: object) -> _Request:
        where = f"request {self.requests}"
        if not isinstance(request, dict):
            raise PushlogError(f"{where}: expected a JSON object, got {type(request).__name__}")
        unknown = sorted(set(request) - REQUEST_FIELDS)
        if unknown:
            raise PushlogError(f"{where}: unknown field(s) {unknown}; use {sorted(REQUEST_FIELDS)}")
        start, goal = (_pose_field(where, request, k, required=True) for k in ("start", "goal"))
        assert start is not None
        assert goal is not None
        ints = {k: v for k in _INT_FIELDS if (v := _int_field(where, request, k)) is not None}
        floats = {k: f for k in _FLOAT_FIELDS if (f := _float_field(where, request, k)) is not None}
        out = request.get("out")
        if out is not None and not (isinstance(out, str) and out):
            raise PushlogError(f"{where}: 'out' must be a file path; got {out!r}")
        flags: dict[str, bool] = {}
        for name in ("force", "tree"):
            flag = request.get(name, False)
            if not isinstance(flag, bool):
                raise PushlogError(f"{where}: '{name}' must be true or false; got {flag!r}")
            flags[name] = flag
        defaults = PlanParams()
        params = replace(
            defaults,
            node_cap=ints.get("node_cap", defaults.node_cap),
            time_limit_s=floats.get("time_limit", defaults.time_limit_s),
            clearance=floats.get("clearance", defaults.clearance),
            improve=ints.get("improve", defaults.improve),
            risk_weight=floats.get("risk_weight", defaults.risk_weight),
        )
        if params.risk_weight > 0 and params.improve == 0:
            raise PushlogError(
                f"{where}: 'risk_weight' acts only in the improve search; add \"improve\": 3000"
            )
        return _Request(
            start,
            goal,
            _pose_field(where, request, "robot_start", required=False),
            params,
            ints.get("seed", 0),
            ints.get("tries", 1),
            Path(out) if isinstance(out, str) else None,
            flags["force"],
            flags["tree"],
        )


def _pose_field(
    where: str, request: dict[str, object], name: str, *, required: bool
) -> Pose | None:
    value = request.get(name)
    if value is None:
        if required:
            raise PushlogError(f"{where}: '{name}' is missing; give [x, y, theta] in metres")
        return None
    if not (
        isinstance(value, list)
        and len(value) == 3
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        and all(math.isfinite(float(v)) for v in value)
    ):
        raise PushlogError(
            f"{where}: '{name}' must be [x, y, theta], three finite numbers; got "
            f"{json.dumps(value)[:80]}"
        )
    return (float(value[0]), float(value[1]), float(value[2]))


def _int_field(where: str, request: dict[str, object], name: str) -> int | None:
    value, (lo, hi) = request.get(name), _INT_FIELDS[name]
    if value is None:
        return None
    if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
        raise PushlogError(f"{where}: '{name}' must be an integer in [{lo}, {hi}]; got {value!r}")
    return value


def _float_field(where: str, request: dict[str, object], name: str) -> float | None:
    value, (lo, hi) = request.get(name), _FLOAT_FIELDS[name]
    if value is None:
        return None
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not (ok and math.isfinite(float(value)) and lo <= float(value) <= hi):  # type: ignore[arg-type]
        raise PushlogError(f"{where}: '{name}' must be a number in [{lo}, {hi}]; got {value!r}")
    return float(value)  # type: ignore[arg-type]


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
    the execution log; ``plan_params`` are the (re)planner's (default: ``pushlog
    execute``'s, the anytime mode with a push-risk cost, :data:`pushlog.execution.EXECUTE_IMPROVE`);
    ``live`` an open :class:`pushlog.io.live.LiveLog` the run is published to.

    Raises:
        PushlogError: on missing inputs, a library that is not the plan's, or no first plan.
    """
    from pushlog.execution.policy import first_plan  # noqa: PLC0415
    from pushlog.sim.executor import execute  # noqa: PLC0415 - imports pybullet

    if out is not None:
        check_target(out, overwrite=force)
    first, s, g, recorded = None, np.zeros(3), np.zeros(3), None
    if plan_file is not None:
        stored = read_plan(plan_file)
        library_path, map_path = plan_inputs(plan_file, stored, library_path, map_path)
        first = stored.to_plan(seed)
        s, g, recorded = first.start, first.goal, stored.metadata.get("library_sha256")
    elif library_path is None or map_path is None or start is None or goal is None:
        raise PushlogError("give a PLAN file, or --library, --map, --start and --goal")
    else:
        s, g = np.array(start), np.array(goal)
    lib, world = _execution_inputs(plan_file, library_path, map_path, recorded)
    plan_params = plan_params or execute_plan_params()
    if first is not None and any(s.sequence_id >= TWIN_ID_OFFSET for s in first.steps):
        plan_params = replace(plan_params, mirror_twins=True)  # planned with --mirror-twins
    lib = planning_library(lib, plan_params.mirror_twins)
    if first is not None:
        _require_steps(first, lib, plan_file, library_path)
    else:
        first = first_plan(world, lib, s, g, plan_params, params, seed)
        if first.status is not Status.EXACT:
            raise PushlogError(f"no plan to execute: {first.status.value}: {first.message}")
    return execute(
        world, lib, s, g, first, params, plan_params, seed, out, overwrite=force, live=live
    )


def _execution_inputs(
    plan_file: Path | None, library_path: Path, map_path: Path, recorded: str | None
) -> tuple[Library, World]:
    """Load an execution's library (kept sequences, the plan's if it names one) and map.

    Raises:
        PushlogError: on a missing input, no kept sequence, or a library replaced meanwhile.
    """
    for name, p in (("library", library_path), ("map", map_path)):
        if not p.exists():
            raise PushlogError(f"{p}: the {name} does not exist; pass --{name}")
    lib, sha = load_library_snapshot(library_path)
    require_kept(lib, library_path)
    world = load_world(map_path)
    if recorded and sha != recorded and content_hash(library_path / "manifest.json") != recorded:
        # verified by plan_inputs, then replaced before it was read (a `build-library --force`)
        raise PushlogError(
            f"{library_path}: the library changed after it was checked against {plan_file} "
            "(another pushlog replaced it); run the command again, or plan again"
        )
    return lib, world


def _require_steps(first: Plan, lib: Library, plan_file: Path | None, library_path: Path) -> None:
    """Refuse a plan whose steps push sequences the library does not keep."""
    missing = sorted({s.sequence_id for s in first.steps} - {q.sequence_id for q in lib.kept})
    if missing:
        raise PushlogError(
            f"{plan_file}: its steps push sequences {missing[:5]} that {library_path} does not "
            "keep; plan again with this library (pushlog plan)"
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
    from pushlog.apps.evaluate import evaluate, write_evaluation  # noqa: PLC0415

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
    from pushlog.apps.pipeline import load_pipeline, run_pipeline  # noqa: PLC0415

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


def merge_library_dirs(libraries: Sequence[Path], out: Path, *, force: bool = False) -> Library:
    """``pushlog library merge``: merge libraries of one object's sessions into ``out``."""
    from pushlog.library.build import BuildParams, merge_libraries  # noqa: PLC0415

    check_target(out, overwrite=force)
    lib = merge_libraries([load_library(p) for p in libraries], BuildParams())
    save_library(lib, out, overwrite=force)
    return lib


def prune_library_dir(
    library_path: Path, max_sequences: int, out: Path, *, force: bool = False
) -> dict[str, object]:
    """``pushlog library prune``: keep the ``max_sequences`` most useful sequences in ``out``.

    Returns the choice (what ``--json`` prints): the ids kept in order and the motion cost
    after each, and the cost of not moving at all.
    """
    from pushlog.library.select import prune  # noqa: PLC0415

    check_target(out, overwrite=force)
    source = load_library(library_path)
    pruned, sel = prune(source, max_sequences)
    save_library(pruned, out, overwrite=force)
    return {
        "out": str(out),
        "from": len(source.sequences),
        "reliable": len(source.kept),
        "kept": list(sel.ids),
        "cost": list(sel.cost),
        "cost_none": sel.cost_none,
    }


def suggest_to_file(
    library_path: Path,
    count: int,
    seed: int,
    map_path: Path | None,
    out: Path,
    *,
    force: bool = False,
) -> list[Suggestion]:
    """``pushlog library suggest``: write the configurations to record next to ``out``."""
    from pushlog.sim.suggest import suggest, suggestions_yaml  # noqa: PLC0415 - pybullet

    check_target(out, overwrite=force)
    library = load_library(library_path)
    world = load_world(map_path) if map_path is not None else None
    proposals = suggest(library, count, seed, world=world)
    where = f" --map {map_path}" if map_path is not None else ""
    command = f"pushlog library suggest {library_path}{where} --n {count} --seed {seed} --out {out}"
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(suggestions_yaml(library, proposals, command), encoding="utf-8")
    return proposals


def library_rows(library_path: Path) -> tuple[Library, list[dict[str, Any]]]:
    """``pushlog library show``: the library and one row per sequence (what ``--json`` prints)."""
    from pushlog.apps.report import show_rows  # noqa: PLC0415

    library = load_library(library_path)
    return library, show_rows(library)


def export_library(library_path: Path, out: Path | None = None, *, force: bool = False) -> str:
    """``pushlog library export --json``: the library as JSON text, written to ``out`` if given."""
    from pushlog.apps.report import export  # noqa: PLC0415

    if out is not None:
        check_target(out, overwrite=force)
    text = json.dumps(export(load_library(library_path)), indent=1)
    if out is not None:
        with atomic_path(out, overwrite=force) as tmp:
            tmp.write_text(text + "\n")
    return text


def plot_library(
    library_path: Path, out: Path, *, kept_only: bool = False, force: bool = False
) -> None:
    """``pushlog library plot``: draw the library (starts, paths, means, 3σ ellipses) to ``out``."""
    from pushlog.apps.report import check_figure_path, plot  # noqa: PLC0415

    check_figure_path(out)
    check_target(out, overwrite=force)
    plot(load_library(library_path), out, show_dropped=not kept_only, overwrite=force)


def topic_map_text(
    log: Path, object_name: str | None = None, out: Path | None = None, *, force: bool = False
) -> tuple[str, str]:
    """``pushlog topicmap``: the topic map ``ingest`` would use for ``log``, as YAML.

    Written to ``out`` if given. Returns the YAML and what was found (``canonical topics``
    when the log has pushlog's own).
    """
    from pushlog.io.detect import topic_map_of, topic_map_yaml  # noqa: PLC0415
    from pushlog.io.reader import open_log  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415

    if out is not None:
        check_target(out, overwrite=force)
    with open_log(log) as reader:
        tm, detected = topic_map_of(topic_map_for(None, object_name), reader)
    how = f"found in {log}: {detected.describe()}" if detected else f"the canonical topics of {log}"
    text = topic_map_yaml(
        tm, f"pushlog {pushlog.__version__} topic map, {how}\nuse it: --pipeline FILE"
    )
    if out is not None:
        with atomic_path(out, overwrite=force) as tmp:
            tmp.write_text(text, encoding="utf-8")
    return text, detected.describe() if detected else "canonical topics"


def review_file(path: Path, html_out: Path | None = None, *, force: bool = False) -> Review:
    """``pushlog review``: summarise a pushlog MCAP; with ``html_out``, draw it as HTML there."""
    from pushlog.apps.review import review, to_html  # noqa: PLC0415

    if html_out is not None:
        check_target(html_out, overwrite=force)
    rv = review(path)
    if html_out is not None:
        with atomic_path(html_out, overwrite=force) as tmp:
            tmp.write_text(to_html(rv), encoding="utf-8")
    return rv


def scene_to_file(
    spec: SceneSpec, out: Path, png: Path | None = None, *, force: bool = False
) -> dict[str, object]:
    """``pushlog scene``: generate the scene ``spec`` into the YAML ``out`` (and draw it).

    Returns what ``--json`` prints: the file, family, seed, size, obstacles, parked objects
    and the free share of the floor.
    """
    import yaml  # noqa: PLC0415

    from pushlog.planning.scenes import generate  # noqa: PLC0415
    from pushlog.planning.world import scene_world  # noqa: PLC0415

    check_target(out, overwrite=force)
    if png is not None:
        check_target(png, overwrite=force)
    doc = generate(spec)
    world = scene_world(doc, out)
    name = f"{spec.family}-{spec.seed}"
    header = f"# {name}: generated by pushlog {pushlog.__version__} (pushlog scene)\n"
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    if png is not None:
        from pushlog.apps.report import draw_world  # noqa: PLC0415

        with atomic_path(png, overwrite=True) as tmp:
            draw_world(world, tmp, name)
    return {
        "path": str(out),
        "family": spec.family,
        "seed": spec.seed,
        "size_m": [world.width, world.height],
        "obstacles": len(doc["obstacles"]),
        "parked_objects": len(doc["objects"]),
        "free_percent": round(100.0 * (1.0 - float(world.grid.occupied.mean())), 2),
        "png": str(png) if png else None,
    }


def bench_to_dir(
    suite: Path,
    out: Path,
    *,
    tasks_per_scene: int | None = None,
    planners: Sequence[str] = (),
    rounds: int | None = None,
    mirror_twins: bool | None = None,
    executor: Executor,
    force: bool = False,
    progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, object]:
    """``pushlog bench``: run a suite's tasks and write runs.csv, summary.md and bench.json.

    ``tasks_per_scene`` cuts each scene's draw to its first N tasks; ``planners`` runs only
    those; ``mirror_twins`` sets the suite's ``plan: {mirror_twins: …}`` (None: the suite's; the
    rounds of ``rounds`` plan with the recorded libraries' pushes only);
    ``rounds`` learns from use (pushlog's planner only): each round's executions merge into
    the libraries the next round plans with, and ``out`` gets the learning curve. Returns
    the summary ``--json`` prints.
    """
    from pushlog.apps.bench import (  # noqa: PLC0415
        PAPER_MEAN_REPLANS,
        load_suite,
        run_rounds,
        run_suite,
        write_bench,
    )
    from pushlog.apps.learning import write_rounds  # noqa: PLC0415

    check_target(out, overwrite=force)
    doc = load_suite(suite)
    if tasks_per_scene is not None:  # the draw is prefix-stable: the suite's first N tasks
        doc["tasks_per_scene"] = tasks_per_scene
    if planners:
        doc["planners"] = list(planners)
    if mirror_twins is not None:
        doc["plan"] = {**(doc.get("plan") or {}), "mirror_twins": mirror_twins}
    if rounds is not None:
        if mirror_twins:
            raise PushlogError("--rounds learns into the recorded libraries: drop --mirror-twins")
        if set(planners) - {"pushlog"}:
            raise PushlogError("--rounds runs pushlog's planner only; drop --planner baseline")
        return write_rounds(
            run_rounds(doc, rounds, progress=progress, executor=executor), out, overwrite=force
        )
    runs = run_suite(doc, progress=progress, executor=executor)
    result = write_bench(runs, out, overwrite=force, suite=doc)
    return {**result, "paper_mean_replans": PAPER_MEAN_REPLANS}


def describe_logs(
    logs: Sequence[str], pipeline: Path | None = None, object_name: str | None = None, *,
    salvage: bool = False,
) -> list[dict[str, Any]]:  # fmt: skip
    """``pushlog info``: one summary per log (topics, tf frames, roles, trials, metadata).

    ``logs`` are files, bag directories, directories of those or globs; ``pipeline`` a topic
    map or pipeline file; ``salvage`` reads what a damaged log still holds.
    """
    from pushlog.apps.info import describe_log  # noqa: PLC0415
    from pushlog.io.reader import expand_logs, open_log  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415

    topic_map = topic_map_for(pipeline, object_name)
    described = []
    for path in expand_logs(logs):
        with open_log(path, salvage=salvage) as reader:
            described.append(describe_log(reader, topic_map))
    return described


def run_pipeline_file(
    pipeline_file: Path,
    runner: Runner,
    report: Report,
    *,
    profile: str | None = None,
    overrides: dict[str, str | list[str]] | None = None,
) -> dict[str, list[str]]:
    """``pushlog run``: run a pipeline file's stages, redoing only what changed.

    ``runner`` runs one pushlog command line (the CLI passes itself). Returns the stages
    that ran and those skipped as up to date.
    """
    from pushlog.apps.pipeline import load_pipeline, run_pipeline  # noqa: PLC0415

    return run_pipeline(
        load_pipeline(pipeline_file, profile=profile, overrides=overrides or {}), runner, report
    )
