"""The ``pushlog`` command line.

Each command parses its arguments, loads its inputs, calls one stage, saves, and reports.
A :class:`~pushlog.errors.PushlogError` becomes one line on stderr and exit code 2; any other
exception escaping is a bug in pushlog.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import json
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import click

import pushlog
from pushlog.errors import PushlogError
from pushlog.execution import EXECUTE_IMPROVE, EXECUTE_RISK_WEIGHT
from pushlog.io.logformat import LogFormat, format_for_path
from pushlog.models import FLOORS, OBJECTS
from pushlog.parallel import Executor, make_executor

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from rich.console import Console
    from rich.progress import Progress

    from pushlog.io.live import LiveLog

EXIT_USAGE_OR_INPUT = 2

# options shared by the planning commands
LIBRARY_OPTION = click.option(
    "--library",
    "library_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Sequence library directory.",
)
MAP_OPTION = click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    required=True,
    help="Scene YAML or ROS map_server YAML.",
)

F = TypeVar("F", bound=Callable[..., Any])


def sensing_option(help_text: str) -> Callable[[F], F]:
    """Return the --sensing option (ideal | tags | depth) with its help for one command."""
    return click.option(
        "--sensing",
        default="ideal",
        show_default=True,
        type=click.Choice(["ideal", "tags", "depth"]),
        help=help_text,
    )


def seed_option(help_text: str) -> Callable[[F], F]:
    """Return the --seed option (a non-negative integer, default 0) with its help."""
    return click.option(
        "--seed", default=0, show_default=True, type=click.IntRange(min=0), help=help_text
    )


def executor_options(f: Callable[..., None]) -> Callable[..., None]:
    """Add --executor, --workers and --address; the command receives ``executor``."""

    @functools.wraps(f)
    def with_executor(
        *args: Any,  # noqa: ANN401 - click passes the command's own parameters through
        executor_name: str,
        workers: int,
        address: str | None,
        **kwargs: Any,  # noqa: ANN401
    ) -> None:
        f(*args, executor=make_executor(executor_name, workers, address), **kwargs)

    g = click.option(
        "--address",
        default=None,
        help="Ray cluster address (default: $RAY_ADDRESS, else a local Ray instance).",
    )(with_executor)
    g = click.option(
        "--workers",
        default=0,
        show_default=True,
        help="Worker processes: 0 = all cores, 1 = in this process.",
    )(g)
    return click.option(
        "--executor",
        "executor_name",
        type=click.Choice(["local", "ray"]),
        default="local",
        show_default=True,
        help="Where tasks run: a local process pool, or Ray (pip install 'pushlog[ray]').",
    )(g)


def live_options(f: Callable[..., None]) -> Callable[..., None]:
    """Add --live, --live-host, --live-port and --live-wait.

    The command receives ``live``: an unstarted :class:`pushlog.io.live.LiveLog`, or None.
    """

    @functools.wraps(f)
    def with_live(
        *args: Any,  # noqa: ANN401 - click passes the command's own parameters through
        live_flag: bool,
        live_host: str,
        live_port: int,
        live_wait: bool,
        **kwargs: Any,  # noqa: ANN401
    ) -> None:
        live = None
        if live_flag or live_wait:
            from pushlog.io.live import LiveLog  # noqa: PLC0415 - only with --live

            live = LiveLog(live_host, live_port, wait=live_wait)
        f(*args, live=live, **kwargs)

    g = click.option(
        "--live-wait",
        is_flag=True,
        help="With --live: start once a client has subscribed to every channel, and end once "
        "it has left (nothing published to nobody).",
    )(with_live)
    g = click.option(
        "--live-port",
        default=8765,
        show_default=True,
        type=click.IntRange(0, 65535),
        help="Port of the live view (0: any free one, printed).",
    )(g)
    g = click.option(
        "--live-host",
        default="127.0.0.1",
        show_default=True,
        help="Address the live view listens on (0.0.0.0: every interface).",
    )(g)
    return click.option(
        "--live",
        "live_flag",
        is_flag=True,
        help="Serve the run live over Foxglove's WebSocket protocol: in Foxglove, 'Open "
        "connection' to ws://HOST:PORT (pip install 'pushlog[live]').",
    )(g)


@contextlib.contextmanager
def _serving(live: LiveLog | None, what: str) -> Iterator[LiveLog | None]:
    """Run the live view's server around a command, saying where to connect."""
    if live is None:
        yield None
        return
    from pushlog.io.live import serve_note  # noqa: PLC0415

    live.announce = lambda url: _info(serve_note(url, what, wait=live.wait))
    with live:
        yield live


