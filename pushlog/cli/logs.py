"""Commands on logs: ``info``, ``topicmap``, ``export``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

import pushlog
from pushlog.cli._shared import (
    _console,
    _s,
    _stamp,
    _wrote,
    cli,
)

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from rich.console import Console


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
    from pushlog import api  # noqa: PLC0415

    described = api.describe_logs(logs, pipeline, object_name, salvage=salvage)
    if as_json:
        click.echo(
            json.dumps({"pushlog_version": pushlog.__version__, "logs": described}, indent=2)
        )
        return
    console = _console()
    for d in described:
        _print_info(console, d)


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
    from pushlog import api  # noqa: PLC0415

    text, found = api.topic_map_text(log, object_name, out, force=force)
    if out is None:
        click.echo(text, nl=False)
        return
    _wrote(f"wrote {out}: {found}")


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
