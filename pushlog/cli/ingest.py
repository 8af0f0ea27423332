"""``pushlog ingest`` and ``pushlog build-library``: from logs to trials to a library."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from pushlog.cli._options import (
    FiniteRange,
    defaults_from,
    executor_options,
)
from pushlog.cli._shared import (
    _console,
    _gap_notes,
    _progress,
    _s,
    _wrote,
    cli,
)
from pushlog.stages.params import ReliabilityParams, ResampleParams

if TYPE_CHECKING:  # numpy: imported by the commands that use it
    from pushlog.library.build import BuildParams
    from pushlog.parallel import Executor
    from pushlog.types.library import Library
    from pushlog.types.trials import TrialsDataset


@cli.command("ingest")
@defaults_from(ResampleParams())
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
    type=FiniteRange(min=0.0, max=1000.0, min_open=True),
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
    from pushlog.apps.ingest import IngestParams  # noqa: PLC0415
    from pushlog.io.store.trials import counts  # noqa: PLC0415
    from pushlog.io.topicmap import topic_map_for  # noqa: PLC0415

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
    else:
        _report_trials(ds, c, out)


def _report_trials(ds: TrialsDataset, c: dict[str, Any], out: Path) -> None:
    """Print what an ingest kept and dropped, and what it found in each log."""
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
@defaults_from(ReliabilityParams())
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
)
@click.option(
    "--max-std-theta",
    type=FiniteRange(min=0, min_open=True, max=10),
)
@click.option(
    "--min-trials",
    type=click.IntRange(min=2, max=1_000_000),
)
@click.option(
    "--min-motion-xy",
    type=FiniteRange(min=0, max=100),
)
@click.option(
    "--min-motion-theta",
    type=FiniteRange(min=0, max=10),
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
    from pushlog.library.build import BuildParams, KeyframeParams  # noqa: PLC0415

    reliability = ReliabilityParams(
        max_std_xy, max_std_theta, min_trials, min_motion_xy, min_motion_theta
    )
    params = BuildParams(KeyframeParams(keyframe_every), reliability, batch_size=batch_size)
    lib, target = _build_or_update(trials, new_trials, out, update, params, force)
    _report_library(lib, target, as_json)


def _build_or_update(
    trials: Path,
    new_trials: Path | None,
    out: Path | None,
    update: bool,
    params: BuildParams,
    force: bool,
) -> tuple[Library, Path]:
    """Build a library from trials, or update one with new trials; return it and its path."""
    from pushlog.api import build_library_dir, update_library_dir  # noqa: PLC0415

    if update:
        if new_trials is None:
            raise click.UsageError(
                "--update needs LIB and NEW_TRIALS: "
                "pushlog build-library --update libs/chair new_trials/"
            )
        return update_library_dir(trials, new_trials, params, out, force=force), out or trials
    if out is None:
        raise click.UsageError("missing --out: pushlog build-library trials/ --out libs/chair")
    if new_trials is not None:
        raise click.UsageError("a second argument is only taken with --update")
    return build_library_dir(trials, out, params, force=force), out


def _report_library(lib: Library, target: Path, as_json: bool) -> None:
    """Print what a built library holds: sequences kept and dropped, trials, gaps."""
    from pushlog.library.build import trial_origins  # noqa: PLC0415
    from pushlog.library.gaps import library_gaps  # noqa: PLC0415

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