def _stamp(t_ns: int) -> str:
    return datetime.fromtimestamp(t_ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


class FiniteRange(click.FloatRange):
    """A float range that also refuses NaN (click's comparisons let it through)."""

    name = "finite float range"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:  # noqa: ANN401
        """Convert, refusing NaN and infinities, then check the range."""
        rv = super().convert(value, param, ctx)
        if not math.isfinite(rv):
            self.fail(f"{rv} is not a finite number", param, ctx)
        return rv


def _console(*, stderr: bool = False, min_width: int = 0) -> Console:
    """Return a rich console that wraps only for a terminal.

    Piped or redirected, rich would wrap at 80 columns and split a timestamp or a JSON value
    mid-line; there each line is printed whole.
    """
    from rich.console import Console  # noqa: PLC0415

    quiet = stderr and _quiet()  # -q: nothing on stderr but errors
    probe = Console(stderr=stderr)
    if not probe.is_terminal:
        return Console(stderr=stderr, width=100_000, soft_wrap=True, quiet=quiet)
    return Console(stderr=stderr, width=max(probe.width, min_width), quiet=quiet)


def _s(value: object) -> str:
    """Return text from a log or a file safe to print.

    Rich markup in it is escaped, and control characters (terminal escape sequences) are
    shown as escapes instead of reaching the terminal.
    """
    from rich.markup import escape  # noqa: PLC0415

    text = "".join(c if c.isprintable() or c == "\t" else repr(c)[1:-1] for c in str(value))
    return escape(text)


def _print_info(console: Console, d: dict[str, Any]) -> None:
    from rich.table import Table  # noqa: PLC0415

    console.print(f"[bold]{_s(d['path'])}[/bold]")
    console.print(f"  format:    {_s(d['format'])}   size: {d['size_bytes'] / 1e6:.2f} MB")
    console.print(
        f"  span:      {_stamp(d['start_ns'])} → {_stamp(d['end_ns'])}  ({d['duration_s']:.3f} s)"
    )
    console.print(f"  messages:  {d['messages']}")
    if "salvage" in d:
        console.print(f"  [yellow]salvage:   {_s(d['salvage']['summary'])}[/yellow]")
    topics = Table("topic", "type", "count", "encoding", box=None, pad_edge=False)
    for t in d["topics"]:
        topics.add_row(_s(t["topic"]), _s(t["type"]), str(t["count"]), _s(t["encoding"]))
    console.print("  topics:")
    console.print(topics)
    if d["tf"]:
        tf = Table("parent", "child", "count", "", box=None, pad_edge=False)
        for e in d["tf"]:
            static = "static" if e["static"] else ""
            tf.add_row(_s(e["parent"]), _s(e["child"]), str(e["count"]), static)
        console.print("  tf frames:")
        console.print(tf)
    roles = Table("role", "source", "status", box=None, pad_edge=False)
    for r in d["roles"]:
        if not r["resolved"]:
            status = f"[red]{_s(r['detail'])}[/red]"
        elif r["detail"] != "ok":
            status = f"[green]ok[/green] {_s(r['detail'][2:].strip())}"
        else:
            status = f"[green]ok[/green] ({r['samples']} samples)"
        roles.add_row(r["role"], _s(r["source"]), status)
    console.print(f"  roles ({_s(d['topic_map'])}):")
    console.print(roles)
    if d["trials"]:
        trials = Table("object", "config", "trial", "start (s)", "push", "at rest", box=None)
        t0 = d["start_ns"]
        for tr in d["trials"]:

            def rel(key: str, row: dict[str, Any] = tr) -> str:
                return f"{(row[key] - t0) / 1e9:.2f}" if key in row else "-"

            trials.add_row(
                _s(tr["object"]),
                str(tr["configuration"]),
                str(tr["trial"]),
                rel("trial_start_ns"),
                rel("push_start_ns"),
                rel("at_rest_ns"),
            )
        console.print(f"  trials: {len(d['trials'])}")
        console.print(trials)
    if d["metadata"]:
        console.print("  metadata:")
        for name, record in d["metadata"].items():
            line = ", ".join(f"{k}={v}" for k, v in record.items())
            console.print(f"    {_s(name)}: {_s(line)}")


_VERBOSITY = [0]  # -1: -q, 0: normal, 1: -v (one process runs one command line at a time)


def _quiet() -> bool:
    return _VERBOSITY[0] < 0


def _wrote(text: str) -> None:
    """Say what a command wrote: its result, on stdout (with -q too; --json prints JSON)."""
    click.echo(text)


def _info(text: str) -> None:
    """Say what a command did (on stderr; not with -q)."""
    if not _quiet():
        click.echo(text, err=True)


def _gap_notes(gaps: list[dict[str, str]], library: Path) -> None:
    """Say what the library lacks for the closed loop, and the command that fills it."""
    for gap in gaps:
        _info(f"note: the library {library} lacks what execution needs: {gap['message']}")
        _info(f"  to fill it: {gap['fix'].replace('LIBRARY', str(library))}")


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(pushlog.__version__, prog_name="pushlog")
@click.option(
    "-q",
    "--quiet",
    is_flag=True,
    help="No progress bars or notes on stderr; results and errors only.",
)
@click.option("-v", "--verbose", is_flag=True, help="On an error, print its traceback too.")
def cli(quiet: bool, verbose: bool) -> None:
    """pushlog: turn logged robot pushing trials into achievable push plans.

    Poses are X Y THETA in the map frame, in metres and radians (ROS REP 103); an option
    that takes an angle in degrees says so.

    \b
    Examples:
      pushlog info datasets/samples/chair_pushes.mcap
      pushlog info --json datasets/samples/chair_pushes.bag
      pushlog -q ingest chair.mcap --out trials/ --json     # only the JSON on stdout
      pushlog -v plan --library libs/chair --map room.yaml --start 1 1 0 --goal 5 5 0
    """
    _VERBOSITY[0] = -1 if quiet else (1 if verbose else 0)


@cli.command()
@click.argument("logs", nargs=-1, required=True)
@click.option(
    "--pipeline",
    "pipeline",
    type=click.Path(path_type=Path),
    help="Topic map or pipeline YAML (default: the canonical topics).",
)
@click.option(
    "--object", "object_name", help="Name of the pushed object (its tf frame), e.g. chair."
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of tables.")
@click.option(
    "--salvage", is_flag=True, help="Recover the complete chunks of a truncated or corrupted MCAP."
)
def info(
    logs: tuple[str, ...],
    pipeline: Path | None,
    object_name: str | None,
    as_json: bool,
    salvage: bool,
) -> None:
    """Summarise pushing logs: topics, tf frames, roles of the topic map, trials.

    LOGS are .mcap files, ROS 1 .bag files, ROS 2 bag directories, directories of those,
    or quoted globs.

    \b
    Examples:
      pushlog info datasets/samples/chair_pushes.mcap
      pushlog info --pipeline pipelines/sim.yaml 'logs/*.bag'
      pushlog info --salvage --json damaged.mcap | jq .salvage
    """
    from pushlog.info import describe_log  # noqa: PLC0415
    from pushlog.io.reader import expand_logs, open_log  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415 - only this command needs it

    topic_map = topic_map_for(pipeline, object_name)
    described = []
    for path in expand_logs(logs):
        with open_log(path, salvage=salvage) as reader:
            described.append(describe_log(reader, topic_map))
    if as_json:
        click.echo(
            json.dumps({"pushlog_version": pushlog.__version__, "logs": described}, indent=2)
        )
        return
    console = _console()
    for d in described:
        _print_info(console, d)


@cli.command("record")
@click.option(
    "--object",
    "object_name",
    default="chair",
    show_default=True,
    type=click.Choice(sorted(OBJECTS)),
    help="Object to push.",
)
@click.option(
    "--configs",
    default=7,
    show_default=True,
    help="Random push configurations m (m + demonstrations must be prime).",
)
@click.option("--trials", default=5, show_default=True, help="Trials per configuration n.")
@seed_option("Seed of configurations and noise.")
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    required=True,
    help="Output log (.mcap, .bag, or a ROS 2 bag directory).",
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice([f.value for f in LogFormat]),
    default=None,
    help="Log format (default: from --out's suffix).",
)
@click.option(
    "--storage",
    type=click.Choice(["mcap", "sqlite3"]),
    default=None,
    help="A ROS 2 bag's storage: mcap (default) or sqlite3 (rosbag2's .db3); only with "
    "--format ros2.",
)
@click.option(
    "--floor",
    default="hard",
    show_default=True,
    type=click.Choice(sorted(FLOORS)),
    help="Floor: hard or carpet.",
)
@click.option(
    "--duration-range",
    nargs=2,
    type=float,
    default=(1.0, 3.0),
    show_default=True,
    help="Push durations, seconds.",
)
@click.option("--speed", default=0.3, show_default=True, help="Push speed, m/s.")
@click.option(
    "--noise",
    nargs=2,
    type=float,
    default=(0.01, 1.0),
    show_default=True,
    help="Start-pose noise: sigma of position (m) and of heading (degrees).",
)
@click.option(
    "--commands",
    "demos",
    multiple=True,
    type=click.Path(path_type=Path),
    help=(
        "A demonstration (YAML or CSV command profile) added as a configuration, or a list "
        "of configurations (`pushlog library suggest` writes one); repeatable."
    ),
)
@click.option(
    "--mirror",
    is_flag=True,
    help="Draw the configurations in mirrored pairs (each and its mirror across the "
    "object's x axis): pushes that drift either way, for objects parked along walls.",
)
@click.option(
    "--resume",
    is_flag=True,
    help="Continue an interrupted recording of --out after its last complete trial.",
)
@sensing_option(
    "ideal: true poses on tf; tags: noisy localization and fiducial detections from "
    "the robot's camera; depth: noisy localization and the camera's point clouds "
    "(PointCloud2, 3 Hz); ground truth on /ground_truth/* (README, 'From a real robot')."
)
@click.option(
    "--sessions",
    default=1,
    show_default=True,
    help="Independent sessions (own world and noise, same configurations); --out is then a "
    "directory of session logs.",
)
@executor_options
@live_options
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def record_cmd(
    object_name: str,
    configs: int,
    trials: int,
    seed: int,
    out: Path,
    fmt: str | None,
    storage: str | None,
    floor: str,
    duration_range: tuple[float, float],
    speed: float,
    noise: tuple[float, float],
    demos: tuple[Path, ...],
    mirror: bool,
    resume: bool,
    sensing: str,
    sessions: int,
    executor: Executor,
    live: LiveLog | None,
    force: bool,
    as_json: bool,
) -> None:
    """Record pushing trials in a headless pybullet world (docs/method.md, "Learning").

    m configurations × n trials in the hash-probing order; the first trial of a
    configuration records its sequence, later trials replay its commands. The log has tf
    map → base_link and map → OBJECT, /cmd_vel, poses, markers and trial events at 30 Hz.

    \b
    Examples:
      pushlog record --object chair --configs 7 --trials 5 --seed 0 --out chair.mcap
      pushlog record --object cart --floor carpet --format ros1 --out cart.bag
      pushlog record --format ros2 --storage sqlite3 --out chair_bag/   # rosbag2 .db3
      pushlog record --out chair.mcap --resume      # after an interruption
      pushlog record --configs 7 --trials 8 --sessions 4 --out chair_logs/   # 4 in parallel
      pushlog record --object trolley --configs 23 --mirror --out trolley.mcap  # 11 pairs + 1
      pushlog record --sensing tags --format ros1 --out chair_tags.bag   # as a real robot
      pushlog record --sensing depth --out chair_depth.mcap    # point clouds instead of tags
      pushlog record --configs 0 --commands suggested.yaml --trials 8 --out more.mcap
      pushlog record --live --out chair.mcap   # watch it in Foxglove: ws://127.0.0.1:8765
    """
    from pushlog.sim.configurations import RecordParams  # noqa: PLC0415 - imports pybullet

    params = RecordParams(
        object_name=object_name,
        configs=configs,
        trials=trials,
        seed=seed,
        floor=floor,
        duration_range=(float(duration_range[0]), float(duration_range[1])),
        speed=speed,
        noise_xy=float(noise[0]),
        noise_yaw_deg=float(noise[1]),
        sensing=sensing,
        mirror=mirror,
    )
    log_format = LogFormat(fmt) if fmt else (LogFormat.MCAP if sessions != 1 else None)
    if storage is not None and (log_format or format_for_path(out)) is not LogFormat.ROS2:
        raise click.UsageError(
            f"--storage {storage} is a ROS 2 bag's storage: add --format ros2 (--out a directory)"
        )
    if sessions != 1:
        if live is not None:
            raise click.UsageError("--live shows one session: leave out --sessions or --live")
        summary, line = _record_sessions(
            params, sessions, out, fmt, demos, resume, force, executor, storage or "mcap"
        )
    else:
        with _serving(live, "recording") as served:
            summary, line = _record_one(
                params,
                out,
                fmt,
                demos,
                resume=resume,
                force=force,
                storage=storage or "mcap",
                live=served,
            )
            if served is not None:
                served.end(line)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
    else:
        _wrote(line)


def _record_one(
    params: Any,  # noqa: ANN401 - RecordParams, imported with pybullet
    out: Path,
    fmt: str | None,
    demos: tuple[Path, ...],
    *,
    resume: bool,
    force: bool,
    storage: str,
    live: LiveLog | None = None,
) -> tuple[dict[str, Any], str]:

    from pushlog.sim.configurations import load_configurations  # noqa: PLC0415
    from pushlog.sim.recorder import check_record_args, record  # noqa: PLC0415 - pybullet

    n_given = len(load_configurations(demos, 0))
    check_record_args(params, out, n_given, resume=resume, overwrite=force)
    log_format = LogFormat(fmt) if fmt else format_for_path(out)
    console = _console(stderr=True)
    with _progress(console, "record", unit="trials") as bar:
        task = bar.add_task(params.object_name, total=(params.configs + n_given) * params.trials)
        session, messages, wall = record(
            params,
            out,
            log_format,
            resume=resume,
            overwrite=force,
            demonstrations=demos,
            progress=lambda done, total: bar.update(task, completed=done, total=total),
            storage=storage,
            live=live,
        )
    n = session.done
    kind = f"ros2, {storage}" if log_format is LogFormat.ROS2 else log_format.value
    line = (
        f"wrote {out} ({kind}): {n} trials of {len(session.configurations)} "
        f"configurations, {messages} messages, {wall:.1f} s "
        f"({60 * n / max(wall, 1e-9):.0f} trials/min)"
    )
    summary = {
        "out": str(out),
        "format": log_format.value,
        **({"storage": storage} if log_format is LogFormat.ROS2 else {}),
        "trials": n,
        "configurations": len(session.configurations),
        "messages": messages,
        "wall_time_s": round(wall, 3),
    }
    return summary, line


def _record_sessions(
    params: Any,  # noqa: ANN401 - RecordParams, imported with pybullet
    sessions: int,
    out: Path,
    fmt: str | None,
    demos: tuple[Path, ...],
    resume: bool,
    force: bool,
    executor: Executor,
    storage: str,
) -> tuple[dict[str, Any], str]:

    from pushlog.sim.recorder import record_sessions  # noqa: PLC0415 - imports pybullet

    log_format = LogFormat(fmt) if fmt else LogFormat.MCAP
    console = _console(stderr=True)
    with _progress(console, "record") as bar:
        task = bar.add_task(f"{params.object_name} × {sessions} sessions", total=None)
        done = record_sessions(
            params,
            sessions,
            out,
            log_format,
            executor,
            resume=resume,
            overwrite=force,
            demonstrations=demos,
            progress=lambda k, n: bar.update(task, completed=k, total=n),
            storage=storage,
        )
    trials = sum(d[1] for d in done)
    kind = f"ros2, {storage}" if log_format is LogFormat.ROS2 else log_format.value
    line = (
        f"wrote {out}/: {len(done)} session logs ({kind}), {trials} trials, "
        f"{executor.name} executor with {executor.workers} workers; ingest them together: "
        f"pushlog ingest {out} --out trials/"
    )
    summary = {
        "out": str(out),
        "format": log_format.value,
        **({"storage": storage} if log_format is LogFormat.ROS2 else {}),
        "sessions": [str(d[0]) for d in done],
        "trials": trials,
    }
    return summary, line


def _progress(console: Console, what: str, unit: str | None = None) -> Progress:
    from rich.progress import (  # noqa: PLC0415
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn(f"[bold]{what}[/bold] {{task.description}}"),
        BarColumn(),
        MofNCompleteColumn(),
        *([TextColumn(unit)] if unit else []),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=_quiet(),
    )


@cli.command("ingest")
@click.argument("logs", nargs=-1, required=True)
@click.option(
    "--pipeline",
    type=click.Path(path_type=Path),
    help="Topic map or pipeline YAML (default: the canonical topics).",
)
@click.option(
    "--object", "object_name", help="Name of the pushed object (its tf frame), e.g. chair."
)
@click.option(
    "--out", type=click.Path(path_type=Path), required=True, help="Output trials dataset directory."
)
@click.option(
    "--rate",
    "rate_hz",
    default=30.0,
    show_default=True,
    type=FiniteRange(min=0.0, max=1000.0, min_open=True),
    help="Resampling rate, Hz (at most 1000).",
)
@executor_options
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def ingest_cmd(
    logs: tuple[str, ...],
    pipeline: Path | None,
    object_name: str | None,
    out: Path,
    rate_hz: float,
    executor: Executor,
    force: bool,
    as_json: bool,
) -> None:
    """Extract, resample and segment pushes of logs into a trials dataset (Parquet).

    LOGS are .mcap files, ROS 1 .bag files, ROS 2 bag directories, directories of those,
    or quoted globs. Pushes are delimited by trial events when the log has them, else
    segmented from the data (README, "Segmentation").

    \b
    Examples:
      pushlog ingest chair.mcap --pipeline pipelines/sim.yaml --out trials/
      pushlog ingest 'logs/*.bag' --object chair --out trials/ --force
    """
    from pushlog.api import ingest_logs  # noqa: PLC0415
    from pushlog.ingest import IngestParams  # noqa: PLC0415
    from pushlog.io.store.trials import counts  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415
    from pushlog.stages.timeline import ResampleParams  # noqa: PLC0415

    params = IngestParams(resample=ResampleParams(rate_hz=rate_hz))
    console = _console(stderr=True)
    with _progress(console, "ingest") as bar:
        task = bar.add_task("logs", total=None)
        ds = ingest_logs(
            logs,
            topic_map_for(pipeline, object_name),
            out,
            params,
            executor=executor,
            force=force,
            progress=lambda name, k, _n: bar.update(task, completed=k, description=Path(name).name),
            started=lambda n: bar.update(task, total=n),
        )
    c = counts(ds)
    if as_json:
        click.echo(json.dumps({"out": str(out), **c}, indent=2))
        return
    _wrote(
        f"wrote {out}: {c['kept']} trials kept in {c['configurations']} configurations, "
        f"{c['dropped']} dropped"
    )
    console = _console()  # the result's breakdown, on stdout with its first line
    for record in ds.logs:
        if record.topics:
            console.print(f"  {_s(record.path)}: no topic map; found {_s(record.topics)}")
    for reason, n in c["dropped_by_reason"].items():
        console.print(f"  dropped {n:4d}: {_s(reason)}")
    for lib_id, e in c["executed"].items():
        console.print(
            f"  executed with library {lib_id}: {e['attributed']} pushes are trials of their "
            f"sequences, {e['off_sequence']} started off their sequence's start (new "
            "configurations)"
        )


@cli.command("build-library")
@click.argument("trials", type=click.Path(path_type=Path))
@click.argument("new_trials", type=click.Path(path_type=Path), required=False)
@click.option("--out", type=click.Path(path_type=Path), help="Output library directory.")
@click.option(
    "--update",
    is_flag=True,
    help="TRIALS is an existing library: merge NEW_TRIALS into it (in place, or into --out).",
)
@click.option(
    "--keyframe-every",
    type=click.IntRange(min=1, max=10_000),
    default=None,
    help="Keyframe step k (default: the object's).",
)
@click.option(
    "--max-std-xy",
    type=FiniteRange(min=0, min_open=True, max=100),
    default=0.2,
    show_default=True,
    help="Reliability: largest std of final x and y, m.",
)
@click.option(
    "--max-std-theta",
    type=FiniteRange(min=0, min_open=True, max=10),
    default=math.pi / 9,
    show_default=True,
    help="Reliability: largest std of final heading, rad.",
)
@click.option(
    "--min-trials",
    type=click.IntRange(min=2, max=1_000_000),
    default=2,
    show_default=True,
    help="Fewest trials for a sequence to be judged.",
)
@click.option(
    "--min-motion-xy",
    type=FiniteRange(min=0, max=100),
    default=0.05,
    show_default=True,
    help="Reliability: a push whose mean moves the object less than this (m) and turns it "
    "less than --min-motion-theta is no move (its outcome is the floor's noise).",
)
@click.option(
    "--min-motion-theta",
    type=FiniteRange(min=0, max=10),
    default=math.radians(5.0),
    show_default=True,
    help="Reliability: the turn (rad) below which a push that also moves the object less "
    "than --min-motion-xy is no move.",
)
@click.option(
    "--batch-size",
    type=click.IntRange(min=1, max=1_000_000),
    default=None,
    help="Sequences per batch m for evaluation (default: the recording's).",
)
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def build_library_cmd(
    trials: Path,
    new_trials: Path | None,
    out: Path | None,
    update: bool,
    keyframe_every: int | None,
    max_std_xy: float,
    max_std_theta: float,
    min_trials: int,
    min_motion_xy: float,
    min_motion_theta: float,
    batch_size: int | None,
    force: bool,
    as_json: bool,
) -> None:
    """Build a sequence library: keyframes, outcome statistics, reliability filter.

    \b
    Examples:
      pushlog build-library trials/ --out libs/chair
      pushlog build-library trials/ --out libs/chair --keyframe-every 5 --force
      pushlog build-library --update libs/chair more_trials/

    \b
    An execution's pushes are trials of the sequences it replayed:
      pushlog execute plan.mcap --out run.mcap
      pushlog ingest run.mcap --out run_trials
      pushlog build-library --update libs/chair run_trials/
    """
    from pushlog.api import build_library_dir, update_library_dir  # noqa: PLC0415
    from pushlog.library.build import BuildParams, KeyframeParams, trial_origins  # noqa: PLC0415
    from pushlog.library.gaps import library_gaps  # noqa: PLC0415
    from pushlog.stages.stats import ReliabilityParams  # noqa: PLC0415

    params = BuildParams(
        keyframes=KeyframeParams(keyframe_every),
        reliability=ReliabilityParams(
            max_std_xy, max_std_theta, min_trials, min_motion_xy, min_motion_theta
        ),
        batch_size=batch_size,
    )
    if update:
        if new_trials is None:
            raise click.UsageError(
                "--update needs LIB and NEW_TRIALS: "
                "pushlog build-library --update libs/chair new_trials/"
            )
        target = out or trials
        lib = update_library_dir(trials, new_trials, params, out, force=force)
    else:
        if out is None:
            raise click.UsageError("missing --out: pushlog build-library trials/ --out libs/chair")
        if new_trials is not None:
            raise click.UsageError("a second argument is only taken with --update")
        lib = build_library_dir(trials, out, params, force=force)
        target = out
    kept = len(lib.kept)
    origins = trial_origins(lib)
    gaps = [asdict(g) for g in library_gaps(lib)]
    if as_json:
        summary = {"out": str(target), "sequences": len(lib.sequences), "reliable": kept}
        summary["dropped"] = len(lib.sequences) - kept
        click.echo(json.dumps({**summary, "trials": origins, "gaps": gaps}, indent=2))
        return
    executed = origins["executed"]
    _gap_notes(gaps, target)
    _wrote(
        f"wrote {target}: {len(lib.sequences)} sequences, {kept} reliable, "
        f"{len(lib.sequences) - kept} dropped; trials: {origins['recorded']['trials']} "
        f"recorded, {executed['trials']} executed in {executed['sequences']} sequences "
        f"({executed['outliers']} outliers)"
    )


@cli.command("topicmap")
@click.argument("log", type=click.Path(path_type=Path))
@click.option(
    "--object", "object_name", help="Name of the pushed object, to pick its topic or tf frame."
)
@click.option("--out", type=click.Path(path_type=Path), help="YAML to write (default: print it).")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def topicmap_cmd(log: Path, object_name: str | None, out: Path | None, force: bool) -> None:
    """Write the topic map that ingest would use for LOG, to edit and pass with --pipeline.

    Without --pipeline, ingest, info and export find a log's roles from its types, topic
    names and tf frames (docs/formats.md, "Topic maps"); this command writes what they
    find. A log pushlog wrote gets its canonical topics.

    \b
    Examples:
      pushlog topicmap lab.bag                       # print it
      pushlog topicmap lab.bag --out lab.yaml        # then edit lab.yaml, and:
      pushlog ingest lab.bag --pipeline lab.yaml --out trials/
      pushlog topicmap lab.bag --object cart --out cart.yaml   # the cart's pose topic
    """
    from pushlog.io.atomic import atomic_path, check_target  # noqa: PLC0415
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
    if out is None:
        click.echo(text, nl=False)
        return
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(text, encoding="utf-8")
    _wrote(f"wrote {out}: {detected.describe() if detected else 'canonical topics'}")


@cli.command("export")
@click.argument("source", type=click.Path(path_type=Path))
@click.option(
    "--out", type=click.Path(path_type=Path), required=True, help="Directory of .tum files."
)
@click.option(
    "--pipeline",
    type=click.Path(path_type=Path),
    help="Topic map or pipeline YAML, for a log (default: the canonical topics).",
)
@click.option("--object", "object_name", help="Name of the pushed object, for a log.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the files written as JSON.")
def export_cmd(
    source: Path,
    out: Path,
    pipeline: Path | None,
    object_name: str | None,
    force: bool,
    as_json: bool,
) -> None:
    """Export robot and object trajectories (map frame) as TUM files, for evo and friends.

    SOURCE is a trials dataset (one file per kept trial and body) or a log (.mcap, .bag,
    ROS 2 bag: robot.tum and OBJECT.tum over the whole log). Each line is
    `timestamp x y z qx qy qz qw` in seconds and metres (z = 0, rotation about z).

    \b
    Examples:
      pushlog export datasets/samples/chair_pushes.mcap --out traj/
      evo_traj tum traj/robot.tum traj/chair.tum --plot
      pushlog export trials/ --out traj_trials/ --force
    """
    from pushlog.api import export_tum  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415

    files = export_tum(source, out, topic_map_for(pipeline, object_name), force=force)
    if as_json:
        click.echo(json.dumps({"out": str(out), "files": [str(f) for f in files]}, indent=2))
        return
    _wrote(f"wrote {len(files)} TUM file(s) to {out}/")


@cli.group("library")
def library_group() -> None:
    """Inspect, export, plot and merge sequence libraries."""


@library_group.command("merge")
@click.argument("libs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Merged library.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def library_merge(libs: tuple[Path, ...], out: Path, force: bool, as_json: bool) -> None:
    """Merge libraries of independent sessions of one object (parallel Welford merge).

    Matching sequences (same first frame and command profile) merge their statistics and
    are tested for reliability again; the others are appended in new batches.

    \b
    Examples:
      pushlog library merge libs/chair-s0 libs/chair-s1 --out libs/chair
    """
    from pushlog.io.atomic import check_target  # noqa: PLC0415
    from pushlog.io.store.library import load_library, save_library  # noqa: PLC0415
    from pushlog.library.build import BuildParams, merge_libraries  # noqa: PLC0415

    check_target(out, overwrite=force)
    lib = merge_libraries([load_library(p) for p in libs], BuildParams())
    save_library(lib, out, overwrite=force)
    kept = len(lib.kept)
    if as_json:
        summary = {"out": str(out), "merged": len(libs), "sequences": len(lib.sequences)}
        click.echo(json.dumps({**summary, "reliable": kept}, indent=2))
        return
    _wrote(
        f"wrote {out}: {len(libs)} libraries merged into {len(lib.sequences)} sequences, "
        f"{kept} reliable"
    )


@library_group.command("prune")
@click.argument("lib", type=click.Path(path_type=Path))
@click.option(
    "--max",
    "max_sequences",
    type=click.IntRange(1, 1_000_000),
    required=True,
    help="Sequences to keep.",
)
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Pruned library.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the choice as JSON.")
def library_prune(lib: Path, max_sequences: int, out: Path, force: bool, as_json: bool) -> None:
    """Keep the N reliable sequences that cover the library's motions best.

    Greedy facility location on the sequences' outcome means (a heading change counted as
    the arc of the object's circumradius) plus each one's spread: the first chosen is the
    most useful. The pruned library's batches follow that order, so `pushlog evaluate` on
    it draws the proficiency of the best N first.

    \b
    Examples:
      pushlog library prune libs/chair --max 14 --out libs/chair-14
      pushlog evaluate libs/chair-14 --map datasets/maps/empty_15x15.yaml --out eval-14/
    """
    from pushlog.io.atomic import check_target  # noqa: PLC0415
    from pushlog.io.store.library import load_library, save_library  # noqa: PLC0415
    from pushlog.library.select import prune  # noqa: PLC0415

    check_target(out, overwrite=force)
    source = load_library(lib)
    pruned, sel = prune(source, max_sequences)
    save_library(pruned, out, overwrite=force)
    summary = {
        "out": str(out),
        "from": len(source.sequences),
        "reliable": len(source.kept),
        "kept": list(sel.ids),
        "cost": list(sel.cost),
        "cost_none": sel.cost_none,
    }
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    full = sel.cost[-1] if len(sel.ids) == len(source.kept) else None
    left = f"{100 * (1 - sel.cost[-1] / sel.cost_none):.0f} %"
    _wrote(
        f"wrote {out}: {len(sel.ids)} of {len(source.kept)} reliable sequences "
        f"(ids {', '.join(map(str, sel.ids))}); motion cost cut by {left} of what not moving "
        f"costs{' (all kept)' if full is not None else ''}"
    )


@library_group.command("suggest")
@click.argument("lib", type=click.Path(path_type=Path))
@click.option("--n", "count", type=click.IntRange(1, 1000), default=7, show_default=True,
              help="Configurations to propose.")  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of the candidate configurations.")  # fmt: skip
@click.option("--map", "map_path", type=click.Path(path_type=Path), default=None,
              help="Scene or ROS map: first propose pushes that free the object where the "
                   "library leaves it hemmed in next to obstacles.")  # fmt: skip
@click.option("--out", type=click.Path(path_type=Path), required=True,
              help="List file for `pushlog record --commands`.")  # fmt: skip
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the proposals as JSON.")
def library_suggest(
    lib: Path, count: int, seed: int, map_path: Path | None, out: Path, force: bool, as_json: bool
) -> None:
    """Propose push configurations to record next: what the library lacks or cannot trust.

    Shorter variants of sequences whose outcomes spread too wide (at most half); with
    --map, pushes that would get the object out where no sequence is achievable next to
    obstacles (their outcome predicted from the library's pushes of similar direction and
    offset); then the pushes farthest from every recorded one in push direction, off-centre
    offset and duration. The file is a list `pushlog record --commands` takes (with
    --configs 0, N must be prime — 5, 7, 11 …).

    \b
    Examples:
      pushlog library suggest libs/chair --n 7 --out suggested.yaml
      pushlog library suggest libs/chair --map office-3.yaml --n 7 --out suggested.yaml
      pushlog record --configs 0 --commands suggested.yaml --trials 8 --out more.mcap
      pushlog ingest more.mcap --out more_trials && pushlog build-library more_trials --out more
      pushlog library merge libs/chair more --out libs/chair-2
    """
    from pushlog.io.atomic import atomic_path, check_target  # noqa: PLC0415
    from pushlog.io.store.library import load_library  # noqa: PLC0415
    from pushlog.planning.world import load_world  # noqa: PLC0415
    from pushlog.sim.suggest import suggest, suggestions_yaml  # noqa: PLC0415 - pybullet

    check_target(out, overwrite=force)
    library = load_library(lib)
    world = load_world(map_path) if map_path is not None else None
    proposals = suggest(library, count, seed, world=world)
    where = f" --map {map_path}" if map_path is not None else ""
    command = f"pushlog library suggest {lib}{where} --n {count} --seed {seed} --out {out}"
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(suggestions_yaml(library, proposals, command), encoding="utf-8")
    if as_json:
        rows = [
            {"robot_in_object": list(s.robot_in_object), "duration_s": s.duration_s,
             "speed": s.speed, "why": s.why}
            for s in proposals
        ]  # fmt: skip
        click.echo(json.dumps({"out": str(out), "configurations": rows}, indent=2))
        return
    for s in proposals:
        click.echo(f"  {s.why}")
    _wrote(f"wrote {out}: {len(proposals)} configurations to record")


@library_group.command("show")
@click.argument("lib", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
def library_show(lib: Path, as_json: bool) -> None:
    """Print a table of the sequences: trials, mean final pose, stds, kept or dropped and why.

    \b
    Examples:
      pushlog library show libs/chair
      pushlog library show libs/chair --json | jq '.[] | select(.kept | not)'
    """
    from rich.table import Table  # noqa: PLC0415

    from pushlog.io.store.library import load_library  # noqa: PLC0415
    from pushlog.report import show_rows  # noqa: PLC0415

    library = load_library(lib)
    rows = show_rows(library)
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    table = Table(
        "id",
        "batch",
        "n",
        "outliers",
        "executed",
        "mean x y θ°",
        "std x y θ°",
        "kept",
        "why",
        box=None,
    )
    for r in rows:
        m, sd = r["mean"], r["std"]
        std = "-" if sd[0] is None else f"{sd[0]:.3f} {sd[1]:.3f} {math.degrees(sd[2]):5.1f}"
        table.add_row(
            str(r["id"]),
            str(r["batch"]),
            str(r["trials"]),
            str(r["outliers"]),
            str(r["executed"]),
            f"{m[0]:6.3f} {m[1]:6.3f} {math.degrees(m[2]):6.1f}",
            std,
            "[green]yes[/green]" if r["kept"] else "[red]no[/red]",
            "" if r["kept"] else _s(r["reason"]),
        )
    console = _console(min_width=130)
    console.print(
        f"{_s(lib)}: {_s(library.object_name)}, keyframe every {library.keyframe_every}, "
        f"batches of {library.batch_size}"
    )
    console.print(table)
    kept = sum(1 for r in rows if r["kept"])
    used = sum(r["trials"] for r in rows)
    out = sum(r["outliers"] for r in rows)
    console.print(
        f"{len(rows)} sequences: {kept} kept, {len(rows) - kept} dropped; "
        f"{used} trials used, {out} outliers excluded"
    )


@library_group.command("export")
@click.argument("lib", type=click.Path(path_type=Path))
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    required=True,
    help="Export as JSON (the interchange format).",
)
@click.option("--out", type=click.Path(path_type=Path), help="Write to a file instead of stdout.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def library_export(lib: Path, as_json: bool, out: Path | None, force: bool) -> None:
    """Export every sequence (keyframes, commands, μ, Σ, n, kept) and both footprints.

    \b
    Examples:
      pushlog library export libs/chair --json | jq '.sequences[0]'
      pushlog library export libs/chair --json --out chair.json
    """
    from pushlog.io.atomic import atomic_path, check_target  # noqa: PLC0415
    from pushlog.io.store.library import load_library  # noqa: PLC0415
    from pushlog.report import export  # noqa: PLC0415

    del as_json
    if out is not None:
        check_target(out, overwrite=force)
    text = json.dumps(export(load_library(lib)), indent=1)
    if out is None:
        click.echo(text)
        return
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(text + "\n")
    _wrote(f"wrote {out}")


@library_group.command("plot")
@click.argument("lib", type=click.Path(path_type=Path))
@click.option(
    "--out", type=click.Path(path_type=Path), required=True, help="PNG (or SVG, PDF) to write."
)
@click.option("--kept-only", is_flag=True, help="Leave the dropped sequences out.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def library_plot(lib: Path, out: Path, kept_only: bool, force: bool) -> None:
    """Draw the library like the paper's Fig. 2(b): starts, paths, means, 3σ ellipses, ids.

    \b
    Examples:
      pushlog library plot libs/chair --out chair.png
      pushlog library plot libs/chair --kept-only --out chair.pdf
    """
    from pushlog.io.atomic import check_target  # noqa: PLC0415
    from pushlog.io.store.library import load_library  # noqa: PLC0415
    from pushlog.report import check_figure_path, plot  # noqa: PLC0415

    check_figure_path(out)
    check_target(out, overwrite=force)
    plot(load_library(lib), out, show_dropped=not kept_only, overwrite=force)
    _wrote(f"wrote {out}")


@cli.command("scene")
@click.argument("family", type=click.Choice(["office", "ward", "doorways", "corridor"]))
@seed_option("Layout seed: the same seed gives the same scene on any machine.")
@click.option(
    "--size",
    nargs=2,
    type=FiniteRange(8.0, 40.0),
    default=(15.0, 15.0),
    show_default=True,
    help="Width and height, m.",
)
@click.option(
    "--density",
    type=FiniteRange(0.0, 3.0),
    default=1.0,
    show_default=True,
    help="How much furniture (1: the family's usual).",
)
@click.option(
    "--parked",
    type=click.IntRange(0, 10),
    default=2,
    show_default=True,
    help="Passive objects parked in the room (obstacles to the planner).",
)
@click.option("--out", type=click.Path(path_type=Path), required=True, help="Scene YAML.")
@click.option("--png", type=click.Path(path_type=Path), default=None, help="Also draw it.")
@click.option("--force", is_flag=True, help="Overwrite --out (and --png) if they exist.")
@click.option("--json", "as_json", is_flag=True, help="Print what was written as JSON.")
def scene_cmd(
    family: str,
    seed: int,
    size: tuple[float, float],
    density: float,
    parked: int,
    out: Path,
    png: Path | None,
    force: bool,
    as_json: bool,
) -> None:
    """Generate a scene of a seeded family (office, ward, doorways, corridor).

    The scene file is an ordinary pushlog scene (plan, execute and bench take it); the
    same family and seed in a bench suite give the same scene.

    \b
    Examples:
      pushlog scene office --seed 3 --out office-3.yaml --png office-3.png
      pushlog scene doorways --seed 1 --density 1.5 --out doorways-1.yaml
      pushlog plan --library lib/ --map office-3.yaml --start 2 2 0 --goal 11 5 0 --out plan.mcap
    """
    import yaml  # noqa: PLC0415

    from pushlog.io.atomic import atomic_path, check_target  # noqa: PLC0415
    from pushlog.planning.scenes import SceneSpec, generate  # noqa: PLC0415
    from pushlog.planning.world import scene_world  # noqa: PLC0415

    check_target(out, overwrite=force)
    if png is not None:
        check_target(png, overwrite=force)
    doc = generate(SceneSpec(family, seed, size, density, parked))
    world = scene_world(doc, out)
    header = f"# {family}-{seed}: generated by pushlog {pushlog.__version__} (pushlog scene)\n"
    with atomic_path(out, overwrite=force) as tmp:
        tmp.write_text(header + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
    if png is not None:
        from pushlog.report import draw_world  # noqa: PLC0415

        with atomic_path(png, overwrite=True) as tmp:
            draw_world(world, tmp, f"{family}-{seed}")
    free = 100.0 * (1.0 - float(world.grid.occupied.mean()))
    if as_json:
        summary = {
            "path": str(out),
            "family": family,
            "seed": seed,
            "size_m": [world.width, world.height],
            "obstacles": len(doc["obstacles"]),
            "parked_objects": len(doc["objects"]),
            "free_percent": round(free, 2),
            "png": str(png) if png else None,
        }
        click.echo(json.dumps(summary, indent=2))
        return
    _wrote(
        f"wrote {out}: {family}-{seed}, {world.width:g} m × {world.height:g} m, "
        f"{len(doc['obstacles'])} obstacles, {len(doc['objects'])} parked objects, "
        f"{free:.0f} % free" + (f"; drawn in {png}" if png else "")
    )


@cli.command("plan")
@LIBRARY_OPTION
@MAP_OPTION
@click.option(
    "--start",
    nargs=3,
    type=float,
    required=True,
    help="Object start pose X Y THETA (map, m and rad).",
)
@click.option(
    "--goal",
    nargs=3,
    type=float,
    required=True,
    help="Object goal pose X Y THETA (map, m and rad).",
)
@click.option(
    "--robot-start",
    nargs=3,
    type=float,
    default=None,
    help=(
        "Robot pose X Y THETA before the first push (map, m and rad; default: at the first "
        "push's start)."
    ),
)
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Plan MCAP to write.")
@seed_option("Seed of the planner.")
@click.option(
    "--time-limit",
    type=FiniteRange(min=0, min_open=True, max=86_400),
    default=None,
    help="Give up after this many seconds for the whole command, all --tries (status TIMEOUT).",
)
@click.option(
    "--node-cap",
    type=click.IntRange(min=1, max=5_000_000),
    default=33_750,
    show_default=True,
    help="Give up at this many nodes (status NO_PLAN).",
)
@click.option(
    "--goal-bias",
    type=FiniteRange(0.0, 1.0),
    default=0.2,
    show_default=True,
    help="Probability of sampling the goal.",
)
@click.option(
    "--delta",
    type=FiniteRange(min=0, min_open=True, max=100),
    default=0.2,
    show_default=True,
    help="Goal position tolerance, m.",
)
@click.option(
    "--omega",
    type=FiniteRange(min=0, min_open=True, max=math.pi),
    default=math.pi / 9,
    show_default=True,
    help="Goal heading tolerance, rad.",
)
@click.option(
    "--zeta",
    type=FiniteRange(0.0, 10.0),
    default=3.0,
    show_default=True,
    help="Sigma-point spread.",
)
@click.option(
    "--clearance",
    type=FiniteRange(0.0, 1.0),
    default=0.0,
    show_default=True,
    help="Metres the object's keyframes and sigma points keep from obstacles (beyond 6 cm).",
)
@click.option(
    "--tries",
    default=1,
    show_default=True,
    type=click.IntRange(min=1, max=1000),
    help="Plan this many times (seeds SEED…) and keep the fewest pushes.",
)
@click.option(
    "--improve",
    default=0,
    show_default=True,
    type=click.IntRange(min=0, max=10_000_000),
    help="After the first plan, search this many lattice nodes for one of fewer pushes "
    "(a count, not a time: the same plan on any machine; 3000 took the benchmark plans "
    "from 1.8x to 1.0x the fewest pushes found, at half the whole plan's time).",
)
@click.option(
    "--risk-weight",
    default=0.0,
    show_default=True,
    type=FiniteRange(0.0, 100.0),
    help="With --improve: a push that ends at an obstacle costs this many pushes more, "
    "falling to 0 at 0.3 m of clearance (plans that keep away from obstacles).",
)
@click.option("--tree", is_flag=True, help="Add the search tree to the plan file.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as one JSON object.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
@click.option(
    "--predict",
    default=0,
    show_default=True,
    type=click.IntRange(min=0, max=10_000),
    help="Execute the plan this many times in the recording's model (each push lands where "
    "one of its recorded trials did; monitor, learning and replans as pushlog execute) and "
    "report the chance to place and the pushes it takes; stored in the plan file.",
)
def plan_cmd(
    library_path: Path,
    map_path: Path,
    start: tuple[float, float, float],
    goal: tuple[float, float, float],
    robot_start: tuple[float, float, float] | None,
    out: Path | None,
    seed: int,
    time_limit: float | None,
    node_cap: int,
    goal_bias: float,
    delta: float,
    omega: float,
    zeta: float,
    clearance: float,
    tries: int,
    improve: int,
    risk_weight: float,
    tree: bool,
    as_json: bool,
    force: bool,
    predict: int,
) -> None:
    """Plan achievable pushes from START to GOAL with the sequence-RRT.

    Exit codes: 0 EXACT, 3 NO_PLAN (node cap), 4 TIMEOUT, 5 INVALID_START,
    6 INVALID_GOAL, 2 bad input.

    \b
    Examples:
      pushlog plan --library libs/chair --map datasets/maps/cluttered_room.yaml \\
          --start 2 2 0 --goal 12 8 1.57 --out plan.mcap
      pushlog plan --library libs/chair --map datasets/maps/ros/cluttered_room.yaml \\
          --start 2 2 0 --goal 12 8 1.57 --json
      pushlog plan --library libs/chair --map datasets/maps/cluttered_room.yaml \\
          --start 2 2 0 --goal 12 8 1.57 --improve 3000 --out plan.mcap
      pushlog plan --library libs/chair --map datasets/maps/cluttered_room.yaml \\
          --start 2 2 0 --goal 12 8 1.57 --improve 3000 --predict 20 --out plan.mcap
    """
    import numpy as np  # noqa: PLC0415

    from pushlog.api import plan_to_file  # noqa: PLC0415
    from pushlog.planning.rrt import PlanParams  # noqa: PLC0415
    from pushlog.types.plan import EXIT_CODES, Status  # noqa: PLC0415

    if risk_weight > 0 and improve == 0:
        _info("note: --risk-weight acts only in the --improve search; add --improve 3000")

    params = PlanParams(
        goal_bias,
        delta,
        omega,
        zeta,
        node_cap,
        time_limit,
        clearance=clearance,
        improve=improve,
        risk_weight=risk_weight,
    )
    result = plan_to_file(
        library_path,
        map_path,
        start,
        goal,
        params,
        seed,
        tries,
        robot_start,
        out,
        tree=tree,
        force=force,
        predict=predict,
    )
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2))
    else:
        console = _console()
        if result.status is Status.EXACT:
            console.print(
                f"[green]EXACT[/green]: {len(result.steps)} pushes, {result.nodes} nodes, "
                f"{result.planning_time_s:.3f} s; the robot drives {result.approach_m:.1f} m "
                "between pushes"
            )
            if (record := result.params.get("improve")) is not None:
                console.print(
                    f"  --improve: first plan {record['first_pushes']} pushes, "
                    f"{record['expanded']} of {record['budget']} lattice nodes expanded"
                )
            if (pred := result.params.get("prediction")) is not None:
                console.print(
                    f"  predicted over {pred['runs']} model executions: placed "
                    f"{pred['placed']} ({100 * pred['p_place']:.0f} %), "
                    f"{pred['mean_pushes']:.1f} pushes (90 %: ≤ {pred['p90_pushes']:.0f}), "
                    f"{pred['mean_replans']:.1f} replans"
                )
            for st in result.steps:
                a, b = np.round(st.start, 2).tolist(), np.round(st.expected, 2).tolist()
                console.print(f"  {st.index:3d}  sequence {st.sequence_id:3d}  from {a}  to {b}")
            if out is not None:
                _wrote(f"wrote {out}")
        elif result.status in (Status.INVALID_START, Status.INVALID_GOAL):
            # bad input, not a planning outcome: an error line like every other command's
            click.echo(
                f"pushlog: error: {result.status.value}: {_one_line(result.message)}", err=True
            )
        else:
            console.print(f"[red]{result.status.value}[/red]: {_s(result.message)}")
    if result.status not in (Status.INVALID_START, Status.INVALID_GOAL):
        _gap_notes(result.params.get("library_gaps", []), library_path)
    if result.status is not Status.EXACT:
        sys.exit(EXIT_CODES[result.status])


@cli.command("serve")
@LIBRARY_OPTION
@MAP_OPTION
@click.option(
    "--socket",
    "socket_path",
    type=click.Path(path_type=Path),
    help="Also answer on this Unix socket (JSON lines, one connection at a time); without "
    "it, on stdin/stdout.",
)
@click.option("--force", is_flag=True, help="Replace a socket file left at --socket.")
def serve_cmd(library_path: Path, map_path: Path, socket_path: Path | None, force: bool) -> None:
    """Plan on request: load a library and a map once, answer JSON lines (for a robot's driver).

    Each request is one JSON object on a line, {"start": [x, y, theta], "goal": [...]} and
    optionally "id", "seed", "tries", "improve", "risk_weight", "node_cap", "time_limit",
    "clearance", "robot_start", "out" (a plan file to write), "force", "tree"; each answer
    is one line: `pushlog plan --json`'s fields with "id" and "ok", or "error" (one line,
    and the server goes on). It ends at the end of its input (or on SIGINT/SIGTERM with
    --socket). From Python: pushlog.api.PlanService.

    \b
    Examples:
      pushlog serve --library libs/chair --map datasets/maps/small_room.yaml
      echo '{"id": 1, "start": [1.5, 1.5, 0], "goal": [4.2, 2, 1]}' | \\
          pushlog serve --library libs/chair --map datasets/maps/small_room.yaml
      pushlog serve --library libs/chair --map room.yaml --socket /tmp/pushlog.sock
    """
    from pushlog.api import PlanService  # noqa: PLC0415

    service = PlanService(library_path, map_path)
    what = f"{library_path} in {map_path}"
    if socket_path is None:
        _info(f"serving {what}: one JSON request per line on stdin, answers on stdout")
        for line in sys.stdin:
            if line.strip():
                click.echo(json.dumps(_answer_line(service, line)))
                sys.stdout.flush()
        return
    _serve_socket(service, socket_path, force=force, what=what)


def _answer_line(service: Any, line: str) -> dict[str, Any]:  # noqa: ANN401 - a PlanService
    try:
        request = json.loads(line)
    except ValueError as err:
        service.requests += 1
        return {"id": None, "ok": False, "error": f"request {service.requests}: not JSON: {err}"}
    answer: dict[str, Any] = service.answer(request)
    return answer


def _serve_socket(service: Any, path: Path, *, force: bool, what: str) -> None:  # noqa: ANN401
    """Answer JSON lines on a Unix socket until SIGINT or SIGTERM; remove the socket then."""
    import signal  # noqa: PLC0415
    import socketserver  # noqa: PLC0415
    import stat  # noqa: PLC0415

    if path.exists() or path.is_symlink():
        is_socket = stat.S_ISSOCK(path.lstat().st_mode)
        if not (force and is_socket):
            fix = "pass --force to replace it" if is_socket else "choose another --socket path"
            raise PushlogError(
                f"{path}: exists already ({'a socket' if is_socket else 'not a socket'}); {fix}"
            )
        path.unlink()

    class Handler(socketserver.StreamRequestHandler):
        def handle(self) -> None:
            for raw in self.rfile:
                line = raw.decode("utf-8", errors="replace")
                if line.strip():
                    self.wfile.write((json.dumps(_answer_line(service, line)) + "\n").encode())
                    self.wfile.flush()

    try:
        server = socketserver.UnixStreamServer(str(path), Handler)
    except OSError as err:
        raise PushlogError(
            f"{path}: cannot listen there: {err.strerror}; choose another --socket"
        ) from err

    def stop(_signum: int, _frame: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    _info(f"serving {what} on {path}: one JSON request per line, one answer per line")
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        _info(f"stopped after {service.requests} requests")
    finally:
        server.server_close()
        path.unlink(missing_ok=True)


@cli.command("execute")
@click.argument("plan_file", type=click.Path(path_type=Path), required=False)
@click.option(
    "--library",
    "library_path",
    type=click.Path(path_type=Path),
    help="Library (default: the one the plan names).",
)
@click.option(
    "--map",
    "map_path",
    type=click.Path(path_type=Path),
    help="Scene or ROS map (default: the plan's).",
)
@click.option(
    "--start",
    nargs=3,
    type=float,
    default=None,
    help="Object start X Y THETA (map, m and rad; without a plan file).",
)
@click.option(
    "--goal",
    nargs=3,
    type=float,
    default=None,
    help="Object goal X Y THETA (map, m and rad; without a plan file).",
)
@click.option(
    "--out", type=click.Path(path_type=Path), default=None, help="Execution log MCAP to write."
)
@seed_option("Seed of the (re)planner.")
@click.option(
    "--max-pushes",
    default=60,
    show_default=True,
    type=click.IntRange(min=1, max=10_000),
    help="Stop after this many pushes.",
)
@click.option(
    "--max-replans",
    default=20,
    show_default=True,
    type=click.IntRange(min=0, max=10_000),
    help="Stop after this many replans.",
)
@click.option(
    "--monitor",
    default="predictive",
    show_default=True,
    type=click.Choice(["predictive", "chi2"]),
    help="Deviation test after each push: the 95 % prediction region of the sequence's n "
    "trials (Hotelling T²; 25.6 at n = 8), or the paper's fixed χ²₃ = 7.81.",
)
@click.option(
    "--replan-goal",
    default="strict",
    show_default=True,
    type=click.Choice(["strict", "relaxed", "auto"]),
    help="Goal tolerances of a replan: strict, the goal's own 0.2 m and π/9 (less a "
    "camera's goal margin: a replan's plan ends where the robot stops), or relaxed, the "
    "paper's, grown with the distance still to go; auto: strict with --sensing ideal, "
    "relaxed through a camera.",
)
@click.option(
    "--max-sim-time",
    default=1800.0,
    show_default=True,
    help="Stop after this much simulated time, s.",
)
@click.option(
    "--floor",
    default="hard",
    show_default=True,
    type=click.Choice(sorted(FLOORS)),
    help="Floor of the simulated world.",
)
@sensing_option(
    "How the robot sees the object: the simulator's pose, its camera's tag detections, "
    "or its depth camera's cloud registered with the object's model (open3d ICP); tags "
    "and depth see through its noisy localization."
)
@click.option(
    "--improve",
    default=EXECUTE_IMPROVE,
    show_default=True,
    type=click.IntRange(min=0, max=10_000_000),
    help="Plans and replans: search this many lattice nodes for fewer pushes after the "
    "first solution (see pushlog plan --improve; 0: the paper's first solutions).",
)
@click.option(
    "--risk-weight",
    default=EXECUTE_RISK_WEIGHT,
    show_default=True,
    type=FiniteRange(0.0, 100.0),
    help="With --improve: the extra cost, in pushes, of a push that ends at an obstacle.",
)
@click.option(
    "--learn/--no-learn",
    default=True,
    show_default=True,
    help="Merge each executed push (at rest, no contact) into the run's working copy of "
    "the library, so that the rest of the run plans and monitors with what it did here.",
)
@live_options
@click.option("--json", "as_json", is_flag=True, help="Print the result as one JSON object.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def execute_cmd(
    plan_file: Path | None,
    library_path: Path | None,
    map_path: Path | None,
    start: tuple[float, float, float] | None,
    goal: tuple[float, float, float] | None,
    out: Path | None,
    seed: int,
    max_pushes: int,
    max_replans: int,
    monitor: str,
    replan_goal: str,
    max_sim_time: float,
    floor: str,
    sensing: str,
    improve: int,
    risk_weight: float,
    learn: bool,
    live: LiveLog | None,
    as_json: bool,
    force: bool,
) -> None:
    """Execute a plan in pybullet: replay, monitor (p = 0.05), replan (paper §3.4).

    Exit codes: 0 placed (0.2 m, π/9), 8 not placed (a limit or no plan), 2 bad input.

    \b
    Examples:
      pushlog execute plan.mcap --out run.mcap
      pushlog execute --library libs/chair --map datasets/maps/small_room.yaml \\
          --start 1.5 1.5 0 --goal 4.2 2 1 --out run.mcap --json
      pushlog execute plan.mcap --live --live-wait   # in Foxglove: ws://127.0.0.1:8765
    """
    from pushlog.api import execute_plan  # noqa: PLC0415
    from pushlog.execution.policy import ExecuteParams  # noqa: PLC0415
    from pushlog.planning.rrt import PlanParams  # noqa: PLC0415

    if plan_file is None and (
        library_path is None or map_path is None or start is None or goal is None
    ):
        raise click.UsageError("give a PLAN file, or --library, --map, --start and --goal")
    params = ExecuteParams(
        max_pushes=max_pushes,
        max_replans=max_replans,
        monitor=monitor,
        replan_goal=replan_goal,
        max_sim_s=max_sim_time,
        floor=floor,
        sensing=sensing,
        learn=learn,
    )
    with _serving(live, "execution") as served:
        result = execute_plan(
            plan_file,
            params,
            library_path=library_path,
            map_path=map_path,
            start=start,
            goal=goal,
            seed=seed,
            out=out,
            force=force,
            plan_params=PlanParams(improve=improve, risk_weight=risk_weight),
            live=served,
        )
        if served is not None:
            placed = "placed" if result.success else "not placed"
            served.end(f"{placed}: {result.reason}; {result.pushes} pushes")
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2))
    else:
        console = _console()
        verdict = "[green]placed[/green]" if result.success else "[red]not placed[/red]"
        console.print(
            f"{verdict}: {result.reason}; error {result.position_error_m:.3f} m / "
            f"{math.degrees(result.heading_error_rad):.1f}°; {result.pushes} pushes, "
            f"{result.replans} replans, {result.collisions} collisions; "
            f"{result.sim_time_s:.0f} s simulated in {result.wall_time_s:.1f} s"
        )
        if out is not None:
            _wrote(f"wrote {out}")
    if not result.success:
        sys.exit(8)


@cli.command("evaluate")
@LIBRARY_OPTION
@MAP_OPTION
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    required=True,
    help="Output directory (CSV, PNG, summary.json).",
)
@click.option(
    "--start",
    nargs=3,
    type=float,
    default=None,
    help="Object start pose (default: a random free pose).",
)
@click.option(
    "--goals",
    default=20,
    show_default=True,
    type=click.IntRange(min=1, max=10_000),
    help="Random collision-free goals per batch.",
)
@click.option(
    "--attempts",
    default=10,
    show_default=True,
    type=click.IntRange(min=1, max=1000),
    help="Planning attempts per goal.",
)
@click.option(
    "--target-share",
    default=0.9,
    show_default=True,
    help="Stop adding batches once this share of goals is reached.",
)
@click.option(
    "--time-limit",
    type=FiniteRange(min=0, min_open=True, max=86_400),
    default=120.0,
    show_default=True,
    help="Safety net, seconds per planning attempt (the node cap decides; never reached normally).",
)
@seed_option("Seed of start and goals.")
@executor_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def evaluate_cmd(
    library_path: Path,
    map_path: Path,
    out: Path,
    start: tuple[float, float, float] | None,
    goals: int,
    attempts: int,
    target_share: float,
    time_limit: float,
    seed: int,
    executor: Executor,
    as_json: bool,
    force: bool,
) -> None:
    """Proficiency of a library as batches of m sequences are added (paper Fig. 4).

    \b
    Examples:
      pushlog evaluate --library libs/chair --map datasets/maps/cluttered_room.yaml --out eval/
      pushlog evaluate --library libs/chair --map datasets/maps/empty_15x15.yaml \\
          --goals 5 --attempts 3 --out eval_small/ --json
      pushlog evaluate --library libs/chair --map datasets/maps/cluttered_room.yaml \\
          --executor ray --address auto --out eval/
    """
    from rich.table import Table  # noqa: PLC0415

    from pushlog.api import evaluate_to_dir  # noqa: PLC0415
    from pushlog.evaluate import EvaluateParams  # noqa: PLC0415

    params = EvaluateParams(goals, attempts, target_share, seed, time_limit)
    console = _console(stderr=True)
    with _progress(console, "evaluate") as bar:
        task = bar.add_task("plans", total=None)
        ev = evaluate_to_dir(
            library_path,
            map_path,
            out,
            start,
            params,
            executor=executor,
            force=force,
            progress=lambda k, n: bar.update(task, completed=k, total=n),
        )
    if as_json:
        click.echo(json.dumps(ev.to_json(), indent=2))
        return
    table = Table(
        "batch",
        "sequences",
        "goals reached",
        "attempts ok",
        "mean pushes",
        "std",
        "median ms",
        box=None,
    )
    for r in ev.rows:
        table.add_row(
            str(r.batch),
            str(r.sequences),
            f"{100 * r.share_reached:.0f} %",
            f"{100 * r.success_rate:.0f} %",
            f"{r.mean_pushes:.1f}",
            f"{r.std_pushes:.1f}",
            f"{r.median_time_ms:.0f}",
        )
    console.print(table)
    stop = "target share reached" if ev.stopped_at_batch is not None else "all batches used"
    _wrote(f"wrote {out}/proficiency.csv, proficiency.png, summary.json ({stop})")


@cli.command("bench")
@click.option(
    "--suite",
    type=click.Path(path_type=Path),
    default=Path("datasets/bench/suite.yaml"),
    show_default=True,
    help="Suite YAML.",
)
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    required=True,
    help="Output directory (runs.csv, summary.md).",
)
@click.option(
    "--tasks-per-scene",
    type=click.IntRange(1, 1000),
    default=None,
    help="Run the first N tasks of each scene and object only (the suite's draw, cut short).",
)
@click.option(
    "--planner",
    "planners",
    type=click.Choice(["pushlog", "baseline"]),
    multiple=True,
    help="Run only this planner (repeat for both; default: the suite's).",
)
@click.option(
    "--rounds",
    type=click.IntRange(1, 100),
    default=None,
    help=(
        "Learn from use: run pushlog's planner N rounds on the same and on fresh tasks, "
        "updating the libraries with each round's executions."
    ),
)
@executor_options
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--force", is_flag=True, help="Overwrite --out if it exists.")
def bench_cmd(
    suite: Path,
    out: Path,
    tasks_per_scene: int | None,
    planners: tuple[str, ...],
    rounds: int | None,
    executor: Executor,
    as_json: bool,
    force: bool,
) -> None:
    """Benchmark pushlog's planner against the achievability-unaware baseline in pybullet.

    \b
    Examples:
      pushlog bench --out bench/
      pushlog bench --suite datasets/bench/generalization.yaml --out bench-gen/
      pushlog bench --suite datasets/bench/generalization.yaml --tasks-per-scene 2 --out quick/
      pushlog bench --suite my_suite.yaml --out bench/ --json
      pushlog bench --out bench/ --executor ray --address auto
      pushlog bench --suite datasets/bench/learning.yaml --rounds 3 --out learning/

    With --rounds, each round's executions are ingested and merge into the libraries the
    next round plans with; --out gets the learning curve (summary.md, learning.png),
    calibration.csv per sequence, and every round's library under libraries/.
    """
    from pushlog.bench import PAPER_MEAN_REPLANS, load_suite, run_suite, write_bench  # noqa: PLC0415
    from pushlog.io.atomic import check_target  # noqa: PLC0415

    check_target(out, overwrite=force)
    doc = load_suite(suite)
    if tasks_per_scene is not None:  # the draw is prefix-stable: the suite's first N tasks
        doc["tasks_per_scene"] = tasks_per_scene
    if planners:
        doc["planners"] = list(planners)
    console = _console(stderr=True)
    if rounds is not None:
        if set(planners) - {"pushlog"}:
            raise click.UsageError("--rounds runs pushlog's planner only; drop --planner baseline")
        _bench_rounds(doc, rounds, out, executor, console, as_json=as_json, force=force)
        return
    with _progress(console, "bench") as bar:
        task = bar.add_task("runs", total=None)
        runs = run_suite(
            doc,
            progress=lambda what, k, n: bar.update(task, completed=k, total=n, description=what),
            executor=executor,
        )
    result = write_bench(runs, out, overwrite=force, suite=doc)
    if as_json:
        click.echo(json.dumps({**result, "paper_mean_replans": PAPER_MEAN_REPLANS}, indent=2))
        return
    click.echo((out / "summary.md").read_text())  # as is: markdown, not wrapped
    _wrote(f"wrote {out}/runs.csv, {out}/summary.md and {out}/bench.json (suite, package versions)")


def _bench_rounds(
    doc: dict[str, Any],
    rounds: int,
    out: Path,
    executor: Executor,
    console: Console,
    *,
    as_json: bool,
    force: bool,
) -> None:
    """Run ``pushlog bench --rounds`` and write its learning curve."""
    from pushlog.bench import run_rounds  # noqa: PLC0415
    from pushlog.learning import write_rounds  # noqa: PLC0415

    with _progress(console, "bench") as bar:
        task = bar.add_task("runs", total=None)
        result = run_rounds(
            doc,
            rounds,
            progress=lambda what, k, n: bar.update(task, completed=k, total=n, description=what),
            executor=executor,
        )
    summary = write_rounds(result, out, overwrite=force)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    click.echo((out / "summary.md").read_text())
    _wrote(f"wrote {out}/runs.csv, calibration.csv, summary.md, learning.png and libraries/")


@cli.command("review")
@click.argument("file", type=click.Path(path_type=Path))
@click.option(
    "--html",
    "html_out",
    type=click.Path(path_type=Path),
    default=None,
    help="Write a self-contained HTML report.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@click.option("--force", is_flag=True, help="Overwrite --html if it exists.")
def review_cmd(file: Path, html_out: Path | None, as_json: bool, force: bool) -> None:
    """Summarise a pushlog MCAP (trial log, plan, execution log); draw it as HTML.

    \b
    Examples:
      pushlog review pushlog-demo/run.mcap
      pushlog review pushlog-demo/plan.mcap --html plan.html
    """
    from pushlog.io.atomic import atomic_path, check_target  # noqa: PLC0415
    from pushlog.review import review, to_html  # noqa: PLC0415

    if html_out is not None:
        check_target(html_out, overwrite=force)
    rv = review(file)
    if html_out is not None:
        with atomic_path(html_out, overwrite=force) as tmp:
            tmp.write_text(to_html(rv), encoding="utf-8")
    if as_json:
        click.echo(
            json.dumps(
                {
                    "path": rv.path,
                    "kind": rv.kind,
                    **rv.summary,
                    "d2": rv.d2,
                    "thresholds": rv.thresholds,
                },
                indent=2,
            )
        )
        return
    console = _console()
    console.print(f"[bold]{_s(rv.path)}[/bold]: {_s(rv.kind)}")
    for k, v in rv.summary.items():
        console.print(f"  {_s(k)}: {_s(v)}")
    if rv.d2:
        flagged = sum(v > thr for v, thr in zip(rv.d2, rv.thresholds, strict=True))
        limits = sorted({round(thr, 2) for thr in rv.thresholds})
        console.print(
            f"  d² per step: {', '.join(f'{v:.1f}' for v in rv.d2)} "
            f"({flagged} above the step's threshold: {', '.join(map(str, limits))})"
        )
    if html_out is not None:
        _wrote(f"wrote {html_out}")


def _in_process(args: list[str]) -> int:
    """Run one pushlog command line in this process; return its exit code.

    The stage runs with the outer command's -q / -v.
    """
    flags = {-1: ["-q"], 0: [], 1: ["-v"]}[_VERBOSITY[0]]
    try:
        cli.main(args=[*flags, *args], prog_name="pushlog", standalone_mode=False)
    except SystemExit as stop:
        return int(stop.code or 0)
    return 0


def _assignments(pairs: tuple[str, ...]) -> dict[str, str | list[str]]:
    """Parse ``--set NAME=VALUE`` (a VALUE with spaces is a list: ``start='1 2 0'``)."""
    out: dict[str, str | list[str]] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name:
            raise click.BadParameter(f"{pair!r}: expected NAME=VALUE", param_hint="--set")
        out[name] = value.split() if " " in value.strip() else value
    return out


@cli.command("run")
@click.argument("pipeline_file", type=click.Path(path_type=Path))
@click.option("--profile", default=None, help="A profile of the pipeline's variables.")
@click.option(
    "assignments",
    "--set",
    multiple=True,
    metavar="NAME=VALUE",
    help="Set a pipeline variable; repeatable.",
)
@click.option("--json", "as_json", is_flag=True, help="Print what ran and was skipped as JSON.")
def run_cmd(
    pipeline_file: Path, profile: str | None, assignments: tuple[str, ...], as_json: bool
) -> None:
    """Run a pipeline of pushlog stages; re-runs redo only what changed (like make).

    \b
    Examples:
      pushlog run pipelines/demo.yaml
      pushlog run pipelines/demo.yaml --profile quick --set dir=/tmp/quick
    """
    from pushlog.pipeline import load_pipeline, run_pipeline  # noqa: PLC0415

    done = run_pipeline(
        load_pipeline(pipeline_file, profile=profile, overrides=_assignments(assignments)),
        _in_process,
        _info,
    )
    if as_json:
        click.echo(json.dumps(done, indent=2))
        return
    _info(f"ran {len(done['ran'])} stage(s), skipped {len(done['skipped'])} up to date")


@cli.command("demo")
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    default=Path("pushlog-demo"),
    show_default=True,
    help="Directory for every artifact.",
)
@click.option("--trials", default=8, show_default=True, help="Trials per configuration.")
@click.option(
    "--quick", is_flag=True, help="A reduced run for CI: 7 configurations × 3 trials, a small room."
)
@click.option("--force", is_flag=True, help="Replace an existing --out directory.")
def demo_cmd(out: Path, trials: int, quick: bool, force: bool) -> None:
    """Run the pipeline end to end: record → ingest → build → plot → plan → execute.

    Every artifact goes under --out (default ./pushlog-demo/); an existing one is only
    replaced with --force.

    \b
    Examples:
      pushlog demo
      pushlog demo --quick --out /tmp/demo --force
    """
    from pushlog.api import demo  # noqa: PLC0415
    from pushlog.shipped import resolve  # noqa: PLC0415

    def report(line: str) -> None:
        _info(f"\n{line}")

    demo(out, _in_process, report, trials=trials, quick=quick, force=force)
    log, trials_dir, lib, fig = (
        out / "chair.mcap",
        out / "trials",
        out / "libs" / "chair",
        out / "library.png",
    )
    plan_file, run_file = out / "plan.mcap", out / "run.mcap"
    _info(
        "\nartifacts:\n"
        f"  {log}  the trial log: open it in Foxglove (File → Open local file) and add a 3D panel\n"
        f"  {trials_dir}/  the trials dataset (frames.parquet, trials.parquet, manifest.json)\n"
        f"  {lib}/  the sequence library (pushlog library show / export --json)\n"
        f"  {fig}  the library drawn like the paper's Fig. 2(b)\n"
        f"  {plan_file}  the plan: map, ghosts, 3σ ellipses, approach paths (Foxglove)\n"
        f"  {run_file}  the execution in pybullet: robot and object moving, expected ellipses, d²\n"
        f"  Foxglove layout for all of them: {resolve('foxglove/pushlog-layout.json')}"
    )


@cli.command("data")
@click.argument("name", required=False)
@click.option("--json", "as_json", is_flag=True, help="Print the list (or the path) as JSON.")
def data_cmd(name: str | None, as_json: bool) -> None:
    """List the data pushlog ships, or print where one shipped file is installed.

    Maps, bench suites, pipelines, object models and the Foxglove layout ship inside the
    package. Every command takes them by their checkout names (datasets/maps/…,
    pipelines/…) or as package://pushlog/… from any directory; a file of yours with the
    same path wins.

    \b
    Examples:
      pushlog data
      pushlog data datasets/maps/small_room.yaml
      cp "$(pushlog data foxglove/pushlog-layout.json)" .
    """
    from pushlog.shipped import catalogue, resolve  # noqa: PLC0415

    if name is not None:
        found = resolve(name)
        if not found.is_file():
            raise PushlogError(f"{name}: not a shipped file; list them with `pushlog data`")
        where = str(found.resolve())
        click.echo(json.dumps({"name": name, "path": where}) if as_json else where)
        return
    files = catalogue()
    if as_json:
        click.echo(json.dumps(files, indent=2))
        return
    for folder, names in files.items():
        click.echo(f"{folder}:")
        for n in names:
            click.echo(f"  {n}")


def _one_line(text: str) -> str:
    """Collapse a message to one line (YAML, Parquet and click messages span several).

    Control characters left (terminal escapes in a file name) are shown as escapes.
    """
    flat = " ".join(text.split())
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in flat)


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; turn pushlog's errors into one line on stderr and exit code 2."""
    try:
        cli.main(args=argv, prog_name="pushlog", standalone_mode=False)
    except PushlogError as err:
        if _VERBOSITY[0] > 0:  # -v: the traceback too, for a bug report
            import traceback  # noqa: PLC0415

            traceback.print_exc()
        click.echo(f"pushlog: error: {_one_line(str(err))}", err=True)
        sys.exit(EXIT_USAGE_OR_INPUT)
    except click.exceptions.Abort:
        click.echo("pushlog: aborted", err=True)
        sys.exit(130)
    except click.UsageError as err:
        ctx = err.ctx
        where = f"`{ctx.command_path} --help`" if ctx is not None else "`pushlog --help`"
        message = _one_line(err.format_message()).rstrip(".")
        click.echo(f"pushlog: error: {message}; see {where}", err=True)
        sys.exit(err.exit_code)
    except click.ClickException as err:
        click.echo(f"pushlog: error: {_one_line(err.format_message())}", err=True)
        sys.exit(err.exit_code)
    except click.exceptions.Exit as err:
        sys.exit(err.exit_code)


