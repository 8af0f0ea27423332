"""``pushlog execute``: a plan replayed in pybullet with monitoring and replanning."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from pushlog.cli._options import (
    CHAIN_ZETA_OPTION,
    MIRROR_TWINS_OPTION,
    FiniteRange,
    defaults_from,
    live_options,
    seed_option,
    sensing_option,
)
from pushlog.cli._shared import (
    _console,
    _serving,
    _wrote,
    cli,
)
from pushlog.execution import EXECUTE_IMPROVE, EXECUTE_RISK_WEIGHT
from pushlog.execution.params import ExecuteParams
from pushlog.models import FLOORS
from pushlog.modes import Monitor, ReplanGoal, Sensing, choices
from pushlog.planning.params import PlanParams

if TYPE_CHECKING:  # rich and numpy are imported by the commands that use them: a fast start
    from pushlog.execution.policy import Execution
    from pushlog.io.live import LiveLog


# pushlog execute plans and replans in the anytime mode, with a push-risk cost
ANYTIME = PlanParams(improve=EXECUTE_IMPROVE, risk_weight=EXECUTE_RISK_WEIGHT)


@cli.command("execute")
@defaults_from(ExecuteParams(), ANYTIME, aliases={"max_sim_time": "max_sim_s"})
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
    type=click.IntRange(min=1, max=10_000),
)
@click.option(
    "--max-replans",
    type=click.IntRange(min=0, max=10_000),
)
@click.option(
    "--monitor",
    type=click.Choice(choices(Monitor)),
)
@click.option(
    "--replan-goal",
    type=click.Choice(choices(ReplanGoal)),
)
@click.option(
    "--max-sim-time",
    type=float,
)
@click.option(
    "--aim",
    type=FiniteRange(0.01, 1.0),
)
@click.option(
    "--floor",
    type=click.Choice(sorted(FLOORS)),
)
@sensing_option()
@click.option(
    "--improve",
    type=click.IntRange(min=0, max=10_000_000),
    help="Plans and replans: search this many lattice nodes for fewer pushes after the "
    "first solution (see pushlog plan --improve; 0: the paper's first solutions).",
)
@click.option(
    "--risk-weight",
    type=FiniteRange(0.0, 100.0),
    help="With --improve: the extra cost, in pushes, of a push that ends at an obstacle.",
)
@MIRROR_TWINS_OPTION
@CHAIN_ZETA_OPTION
@click.option(
    "--learn/--no-learn",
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
    aim: float,
    floor: str,
    sensing: str,
    improve: int,
    risk_weight: float,
    mirror_twins: bool,
    chain_zeta: float,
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

    if plan_file is None and (
        library_path is None or map_path is None or start is None or goal is None
    ):
        raise click.UsageError("give a PLAN file, or --library, --map, --start and --goal")
    params = ExecuteParams(
        max_pushes=max_pushes, max_replans=max_replans, monitor=Monitor(monitor), aim=aim,
        replan_goal=ReplanGoal(replan_goal), max_sim_s=max_sim_time, floor=floor,
        sensing=Sensing(sensing), learn=learn,
    )  # fmt: skip
    anytime = PlanParams(
        improve=improve, risk_weight=risk_weight, mirror_twins=mirror_twins, chain_zeta=chain_zeta
    )
    with _serving(live, "execution") as served:
        result = execute_plan(
            plan_file, params, library_path=library_path, map_path=map_path, start=start,
            goal=goal, seed=seed, out=out, force=force, plan_params=anytime, live=served,
        )  # fmt: skip
        if served is not None:
            placed = "placed" if result.success else "not placed"
            served.end(f"{placed}: {result.reason}; {result.pushes} pushes")
    _report(result, out, as_json)


def _report(result: Execution, out: Path | None, as_json: bool) -> None:
    """Print the outcome (as JSON with ``as_json``); exit 8 if the object was not placed."""
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2))
    else:
        _print_execution(result, out)
    if not result.success:
        sys.exit(8)


def _print_execution(result: Execution, out: Path | None) -> None:
    """Print an execution's outcome for a reader."""
    verdict = "[green]placed[/green]" if result.success else "[red]not placed[/red]"
    _console().print(
        f"{verdict}: {result.reason}; error {result.position_error_m:.3f} m / "
        f"{math.degrees(result.heading_error_rad):.1f}°; {result.pushes} pushes, "
        f"{result.replans} replans, {result.collisions} collisions; "
        f"{result.sim_time_s:.0f} s simulated in {result.wall_time_s:.1f} s"
    )
    if out is not None:
        _wrote(f"wrote {out}")
