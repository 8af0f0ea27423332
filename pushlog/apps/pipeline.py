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

import pushlog
from pushlog.errors import ConfigError
from pushlog.io.atomic import sibling_name
from pushlog.io.store import content_hash
from pushlog.limits import load_yaml
from pushlog.shipped import resolve


@dataclass(frozen=True, slots=True)
class Stage:
    """One stage of a pipeline; a stage without ``out`` (a report) runs every time."""

    name: str
    run: tuple[str, ...]
    out: Path | None
    deps: tuple[Path, ...] = ()
    force: bool = True  # pass --force when replacing the output
    ok_codes: tuple[int, ...] = (0,)


Vars = dict[str, str | list[str]]


def _bad(path: Path, problem: str) -> ConfigError:
    return ConfigError(path, problem, "see pipelines/demo.yaml")


def _vars(path: Path, doc: dict[str, Any], profile: str | None, overrides: Vars) -> Vars:
    """Return the pipeline's variables: ``vars``, then the profile's, then ``overrides``."""
    raw = doc.get("vars") or {}
    profiles = doc.get("profiles") or {}
    if not isinstance(raw, dict) or not isinstance(profiles, dict):
        raise _bad(path, "'vars' and 'profiles' must be mappings")
    if profile is not None:
        if profile not in profiles or not isinstance(profiles[profile], dict):
            raise ConfigError(
                path, f"no profile {profile!r}", f"use one of {sorted(profiles) or 'none'}"
            )
        raw = {**raw, **profiles[profile]}
    out: Vars = {}
    for k, v in {**raw, **overrides}.items():
        out[str(k)] = [str(x) for x in v] if isinstance(v, list) else str(v)
    return out


def _expand(path: Path, arg: str, variables: Vars, *, many: bool) -> list[str]:
    """Substitute ``{name}`` in one argument; a list variable alone in ``many`` spreads."""
    name = arg[1:-1] if arg.startswith("{") and arg.endswith("}") else None
    if many and name is not None and isinstance(variables.get(name), list):
        values = list(variables[name])
    else:
        try:
            values = [arg.format_map({k: v for k, v in variables.items() if isinstance(v, str)})]
        except (KeyError, ValueError, IndexError) as err:
            raise ConfigError(
                path,
                f"{arg!r} names an unknown variable ({err})",
                f"define it under vars: {sorted(variables)}",
            ) from err
    if not arg.startswith("-"):
        # a variable is a value: one that reads as an option (--out elsewhere) would add it
        for v in values:
            if v.startswith("--"):
                raise ConfigError(
                    path,
                    f"the variable in {arg!r} gives {v!r}, which reads as an option",
                    "variables are values (paths, numbers); put options in the stage's run",
                )
    return values


def load_pipeline(
    path: Path, *, profile: str | None = None, overrides: Vars | None = None
) -> list[Stage]:
    """Read a pipeline file; ``{name}`` in it is a variable (``vars``, ``profiles``, ``overrides``).

    ``{out}`` in a stage's ``run`` is the stage's own output.

    Raises:
        ConfigError: on a malformed pipeline or an unknown variable or profile.
    """
    doc = load_yaml(resolve(path), "the pipeline", "see pipelines/demo.yaml")
    if not isinstance(doc, dict) or not isinstance(doc.get("stages"), list):
        raise _bad(path, "a pipeline needs a list of 'stages'")
    variables = _vars(path, doc, profile, overrides or {})
    stages = []
    for k, raw in enumerate(doc["stages"]):
        if not isinstance(raw, dict) or not {"name", "run"} <= set(raw):
            raise _bad(path, f"stages[{k}] needs name and run (and out, unless it reports)")
        _check_stage(path, k, raw)
        out = _expand(path, str(raw["out"]), variables, many=False)[0] if "out" in raw else None
        local = {**variables, "out": out} if out is not None else variables
        stages.append(
            Stage(
                name=str(raw["name"]),
                run=tuple(a for r in raw["run"] for a in _expand(path, str(r), local, many=True)),
                out=Path(out) if out is not None else None,
                deps=tuple(
                    Path(_expand(path, str(d), variables, many=False)[0])
                    for d in raw.get("deps", [])
                ),
                force=bool(raw.get("force", True)),
                ok_codes=tuple(int(c) for c in raw.get("ok_codes", [0])),
            )
        )
    return stages


