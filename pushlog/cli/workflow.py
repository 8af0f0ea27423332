"""``pushlog review``, ``run``, ``demo`` and ``data``: whole runs and their files."""

from __future__ import annotations

import json
from pathlib import Path

import click

from pushlog.cli._shared import (
    _VERBOSITY,
    _console,
    _info,
    _s,
    _wrote,
    cli,
)
from pushlog.errors import PushlogError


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
    from pushlog import api  # noqa: PLC0415

    rv = api.review_file(file, html_out, force=force)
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
    from pushlog import api  # noqa: PLC0415

    done = api.run_pipeline_file(
        pipeline_file, _in_process, _info, profile=profile, overrides=_assignments(assignments)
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
