"""``pushlog run PIPELINE.yaml``: run pushlog stages like make, redoing only what changed.

A pipeline file lists stages in order; each names the pushlog command line to run, the
files it depends on and the output it makes::

    stages:
      - name: ingest
        deps: [pushlog-demo/chair.mcap, pipelines/sim.yaml]
        run: [ingest, pushlog-demo/chair.mcap, --pipeline, pipelines/sim.yaml, --out, "{out}"]
        out: pushlog-demo/trials

A stage is skipped when its output exists and its recorded key — the sha256 of the pushlog
version, the command line and the content of every dependency — is unchanged; the key is
kept next to the output in ``.<name>.pushlog-stage.json``. Otherwise the stage runs (with
``--force`` when it replaces an output) and the key is written after it succeeded.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

import pushlog
from pushlog.errors import ConfigError
from pushlog.ingest import content_hash


@dataclass(frozen=True, slots=True)
class Stage:
    """One stage of a pipeline."""

    name: str
    run: tuple[str, ...]
    out: Path
    deps: tuple[Path, ...] = ()
    force: bool = True  # pass --force when replacing the output
    ok_codes: tuple[int, ...] = (0,)


def load_pipeline(path: Path) -> list[Stage]:
    """Read a pipeline file.

    Raises:
        ConfigError: on a malformed pipeline.
    """
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ConfigError(
            path, f"cannot read the pipeline ({err})", "see pipelines/demo.yaml"
        ) from err
    if not isinstance(doc, dict) or not isinstance(doc.get("stages"), list):
        raise ConfigError(path, "a pipeline needs a list of 'stages'", "see pipelines/demo.yaml")
    stages = []
    for k, raw in enumerate(doc["stages"]):
        if not isinstance(raw, dict) or not {"name", "run", "out"} <= set(raw):
            raise ConfigError(
                path, f"stages[{k}] needs name, run and out", "see pipelines/demo.yaml"
            )
        out = str(raw["out"])
        stages.append(
            Stage(
                name=str(raw["name"]),
                run=tuple(str(a).replace("{out}", out) for a in raw["run"]),
                out=Path(out),
                deps=tuple(Path(str(d)) for d in raw.get("deps", [])),
                force=bool(raw.get("force", True)),
                ok_codes=tuple(int(c) for c in raw.get("ok_codes", [0])),
            )
        )
    return stages


def stage_key(stage: Stage) -> str:
    """Return the hash that decides whether a stage is up to date."""
    h = hashlib.sha256()
    h.update(pushlog.__version__.encode())
    h.update(json.dumps(stage.run).encode())
    for dep in stage.deps:
        if not dep.exists():
            raise ConfigError(
                dep,
                f"stage {stage.name!r} depends on a missing file",
                "run the stage that makes it first",
            )
        h.update(str(dep).encode())
        h.update(content_hash(dep).encode())
    return h.hexdigest()


def stamp_path(stage: Stage) -> Path:
    """Return where a stage's key is kept."""
    return stage.out.with_name(f".{stage.out.name}.pushlog-stage.json")


Runner = Callable[[list[str]], int]
Report = Callable[[str], None]


def run_pipeline(stages: list[Stage], runner: Runner, report: Report) -> dict[str, Any]:
    """Run the stages in order, skipping the up-to-date ones; return what ran and skipped."""
    done: dict[str, list[str]] = {"ran": [], "skipped": []}
    for stage in stages:
        key = stage_key(stage)
        stamp = stamp_path(stage)
        if (
            stage.out.exists()
            and stamp.is_file()
            and json.loads(stamp.read_text()).get("key") == key
        ):
            report(f"skipped {stage.name}: {stage.out} is up to date")
            done["skipped"].append(stage.name)
            continue
        args = list(stage.run)
        if stage.out.exists() and stage.force:
            args.append("--force")
        report(f"running {stage.name}: pushlog {' '.join(args)}")
        code = runner(args)
        if code not in stage.ok_codes:
            raise ConfigError(
                stage.out, f"stage {stage.name!r} exited with {code}", "fix the stage and run again"
            )
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(
            json.dumps({"key": key, "stage": stage.name, "pushlog_version": pushlog.__version__})
            + "\n"
        )
        done["ran"].append(stage.name)
    return done