def entry() -> None:
    """Run :func:`main` as a program (the ``pushlog`` script, ``python -m pushlog.cli``).

    Once the command is done and the exit handlers have run, the process ends with
    ``os._exit``: Arrow's native thread pools can abort the interpreter's own shutdown
    (SIGABRT, "terminate called without an active exception", apache/arrow#34314), which
    turned a finished command's exit code into -6 (seen under load, after `library show`).
    """
    import atexit  # noqa: PLC0415
    import os  # noqa: PLC0415

    if sys.stdout is None:  # started with stdout closed (`pushlog info LOG >&-`)
        sys.stdout = open(os.devnull, "w")  # noqa: PTH123, SIM115 - lives until os._exit
    for stream in (sys.stdout, sys.stderr):
        # a terminal or pipe whose encoding cannot carry μ, σ or ² (an ASCII locale):
        # replace those characters rather than fail
        if stream is not None and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
    sys.stdout = _PipeGuard(sys.stdout)
    try:
        main()
        code = 0
    except _PipeClosed:
        code = _os_error(BrokenPipeError(errno.EPIPE, "the reader closed the pipe"))
    except _StdoutFailed as failed:
        code = _os_error(failed.err, stdout=True)
    except SystemExit as stop:
        code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
        if stop.code is not None and not isinstance(stop.code, int):
            _say(str(stop.code))
    except OSError as err:
        code = _os_error(err)
    atexit._run_exitfuncs()  # noqa: SLF001 - what finalization would run first
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except _PipeClosed:
            code = _os_error(BrokenPipeError(errno.EPIPE, "the reader closed the pipe"))
        except _StdoutFailed as failed:
            code = _os_error(failed.err, stdout=True)
        except OSError as err:
            code = _os_error(err, stdout=True) if stream is sys.stdout else code
    os._exit(code)


