"""``pushlog library``: merge, prune, suggest, show, export and plot a library."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import click

from pushlog.cli._shared import (
    _console,
    _s,
    _wrote,
    cli,
)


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
    from pushlog import api  # noqa: PLC0415

    lib = api.merge_library_dirs(libs, out, force=force)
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
    from pushlog import api  # noqa: PLC0415

    summary: dict[str, Any] = api.prune_library_dir(lib, max_sequences, out, force=force)
    if as_json:
        click.echo(json.dumps(summary, indent=2))
        return
    ids, cost, reliable = summary["kept"], summary["cost"], summary["reliable"]
    left = f"{100 * (1 - cost[-1] / summary['cost_none']):.0f} %"
    _wrote(
        f"wrote {out}: {len(ids)} of {reliable} reliable sequences "
        f"(ids {', '.join(map(str, ids))}); motion cost cut by {left} of what not moving "
        f"costs{' (all kept)' if len(ids) == reliable else ''}"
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
    from pushlog import api  # noqa: PLC0415

    proposals = api.suggest_to_file(lib, count, seed, map_path, out, force=force)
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

    from pushlog import api  # noqa: PLC0415

    library, rows = api.library_rows(lib)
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
    from pushlog import api  # noqa: PLC0415

    del as_json
    text = api.export_library(lib, out, force=force)
    if out is None:
        click.echo(text)
        return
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
    from pushlog import api  # noqa: PLC0415

    api.plot_library(lib, out, kept_only=kept_only, force=force)
    _wrote(f"wrote {out}")
