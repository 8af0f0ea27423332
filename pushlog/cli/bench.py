"""``pushlog evaluate`` and ``pushlog bench``: many executions, summarised."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from pushlog.apps.params import EvaluateParams
from pushlog.cli._options import (
    LIBRARY_OPTION,
    MAP_OPTION,
    FiniteRange,
    defaults_from,
    executor_options,
    seed_option,
)
from pushlog.cli._shared import (
    _console,
    _progress,
    _wrote,
    cli,
)
from pushlog.modes import Planner, choices

if TYPE_CHECKING:  # rich and numpy: imported by the commands that use them
    from rich.table import Table

    from pushlog.apps.evaluate import Evaluation
    from pushlog.parallel import Executor


@cli.command("evaluate")
@defaults_from(EvaluateParams(), aliases={"time_limit": "time_limit_s"})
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
@click.option("--goals", type=click.IntRange(min=1, max=10_000))
@click.option("--attempts", type=click.IntRange(min=1, max=1000))
@click.option("--target-share", type=float)
@click.option("--time-limit", type=FiniteRange(min=0, min_open=True, max=86_400))
@seed_option()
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
    from pushlog.api import evaluate_to_dir  # noqa: PLC0415

    params = EvaluateParams(goals, attempts, target_share, seed, time_limit)
    console = _console(stderr=True)
    with _progress(console, "evaluate") as bar:
        task = bar.add_task("plans", total=None)
        ev = evaluate_to_dir(
            library_path, map_path, out, start, params, executor=executor, force=force,
            progress=lambda k, n: bar.update(task, completed=k, total=n),
        )  # fmt: skip
    if as_json:
        click.echo(json.dumps(ev.to_json(), indent=2))
        return
    console.print(_proficiency_table(ev))
    stop = "target share reached" if ev.stopped_at_batch is not None else "all batches used"
    _wrote(f"wrote {out}/proficiency.csv, proficiency.png, summary.json ({stop})")


def _proficiency_table(ev: Evaluation) -> Table:
    """Return the proficiency curve as a table: one row per batch of sequences."""
    from rich.table import Table  # noqa: PLC0415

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
    return table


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
    type=click.Choice(choices(Planner)),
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
@click.option(
    "--mirror-twins/--no-mirror-twins",
    default=None,
    help="Plan and execute with (or without) mirrored twins of the pushes that have none "
    "recorded (default: the suite's plan: {mirror_twins: …}, else with).",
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
    mirror_twins: bool | None,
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
    from pushlog import api  # noqa: PLC0415

    if rounds is not None and set(planners) - {"pushlog"}:
        raise click.UsageError("--rounds runs pushlog's planner only; drop --planner baseline")
    with _progress(_console(stderr=True), "bench") as bar:
        task = bar.add_task("runs", total=None)
        result = api.bench_to_dir(
            suite,
            out,
            tasks_per_scene=tasks_per_scene,
            planners=planners,
            rounds=rounds,
            mirror_twins=mirror_twins,
            executor=executor,
            force=force,
            progress=lambda what, k, n: bar.update(task, completed=k, total=n, description=what),
        )
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    click.echo((out / "summary.md").read_text())  # as is: markdown, not wrapped
    if rounds is not None:
        _wrote(f"wrote {out}/runs.csv, calibration.csv, summary.md, learning.png and libraries/")
    else:
        _wrote(
            f"wrote {out}/runs.csv, {out}/summary.md and {out}/bench.json (suite, package versions)"
        )