class _PipeClosed(Exception):  # noqa: N818 - an event, not an error
    """The reader of stdout closed the pipe (``| head``)."""


class _StdoutFailed(Exception):  # noqa: N818 - carries the OSError of stdout
    """Writing stdout failed (a full disk behind ``> file``, ``/dev/full``)."""

    def __init__(self, err: OSError) -> None:
        super().__init__(str(err))
        self.err = err


class _PipeGuard:
    """stdout, with a closed pipe raised as :class:`_PipeClosed` instead of an OSError.

    click turns a broken pipe into exit 1 and rich into ``SystemExit(1)``; a reader that
    stopped reading (``pushlog library show LIB | head -1``) got what it wanted, so the
    command ends with 0 (:func:`entry`). Everything else is the stream's own.
    """

    def __init__(self, stream: Any) -> None:  # noqa: ANN401 - any text stream
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return int(self._stream.write(text))
        except BrokenPipeError as err:
            raise _PipeClosed from err
        except OSError as err:
            raise _StdoutFailed(err) from err

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError as err:
            raise _PipeClosed from err
        except OSError as err:
            raise _StdoutFailed(err) from err

    def __getattr__(self, name: str) -> Any:  # noqa: ANN401 - the stream's attributes
        return getattr(self._stream, name)


