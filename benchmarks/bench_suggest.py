"""Suggested configurations against random ones with the same trial budget (Fig. 4 style).

    .venv/bin/python benchmarks/bench_suggest.py [--keep DIR] [--seeds 2] [--sizes 7 13]

A base chair library (7 configurations × 8 trials, pushes of 0.5–3 s, seed 0) grows by
K = 7 configurations proposed by ``pushlog library suggest`` (recorded with 8 trials each;
once without a map, once with the first scene as ``--map``),
or by random configurations of the recorder (``--sizes`` of them, each with ``--seeds``
different seeds, 8 trials each). Every grown library (base + new, ``library merge``) is
evaluated as in ``pushlog evaluate`` (one batch, ``--goals`` goals × ``--attempts``
attempts in each generated scene) and the base alone too. Printed: new trials, attempts
succeeded and goals reached (mean over scenes), mean pushes, and per scene the share of 400
free poses within 0.4 m of an obstacle from which no sequence is achievable (hemmed in).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
from pathlib import Path

import numpy as np

from pushlog.apps.evaluate import evaluate
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.params import EvaluateParams
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library, merge_libraries
from pushlog.planning.scenes import generated_world, spec_from
from pushlog.planning.world import World
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.sim.suggest import hemmed, near_obstacle_poses, suggest, suggestions_yaml
from pushlog.types.library import Library

TRIALS = 8
DURATIONS = (0.5, 3.0)


def _recorded(log: Path, configs: int, seed: int, commands: list[Path]) -> Library:
    if not log.exists():
        params = RecordParams(configs=configs, trials=TRIALS, seed=seed, duration_range=DURATIONS)
        record(params, log, LogFormat.MCAP, demonstrations=commands)
    return build_library(ingest([log], TopicMap(), IngestParams()), BuildParams())


def _score(lib: Library, scenes: list[World], goals: int, attempts: int) -> dict[str, float]:
    one = dataclasses.replace(
        lib, sequences=tuple(dataclasses.replace(q, batch=0) for q in lib.sequences)
    )
    rows = [
        evaluate(w, one, None, EvaluateParams(goals, attempts, 1.01, seed=1)).rows[-1]
        for w in scenes
    ]
    return {
        "ok": float(np.mean([r.success_rate for r in rows])),
        "reached": float(np.mean([r.share_reached for r in rows])),
        "pushes": float(np.nanmean([r.mean_pushes for r in rows])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_keep = Path(tempfile.gettempdir()) / "pushlog-bench-suggest"
    ap.add_argument("--keep", type=Path, default=default_keep)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--sizes", type=int, nargs="+", default=[7, 13])
    ap.add_argument("--goals", type=int, default=20)
    ap.add_argument("--attempts", type=int, default=3)
    ap.add_argument("--scenes", nargs="+", default=["office:5", "doorways:5", "ward:5"])
    args = ap.parse_args()
    args.keep.mkdir(parents=True, exist_ok=True)
    scenes = []
    for s in args.scenes:
        family, seed = s.split(":")
        scenes.append(generated_world(spec_from({"generate": family, "seed": int(seed)}, s)))
    base = _recorded(args.keep / "base.mcap", 7, 0, [])
    plan = args.keep / "suggested.yaml"
    plan.write_text(suggestions_yaml(base, suggest(base, 7, seed=0), "bench_suggest.py"))
    grown = {"suggested 7": [_recorded(args.keep / "suggested.mcap", 0, 1, [plan])]}
    tag = args.scenes[0].replace(":", "")
    with_map = args.keep / f"suggested-map-{tag}.yaml"
    proposals = suggest(base, 7, seed=0, world=scenes[0])
    with_map.write_text(suggestions_yaml(base, proposals, "bench_suggest.py --map"))
    mapped = args.keep / f"suggested-map-{tag}.mcap"
    grown[f"suggested 7, map {args.scenes[0]}"] = [_recorded(mapped, 0, 1, [with_map])]
    for n in args.sizes:
        grown[f"random {n}"] = [
            _recorded(args.keep / f"random{n}-{s}.mcap", n, 100 + s, []) for s in range(args.seeds)
        ]
    print(
        f"base: {len(base.sequences)} sequences ({len(base.kept)} reliable), {TRIALS} trials "
        f"each; scenes {', '.join(args.scenes)}; {args.goals} goals × {args.attempts} attempts"
    )
    near = [near_obstacle_poses(w, base, 400, 0) for w in scenes]
    print(
        f"{'library':<26} {'new trials':>10} {'attempts ok':>12} {'reached':>8} {'pushes':>7}  "
        "hemmed in (per scene: share of poses next to obstacles)"
    )

    def hemmed_in(lib: Library) -> str:
        shares = [float(hemmed(w, lib, p).mean()) for w, p in zip(scenes, near, strict=True)]
        return " ".join(f"{100 * x:3.0f}%" for x in shares)

    b = _score(base, scenes, args.goals, args.attempts)
    print(
        f"{'base':<26} {0:>10} {100 * b['ok']:11.0f}% {100 * b['reached']:7.0f}% "
        f"{b['pushes']:7.1f}  {hemmed_in(base)}"
    )
    for name, libs in grown.items():
        merged = [merge_libraries([base, new], BuildParams()) for new in libs]
        scores = [_score(m, scenes, args.goals, args.attempts) for m in merged]
        new_trials = sum(q.stats.n for q in libs[0].sequences)
        ok = [s["ok"] for s in scores]
        spread = f"±{100 * statistics.stdev(ok):.0f}" if len(ok) > 1 else ""
        print(
            f"{name:<26} {new_trials:>10} {100 * statistics.mean(ok):8.0f}{spread:>3}% "
            f"{100 * statistics.mean(s['reached'] for s in scores):7.0f}% "
            f"{statistics.mean(s['pushes'] for s in scores):7.1f}  "
            + " | ".join(hemmed_in(m) for m in merged)
        )


if __name__ == "__main__":
    main()
