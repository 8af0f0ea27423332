"""The ``pushlog`` command line.

Each command parses its arguments, loads its inputs, calls one stage, saves, and reports.
A :class:`~pushlog.errors.PushlogError` becomes one line on stderr and exit code 2; any other
exception escaping is a bug in pushlog.
"""

from __future__ import annotations

import glob
import json
import sys
from collections.abc import Iterable
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import click
from rich.console import Console
from rich.table import Table

import pushlog
from pushlog.errors import LogFormatError, PushlogError
from pushlog.info import describe_log
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap, load_topic_map

EXIT_USAGE_OR_INPUT = 2


def expand_logs(patterns: Iterable[str]) -> list[Path]:
    """Expand files, ROS 2 bag directories and quoted globs into log paths.

    A directory that is not itself a ROS 2 bag is searched for ``*.mcap``, ``*.bag`` and bag
    directories, sorted by name.

    Raises:
        LogFormatError: if a pattern matches nothing.
    """
    out: list[Path] = []
    for pattern in patterns:
        p = Path(pattern)
        if p.exists():
            candidates = [p]
        else:
            candidates = [Path(x) for x in sorted(glob.glob(pattern, recursive=True))]  # noqa: PTH207 - user globs may be absolute
            if not candidates:
                raise LogFormatError(p, "no such file, directory or glob match", "check the path")
        for c in candidates:
            if c.is_dir() and not (c / "metadata.yaml").is_file():
                found = sorted(
                    [
                        *c.glob("*.mcap"),
                        *c.glob("*.bag"),
                        *(d.parent for d in c.glob("*/metadata.yaml")),
                    ]
                )
                if not found:
                    raise LogFormatError(
                        c, "directory holds no .mcap, .bag or ROS 2 bag", "pass the logs themselves"
                    )
                out.extend(found)
            else:
                out.append(c)
    return out


def _topic_map(pipeline: Path | None, object_name: str | None) -> TopicMap:
    tm = load_topic_map(pipeline) if pipeline is not None else TopicMap()
    return tm.with_object(object_name) if object_name else tm


def _stamp(t_ns: int) -> str:
    return datetime.fromtimestamp(t_ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


def _print_info(console: Console, d: dict[str, Any]) -> None:
    console.print(f"[bold]{d['path']}[/bold]")
    console.print(f"  format:    {d['format']}   size: {d['size_bytes'] / 1e6:.2f} MB")
    console.print(
        f"  span:      {_stamp(d['start_ns'])} → {_stamp(d['end_ns'])}  ({d['duration_s']:.3f} s)"
    )
    console.print(f"  messages:  {d['messages']}")
    if "salvage" in d:
        console.print(f"  [yellow]salvage:   {d['salvage']['summary']}[/yellow]")
    topics = Table("topic", "type", "count", "encoding", box=None, pad_edge=False)
    for t in d["topics"]:
        topics.add_row(t["topic"], t["type"], str(t["count"]), t["encoding"])
    console.print("  topics:")
    console.print(topics)
    if d["tf"]:
        tf = Table("parent", "child", "count", "", box=None, pad_edge=False)
        for e in d["tf"]:
            tf.add_row(e["parent"], e["child"], str(e["count"]), "static" if e["static"] else "")
        console.print("  tf frames:")
        console.print(tf)
    roles = Table("role", "source", "status", box=None, pad_edge=False)
    for r in d["roles"]:
        status = (
            f"[green]ok[/green] ({r['samples']} samples)"
            if r["resolved"]
            else f"[red]{r['detail']}[/red]"
        )
        roles.add_row(r["role"], r["source"], status)
    console.print(f"  roles ({d['topic_map']}):")
    console.print(roles)
    if d["trials"]:
        trials = Table("object", "config", "trial", "start (s)", "push", "at rest", box=None)
        t0 = d["start_ns"]
        for tr in d["trials"]:

            def rel(key: str, row: dict[str, Any] = tr) -> str:
                return f"{(row[key] - t0) / 1e9:.2f}" if key in row else "-"

            trials.add_row(
                tr["object"],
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
            console.print(f"    {name}: " + ", ".join(f"{k}={v}" for k, v in record.items()))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(pushlog.__version__, prog_name="pushlog")
def cli() -> None:
    r"""pushlog: turn logged robot pushing trials into achievable push plans.

    \b
    Examples:
      pushlog info datasets/samples/chair_pushes.mcap
      pushlog info --json datasets/samples/chair_pushes.bag
    """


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
    r"""Summarise pushing logs: topics, tf frames, roles of the topic map, trials.

    LOGS are .mcap files, ROS 1 .bag files, ROS 2 bag directories, directories of those,
    or quoted globs.

    \b
    Examples:
      pushlog info datasets/samples/chair_pushes.mcap
      pushlog info --pipeline pipelines/sim.yaml 'logs/*.bag'
      pushlog info --salvage --json damaged.mcap | jq .salvage
    """
    topic_map = _topic_map(pipeline, object_name)
    described = []
    for path in expand_logs(logs):
        with open_log(path, salvage=salvage) as reader:
            described.append(describe_log(reader, topic_map))
    if as_json:
        click.echo(
            json.dumps({"pushlog_version": pushlog.__version__, "logs": described}, indent=2)
        )
        return
    console = Console()
    for d in described:
        _print_info(console, d)


def main(argv: list[str] | None = None) -> None:
    """Run the CLI; turn pushlog's errors into one line on stderr and exit code 2."""
    try:
        cli.main(args=argv, prog_name="pushlog", standalone_mode=False)
    except PushlogError as err:
        click.echo(f"pushlog: error: {err}", err=True)
        sys.exit(EXIT_USAGE_OR_INPUT)
    except click.exceptions.Abort:
        click.echo("pushlog: aborted", err=True)
        sys.exit(130)
    except click.ClickException as err:
        err.show()
        sys.exit(err.exit_code)
    except click.exceptions.Exit as err:
        sys.exit(err.exit_code)


if __name__ == "__main__":
    main()
