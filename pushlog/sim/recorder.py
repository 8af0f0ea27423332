"""``pushlog record``: push experiments with a passive object, logged as a real robot would.

The flow of one trial (docs/method.md, "Learning"):

1. the robot is placed 0.4 m behind the configuration's initiation pose, taken relative to
   the object's *current* rest pose, with noise on the start pose (σ ≈ 1 cm / 1°). Placing
   is a shortcut: a real robot would drive around the object; in the log the robot pose
   jumps between trials while no command is sent;
2. it drives up at 0.3 m/s to the initiation pose and stops for 0.5 s (the approach);
3. it plays the configuration's commands at 30 Hz (the first trial of a configuration
   generates them; later trials replay them exactly);
4. with the command back at zero it waits until the object is at rest (speed < 5 mm/s and
   yaw rate < 0.6 °/s held for 0.5 s; at most 15 s, else the trial is aborted);
5. it backs off 0.3 m.

The object stays where the push left it, casters as they are, on an unbounded floor.
Every trial starts from a snapshot of the world (object pose, caster joint angles, robot
pose) restored into a freshly built pybullet world, which makes a resumed recording
bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import numpy.typing as npt

from pushlog.errors import ConfigError, PushlogError
from pushlog.io.atomic import OutputWriteError, check_target, output_lock, write_error
from pushlog.io.atomic import replace as atomic_replace
from pushlog.io.live import LiveLog, canonical_channels
from pushlog.io.writer import LogFormat
from pushlog.parallel import Executor, Task
from pushlog.sim.configurations import load_configurations
from pushlog.sim.params import RecordParams
from pushlog.sim.recorded_log import publish_trial, write_log
from pushlog.sim.session import (
    ProgressFn,
    Session,
    atomic_json,
    load_session,
    new_session,
    partial_dir,
    record_session,
)
from pushlog.stages.schedule import is_prime, next_prime

FloatArray = npt.NDArray[np.float64]


def check_record_args(
    params: RecordParams, out: Path, n_demos: int, *, resume: bool, overwrite: bool
) -> None:
    """Fail early, before any simulation, on bad arguments or an existing output.

    Raises:
        PushlogError: with the fix in the message.
    """
    params.validate()
    total = params.configs + n_demos
    if not is_prime(total):
        raise PushlogError(
            f"number of push configurations m={total} ({params.configs} random + "
            f"{n_demos} demonstrated) is not prime; the hash-probing schedule needs a "
            f"prime m: pass --configs {next_prime(total) - n_demos}"
        )
    check_target(out, overwrite=overwrite)
    work = partial_dir(out)
    if resume and not work.is_dir():
        raise PushlogError(f"{work}: no interrupted recording to resume; run without --resume")
    if not resume and work.exists():
        raise PushlogError(
            f"{work}: an interrupted recording of {out} exists; pass --resume to continue "
            "it, or remove the directory to start over"
        )


def _kept_or_removed(work: Path, out: Path, err: OSError | OutputWriteError) -> PushlogError:
    """Return the error of a recording the system stopped; keep its trials for --resume.

    With no trial saved yet the partial directory holds nothing worth resuming and is
    removed; otherwise it stays, and the message says how to continue.
    """
    failed = err if isinstance(err, OutputWriteError) else write_error(out, err)
    saved = sum(1 for _ in work.glob("trial_*.json")) if work.is_dir() else 0
    if saved == 0:
        shutil.rmtree(work, ignore_errors=True)
        return failed
    return PushlogError(
        f"{failed}; the {saved} trials recorded so far are kept in {work}: rerun the same "
        "command with --resume once it can be written"
    )


def record(
    params: RecordParams,
    out: Path,
    fmt: LogFormat,
    *,
    resume: bool = False,
    overwrite: bool = False,
    demonstrations: Sequence[Path] = (),
    progress: ProgressFn | None = None,
    storage: str = "mcap",
    live: LiveLog | None = None,
) -> tuple[Session, int, float]:
    """Record a whole session into ``out``; return the session, messages and wall seconds.

    ``storage``: a ROS 2 bag's storage plugin, ``mcap`` or ``sqlite3``. ``live``: an open
    writer (:class:`pushlog.io.live.LiveLog`) each trial is published to as it ends.
    """
    work = partial_dir(out)
    # one recorder per output: a second one fails at once instead of racing for OUT.partial
    with output_lock(work):
        check_record_args(
            params,
            out,
            len(load_configurations(demonstrations, 0)),
            resume=resume,
            overwrite=overwrite,
        )
        name = params.object_name
        if live is not None:  # before anything is written: waiting for a viewer leaves no trace
            live.advertise(canonical_channels(name))
        try:
            if resume:
                session = load_session(work)
                if session.params != params:
                    raise PushlogError(
                        f"{work}: the interrupted recording used other parameters "
                        f"({asdict(session.params)}); resume with the same arguments or remove it"
                    )
            else:
                session = new_session(params, demonstrations)
                work.mkdir(parents=True)
                atomic_json(work / "session.json", session.to_json())
            t0 = time.perf_counter()
            session = record_session(
                session,
                work,
                progress=progress,
                on_trial=None if live is None else lambda rec: publish_trial(live, name, rec),
            )
            n = write_log(session, work, out, fmt, overwrite=overwrite, storage=storage)
        except (OSError, OutputWriteError) as err:
            raise _kept_or_removed(work, out, err) from err
        shutil.rmtree(work)
    return session, n, time.perf_counter() - t0


# ----------------------------------------------------------------------------------------
# Several independent sessions of one object, fanned out over an executor


def session_path(out: Path, k: int, fmt: LogFormat) -> Path:
    """Return where session ``k`` of a multi-session recording into ``out`` is written."""
    suffix = {LogFormat.MCAP: ".mcap", LogFormat.ROS1: ".bag", LogFormat.ROS2: ""}[fmt]
    return out / f"session-{k:03d}{suffix}"


def _session_task(
    _ctx: object,
    params: RecordParams,
    path: str,
    fmt: str,
    demos: tuple[str, ...],
    storage: str = "mcap",
) -> tuple[int, int, float]:
    """Record one session to ``path`` (atomically); (trials, messages, wall s).

    Idempotent: a finished log is left as it is; an unfinished one (its worker died)
    resumes after its last saved trial, which gives the same bytes as an uninterrupted run.
    """
    from pushlog.io.reader import open_log  # noqa: PLC0415

    out = Path(path)
    if out.exists():
        with open_log(out) as reader:
            n = params.configs + len(load_configurations([Path(d) for d in demos], 0))
            return (params.trials * n, reader.message_count, 0.0)
    session, messages, wall = record(
        params,
        out,
        LogFormat(fmt),
        resume=partial_dir(out).is_dir(),
        demonstrations=[Path(d) for d in demos],
        storage=storage,
    )
    return (session.done, messages, wall)


def record_sessions(
    params: RecordParams,
    sessions: int,
    out: Path,
    fmt: LogFormat,
    executor: Executor,
    *,
    resume: bool = False,
    overwrite: bool = False,
    demonstrations: Sequence[Path] = (),
    progress: ProgressFn | None = None,
    storage: str = "mcap",
) -> list[tuple[Path, int, int, float]]:
    """Record ``sessions`` sessions into the directory ``out``, one task per session.

    Every session records the same configurations and schedule (``--seed``) in its own
    world, with its own noise (the seed and the session's number), so their logs ingest
    into one library. The directory appears complete or not at all: sessions are written
    into ``OUT.partial/`` and it is renamed at the end; ``resume`` continues it.
    """
    check_record_args(
        params, out, len(load_configurations(demonstrations, 0)), resume=resume, overwrite=overwrite
    )
    if sessions < 1:
        raise ConfigError("--sessions", f"must be >= 1, got {sessions}", "pass --sessions 2")
    work = partial_dir(out)
    work.mkdir(parents=True, exist_ok=True)
    per_session = params.trials * (params.configs + len(load_configurations(demonstrations, 0)))
    paths = [session_path(work, k, fmt) for k in range(sessions)]
    demos = tuple(str(d) for d in demonstrations)
    tasks = [
        Task(f"session{k}", (replace(params, session=k), str(paths[k]), fmt.value, demos, storage))
        for k in range(sessions)
    ]

    def tick() -> None:
        if progress is None:
            return
        done = 0
        for path in paths:
            if path.exists():
                done += per_session
            elif partial_dir(path).is_dir():
                done += sum(1 for _ in partial_dir(path).glob("trial_*.json"))
        progress(done, per_session * sessions)

    with executor.bind(None) as pool:
        res = pool.map(_session_task, tasks, tick=tick)
    tick()
    atomic_replace(work, out, overwrite=overwrite)  # the old directory, if any, moves to work
    if work.exists():
        shutil.rmtree(work)
    return [(session_path(out, k, fmt), *res[t.key]) for k, t in enumerate(tasks)]