def _say(line: str) -> None:
    """Write one line to stderr, if stderr can still be written."""
    with contextlib.suppress(OSError, ValueError):
        click.echo(line, err=True)


def _os_error(err: OSError, *, stdout: bool = False) -> int:
    """Report an operating-system error that reached the top in one line; return the exit code.

    A reader that closed the pipe (``pushlog library show LIB | head -1``) has what it
    wanted: exit 0, quietly. Anything else (a full disk or a full stdout, a read-only file
    system, a permission) is one line naming the file and the cause, exit 2; ``-v`` adds the
    traceback.
    """
    import os  # noqa: PLC0415

    from pushlog.io.atomic import write_error  # noqa: PLC0415

    with contextlib.suppress(OSError, ValueError):
        # nothing more reaches a closed or full stdout, and the interpreter must not try again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    if err.errno == errno.EPIPE:
        return 0
    if _VERBOSITY[0] > 0:
        import traceback  # noqa: PLC0415

        with contextlib.suppress(OSError):
            traceback.print_exception(err)
    if stdout:
        cause = err.strerror or " ".join(str(err).split())
        _say(f"pushlog: error: standard output: {cause}; send it elsewhere (or use --out)")
    elif err.filename is not None:
        _say(f"pushlog: error: {write_error(err.filename, err)}")
    else:
        cause = err.strerror or " ".join(str(err).split())
        _say(f"pushlog: error: {cause}; check the disk and the paths given, then run it again")
    return EXIT_USAGE_OR_INPUT


if __name__ == "__main__":
    entry()
