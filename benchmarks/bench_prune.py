"""Pruned libraries against random subsets of the same size: proficiency and planning time.

    .venv/bin/python benchmarks/bench_prune.py [--library DIR] [--sizes 5 7 11] [--random 10]

The library (default: the chair, 23 configurations × 8 trials, pushes of 0.5–3 s, recorded
once into --keep) is cut to N sequences by ``pushlog library prune`` and by ``--random``
random draws of N of its reliable sequences. Each subset is evaluated as in ``pushlog
evaluate`` (paper Fig. 4), as one batch: ``--goals`` random collision-free goals ×
``--attempts`` attempts from one start, in each generated scene. Printed per size and
method: goals reached and attempts succeeded (mean over scenes), mean pushes of the
successful attempts, median planning time, and where the pruned subset ranks among the
random ones.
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
from pushlog.io.store.library import load_library, save_library
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library
from pushlog.library.select import prune
from pushlog.planning.scenes import generated_world, spec_from
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record
from pushlog.types.library import Library


def _library(keep: Path) -> Library:
    lib_dir = keep / "chair23"
    if not lib_dir.exists():
        log = keep / "chair23.mcap"
        record(
            RecordParams(configs=23, trials=8, seed=0, duration_range=(0.5, 3.0)),
            log,
            LogFormat.MCAP,
        )
        save_library(
            build_library(ingest([log], TopicMap(), IngestParams()), BuildParams()), lib_dir
        )
    return load_library(lib_dir)


def _subset(lib: Library, ids: list[int]) -> Library:
    """The library of these sequences, all in one batch (evaluated together)."""
    by_id = {q.sequence_id: q for q in lib.sequences}
    return dataclasses.replace(
        lib, sequences=tuple(dataclasses.replace(by_id[i], batch=0) for i in ids)
    )


def _score(
    lib: Library, scenes: list[tuple[str, object]], args: argparse.Namespace
) -> dict[str, float]:
    reached, ok, pushes, ms = [], [], [], []
    for _name, world in scenes:
        ev = evaluate(
            world,  # type: ignore[arg-type]
            lib,
            None,
            EvaluateParams(goals=args.goals, attempts=args.attempts, target_share=1.01, seed=1),
        )
        row = ev.rows[-1]
        reached.append(row.share_reached)
        ok.append(row.success_rate)
        pushes.append(row.mean_pushes)
        ms.append(row.median_time_ms)
    return {
        "reached": float(np.mean(reached)),
        "ok": float(np.mean(ok)),
        "pushes": float(np.nanmean(pushes)),
        "ms": float(np.median(ms)),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--library", type=Path, default=None)
    ap.add_argument(
        "--keep", type=Path, default=Path(tempfile.gettempdir()) / "pushlog-bench-prune"
    )
    ap.add_argument("--sizes", type=int, nargs="+", default=[5, 7, 11])
    ap.add_argument("--random", type=int, default=10)
    ap.add_argument("--goals", type=int, default=20)
    ap.add_argument("--attempts", type=int, default=3)
    ap.add_argument("--scenes", nargs="+", default=["office:5", "doorways:5", "ward:5"])
    args = ap.parse_args()
    args.keep.mkdir(parents=True, exist_ok=True)
    lib = load_library(args.library) if args.library else _library(args.keep)
    kept = [q.sequence_id for q in lib.kept]
    scenes = []
    for s in args.scenes:
        family, seed = s.split(":")
        spec = spec_from({"generate": family, "seed": int(seed)}, s)
        scenes.append((spec.name, generated_world(spec)))
    print(
        f"library: {len(lib.sequences)} sequences, {len(kept)} reliable; scenes "
        f"{', '.join(args.scenes)}; {args.goals} goals × {args.attempts} attempts each"
    )
    full = _score(_subset(lib, kept), scenes, args)
    print(
        f"{'N':>3} {'method':<14} {'reached':>8} {'attempts ok':>12} {'pushes':>7} "
        f"{'median ms':>10}"
    )
    print(
        f"{len(kept):>3} {'all':<14} {100 * full['reached']:7.0f}% {100 * full['ok']:11.0f}% "
        f"{full['pushes']:7.1f} {full['ms']:10.0f}"
    )
    rng = np.random.default_rng(0)
    for n in args.sizes:
        _, sel = prune(lib, n)
        ours = _score(_subset(lib, list(sel.ids)), scenes, args)
        rand = [
            _score(_subset(lib, sorted(rng.choice(kept, n, replace=False).tolist())), scenes, args)
            for _ in range(args.random)
        ]
        print(
            f"{n:>3} {'pruned':<14} {100 * ours['reached']:7.0f}% {100 * ours['ok']:11.0f}% "
            f"{ours['pushes']:7.1f} {ours['ms']:10.0f}"
        )
        r_ok = [r["ok"] for r in rand]
        print(
            f"{n:>3} {f'random ×{args.random}':<14} "
            f"{100 * statistics.mean(r['reached'] for r in rand):7.0f}% "
            f"{100 * statistics.mean(r_ok):8.0f}±{100 * statistics.stdev(r_ok):2.0f}% "
            f"{statistics.mean(r['pushes'] for r in rand):7.1f} "
            f"{statistics.median(r['ms'] for r in rand):10.0f}"
        )
        beaten = sum(ours["ok"] > r for r in r_ok) + 0.5 * sum(ours["ok"] == r for r in r_ok)
        print(
            f"    pruned {n}: attempts ok above {100 * beaten / len(r_ok):.0f} % of the random "
            "subsets"
        )


if __name__ == "__main__":
    main()
