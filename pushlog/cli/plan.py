"""``pushlog plan``: the sequence-RRT from a start to a goal, written as a plan file."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import click

from pushlog.cli._options import (
    CHAIN_ZETA_OPTION,
    LIBRARY_OPTION,
    MAP_OPTION,
    MIRROR_TWINS_OPTION,
    FiniteRange,
    defaults_from,
    seed_option,
)
from pushlog.cli._shared import (
    _gap_notes,
    _info,
    _one_line,
    _wrote,
    cli,
)
from pushlog.planning.params import PlanParams

if TYPE_CHECKING:
    from pushlog.types.plan import Plan


@cli.command("plan")
@defaults_from(PlanParams(), aliases={"time_limit": "time_limit_s"})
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
)
@click.option(
    "--node-cap",
    type=click.IntRange(min=1, max=5_000_000),
)
@click.option(
    "--goal-bias",
    type=FiniteRange(0.0, 1.0),
)
@click.option(
    "--delta",
    type=FiniteRange(min=0, min_open=True, max=100),
)
@click.option(
    "--omega",
    type=FiniteRange(min=0, min_open=True, max=math.pi),
)
@click.option(
    "--zeta",
    type=FiniteRange(0.0, 10.0),
)
@click.option(
    "--clearance",
    type=FiniteRange(0.0, 1.0),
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
    type=click.IntRange(min=0, max=10_000_000),
)
@click.option(
    "--risk-weight",
    type=FiniteRange(0.0, 100.0),
)
@MIRROR_TWINS_OPTION
@CHAIN_ZETA_OPTION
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
    mirror_twins: bool,
    chain_zeta: float,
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
    from pushlog.api import plan_to_file  # noqa: PLC0415

    if risk_weight > 0 and improve == 0:
        _info("note: --risk-weight acts only in the --improve search; add --improve 3000")
    params = PlanParams(
        goal_bias, delta, omega, zeta, node_cap, time_limit, clearance=clearance,
        improve=improve, risk_weight=risk_weight, mirror_twins=mirror_twins, chain_zeta=chain_zeta,
    )  # fmt: skip
    result = plan_to_file(
        library_path, map_path, start, goal, params, seed, tries, robot_start, out,
        tree=tree, force=force, predict=predict,
    )  # fmt: skip
    if as_json:
        click.echo(json.dumps(result.to_json(), indent=2))
    else:
        _print_plan(result, out)
    _finish(result, library_path)


def _finish(result: Plan, library_path: Path) -> None:
    """Note the library's gaps after a planning outcome; exit with the status's code."""
    from pushlog.types.plan import EXIT_CODES, Status  # noqa: PLC0415

    if result.status not in (Status.INVALID_START, Status.INVALID_GOAL):
        _gap_notes(result.params.get("library_gaps", []), library_path)
    if result.status is not Status.EXACT:
        sys.exit(EXIT_CODES[result.status])


def _print_plan(result: Plan, out: Path | None) -> None:
    """Print a plan's outcome for a reader: its pushes, or why there are none."""
    import numpy as np  # noqa: PLC0415

    from pushlog.types.library import sequence_label  # noqa: PLC0415
    from pushlog.types.plan import Status  # noqa: PLC0415

    # click.echo, not rich: colours on a terminal only, and no 0.03 s import of rich
    say = click.echo
    if result.status is Status.EXACT:
        exact = click.style("EXACT", fg="green")
        say(
            f"{exact}: {len(result.steps)} pushes, {result.nodes} nodes, "
            f"{result.planning_time_s:.3f} s; the robot drives {result.approach_m:.1f} m "
            "between pushes"
        )
        if (record := result.params.get("improve")) is not None:
            say(
                f"  --improve: first plan {record['first_pushes']} pushes, "
                f"{record['expanded']} of {record['budget']} lattice nodes expanded"
            )
        if (pred := result.params.get("prediction")) is not None:
            say(
                f"  predicted over {pred['runs']} model executions: placed "
                f"{pred['placed']} ({100 * pred['p_place']:.0f} %), "
                f"{pred['mean_pushes']:.1f} pushes (90 %: ≤ {pred['p90_pushes']:.0f}), "
                f"{pred['mean_replans']:.1f} replans"
            )
        for st in result.steps:
            a, b = np.round(st.start, 2).tolist(), np.round(st.expected, 2).tolist()
            name = sequence_label(st.sequence_id)
            say(f"  {st.index:3d}  sequence {name:>3s}  from {a}  to {b}")
        if out is not None:
            _wrote(f"wrote {out}")
    elif result.status in (Status.INVALID_START, Status.INVALID_GOAL):
        # bad input, not a planning outcome: an error line like every other command's
        click.echo(f"pushlog: error: {result.status.value}: {_one_line(result.message)}", err=True)
    else:
        say(f"{click.style(result.status.value, fg='red')}: {_one_line(result.message)}")
