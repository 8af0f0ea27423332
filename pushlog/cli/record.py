"""``pushlog record``: trials in pybullet, logged as a robot would log them."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from pushlog.cli._options import (
    defaults_from,
    executor_options,
    live_options,
    seed_option,
    sensing_option,
)
from pushlog.cli._shared import (
    _console,
    _progress,
    _serving,
    _wrote,
    cli,
)
from pushlog.io.logformat import LogFormat, format_for_path
from pushlog.models import FLOORS, OBJECTS
from pushlog.sim.params import RecordParams

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from pushlog.io.live import LiveLog
    from pushlog.parallel import Executor


@cli.command("record")
@defaults_from(RecordParams())
@click.option(
    "--object",
    "object_name",
    type=click.Choice(sorted(OBJECTS)),
)
@click.option(
    "--configs",
    type=int,
)
@click.option("--trials", type=int)
@seed_option()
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
    type=click.Choice(sorted(FLOORS)),
)
@click.option(
    "--duration-range",
    nargs=2,
    type=float,
)
@click.option("--speed", type=float)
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
)
@click.option(
    "--resume",
    is_flag=True,
    help="Continue an interrupted recording of --out after its last complete trial.",
)
@sensing_option()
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
    params = RecordParams(
        object_name=object_name, configs=configs, trials=trials, seed=seed, floor=floor,
        duration_range=(float(duration_range[0]), float(duration_range[1])), speed=speed,
        noise_xy=float(noise[0]), noise_yaw_deg=float(noise[1]), sensing=sensing, mirror=mirror,
    )  # fmt: skip
    summary, line = _record(
        params, sessions, out, fmt, storage, demos, resume, force, executor, live
    )
    if as_json:
        click.echo(json.dumps(summary, indent=2))
    else:
        _wrote(line)


def _record(
    params: RecordParams,
    sessions: int,
    out: Path,
    fmt: str | None,
    storage: str | None,
    demos: tuple[Path, ...],
    resume: bool,
    force: bool,
    executor: Executor,
    live: LiveLog | None,
) -> tuple[dict[str, Any], str]:
    """Record one log (served live on request) or ``sessions`` in parallel; return the summary."""
    log_format = LogFormat(fmt) if fmt else (LogFormat.MCAP if sessions != 1 else None)
    if storage is not None and (log_format or format_for_path(out)) is not LogFormat.ROS2:
        raise click.UsageError(
            f"--storage {storage} is a ROS 2 bag's storage: add --format ros2 (--out a directory)"
        )
    if sessions != 1:
        if live is not None:
            raise click.UsageError("--live shows one session: leave out --sessions or --live")
        return _record_sessions(
            params, sessions, out, fmt, demos, resume, force, executor, storage or "mcap"
        )
    with _serving(live, "recording") as served:
        summary, line = _record_one(
            params, out, fmt, demos, resume=resume, force=force, storage=storage or "mcap",
            live=served,
        )  # fmt: skip
        if served is not None:
            served.end(line)
    return summary, line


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
    from pushlog import api  # noqa: PLC0415

    with _progress(_console(stderr=True), "record", unit="trials") as bar:
        task = bar.add_task(params.object_name, total=None)
        summary: dict[str, Any] = api.record_log(
            params,
            out,
            LogFormat(fmt) if fmt else None,
            demos,
            resume=resume,
            force=force,
            storage=storage,
            live=live,
            progress=lambda done, total: bar.update(task, completed=done, total=total),
        )
    n, wall = summary["trials"], summary["wall_time_s"]
    line = (
        f"wrote {out} ({_kind(summary)}): {n} trials of {summary['configurations']} "
        f"configurations, {summary['messages']} messages, {wall:.1f} s "
        f"({60 * n / max(wall, 1e-9):.0f} trials/min)"
    )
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
    from pushlog import api  # noqa: PLC0415

    with _progress(_console(stderr=True), "record") as bar:
        task = bar.add_task(f"{params.object_name} × {sessions} sessions", total=None)
        summary: dict[str, Any] = api.record_log_sessions(
            params,
            sessions,
            out,
            executor,
            LogFormat(fmt) if fmt else None,
            demos,
            resume=resume,
            force=force,
            storage=storage,
            progress=lambda k, n: bar.update(task, completed=k, total=n),
        )
    line = (
        f"wrote {out}/: {len(summary['sessions'])} session logs ({_kind(summary)}), "
        f"{summary['trials']} trials, {executor.name} executor with {executor.workers} "
        f"workers; ingest them together: pushlog ingest {out} --out trials/"
    )
    return summary, line


def _kind(summary: dict[str, Any]) -> str:
    """Return how the summary line names a log's format (a ROS 2 bag with its storage)."""
    return f"ros2, {summary['storage']}" if "storage" in summary else str(summary["format"])
