"""``pushlog scene``: generate a room (a scene YAML) to plan and execute in."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from pushlog.cli._options import (
    FiniteRange,
    seed_option,
)
from pushlog.cli._shared import (
    _wrote,
    cli,
)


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
    from pushlog import api  # noqa: PLC0415
    from pushlog.planning.scenes import SceneSpec  # noqa: PLC0415

    spec = SceneSpec(family, seed, size, density, parked)
    summary: dict[str, Any] = api.scene_to_file(spec, out, png, force=force)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    w, h = summary["size_m"]
    _wrote(
        f"wrote {out}: {family}-{seed}, {w:g} m × {h:g} m, "
        f"{summary['obstacles']} obstacles, {summary['parked_objects']} parked objects, "
        f"{summary['free_percent']:.0f} % free" + (f"; drawn in {png}" if png else "")
    )