_STAGE_LISTS = {"run": (str, int, float), "deps": (str,), "ok_codes": (int,)}


def _check_stage(path: Path, k: int, raw: dict[str, Any]) -> None:
    """Fail unless a stage's entries have their types (lists of strings, codes as integers).

    Raises:
        ConfigError: naming the stage and the entry.
    """
    for key, types in _STAGE_LISTS.items():
        value = raw.get(key, [])
        if not isinstance(value, list) or not all(
            isinstance(v, types) and not isinstance(v, bool) for v in value
        ):
            kinds = " or ".join(t.__name__ for t in types)
            raise _bad(path, f"stages[{k}].{key} must be a list of {kinds}, got {value!r:.80}")
    if not isinstance(raw.get("force", True), bool):
        raise _bad(path, f"stages[{k}].force must be true or false")
    command = next((str(a) for a in raw["run"] if not str(a).startswith("-")), None)
    if command in {"run", "demo"}:  # the command, after any global option (-q, -v)
        raise ConfigError(
            path,
            f"stages[{k}] runs a pipeline (`pushlog {command}`), which could run itself",
            "list that pipeline's stages here instead",
        )


def stage_key(stage: Stage) -> str:
    """Return the hash that decides whether a stage is up to date."""
    h = hashlib.sha256()
    h.update(pushlog.__version__.encode())
    h.update(json.dumps(stage.run).encode())
    for dep in stage.deps:
        found = resolve(dep)  # a shipped file (pipelines/sim.yaml) from any directory
        if not found.exists():
            raise ConfigError(
                dep,
                f"stage {stage.name!r} depends on a missing file",
                "run the stage that makes it first",
            )
        h.update(str(dep).encode())
        h.update(content_hash(found).encode())
    return h.hexdigest()


def stamp_path(out: Path) -> Path:
    """Return where the key of the stage that makes ``out`` is kept."""
    return out.with_name(sibling_name(out, "pushlog-stage.json"))


Runner = Callable[[list[str]], int]
Report = Callable[[str], None]


def run_pipeline(stages: list[Stage], runner: Runner, report: Report) -> dict[str, Any]:
    """Run the stages in order, skipping the up-to-date ones; return what ran and skipped."""
    done: dict[str, list[str]] = {"ran": [], "skipped": []}
    for stage in stages:
        key = stage_key(stage)
        if stage.out is None:  # a report: always runs, leaves no stamp
            report(f"running {stage.name}: pushlog {' '.join(stage.run)}")
            _run_stage(stage, stage.run, runner, Path(stage.name))
            done["ran"].append(stage.name)
            continue
        stamp = stamp_path(stage.out)
        if stage.out.exists() and _stamped_key(stamp) == key:
            report(f"skipped {stage.name}: {stage.out} is up to date")
            done["skipped"].append(stage.name)
            continue
        args = list(stage.run)
        if stage.out.exists() and stage.force:
            args.append("--force")
        report(f"running {stage.name}: pushlog {' '.join(args)}")
        _run_stage(stage, tuple(args), runner, stage.out)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        stamp.write_text(
            json.dumps({"key": key, "stage": stage.name, "pushlog_version": pushlog.__version__})
            + "\n"
        )
        done["ran"].append(stage.name)
    return done


def _stamped_key(stamp: Path) -> str | None:
    """Return the key a stamp records; a missing or damaged stamp records none (re-run)."""
    try:
        doc = json.loads(stamp.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    key = doc.get("key") if isinstance(doc, dict) else None
    return key if isinstance(key, str) else None


def _run_stage(stage: Stage, args: tuple[str, ...], runner: Runner, where: Path) -> None:
    code = runner(list(args))
    if code not in stage.ok_codes:
        raise ConfigError(
            where, f"stage {stage.name!r} exited with {code}", "fix the stage and run again"
        )
