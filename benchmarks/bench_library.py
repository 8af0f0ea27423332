"""Ingest and build-library benchmark on about 1000 recorded trials.

    .venv/bin/python benchmarks/bench_library.py [--logs 4] [--trials 36] [--keep DIR]

Records ``--logs`` chair sessions of 7 configurations × ``--trials`` trials (2 at a time,
cached in --keep), then times (a) a bare ``mcap`` ``iter_messages`` loop over all of them,
(b) ``pushlog ingest`` (extract, resample, segment, relative frames, grouping, Parquet
write) and (c) ``pushlog build-library``, and prints trials per second and the ratio of
ingest to the bare read (target: ≤ 2×).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from mcap.reader import make_reader

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.io.store.library import save_library
from pushlog.io.store.trials import counts, load_trials, save_trials
from pushlog.io.topicmap import TopicMap
from pushlog.io.writer import LogFormat
from pushlog.library.build import BuildParams, build_library
from pushlog.sim.params import RecordParams
from pushlog.sim.recorder import record


def _record(args: tuple[Path, int, int]) -> Path:
    out, seed, trials = args
    if not out.exists():
        record(RecordParams(configs=7, trials=trials, seed=seed), out, LogFormat.MCAP)
    return out


def bare_read(paths: list[Path]) -> tuple[int, float]:
    t0 = time.perf_counter()
    n = 0
    for p in paths:
        with p.open("rb") as f:
            for _ in make_reader(f).iter_messages(log_time_order=True):
                n += 1
    return n, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--logs", type=int, default=4)
    ap.add_argument("--trials", type=int, default=36)
    ap.add_argument("--keep", type=Path, default=None)
    args = ap.parse_args()
    tmp = args.keep or Path(tempfile.mkdtemp(prefix="pushlog-bench-lib-"))
    tmp.mkdir(parents=True, exist_ok=True)
    jobs = [(tmp / f"chair_{k}.mcap", k, args.trials) for k in range(args.logs)]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=2) as pool:
        paths = list(pool.map(_record, jobs))
    print(f"recorded/cached {len(paths)} logs in {time.perf_counter() - t0:.1f} s")
    size = sum(p.stat().st_size for p in paths) / 1e6
    n_msgs, t_bare = bare_read(paths)
    out = tmp / "trials"
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    ds = ingest(paths, TopicMap(), IngestParams())
    save_trials(ds, out)
    t_ingest = time.perf_counter() - t0
    c = counts(ds)
    lib_out = tmp / "lib"
    shutil.rmtree(lib_out, ignore_errors=True)
    t0 = time.perf_counter()
    lib = build_library(load_trials(out), BuildParams())
    save_library(lib, lib_out)
    t_build = time.perf_counter() - t0
    trials = c["kept"] + c["dropped"]
    kept, dropped = c["kept"], c["dropped"]
    print(
        f"logs: {size:.1f} MB, {n_msgs} messages, {trials} trials ({kept} kept, {dropped} dropped)"
    )
    print(f"bare mcap read:   {t_bare:6.2f} s")
    print(f"pushlog ingest:   {t_ingest:6.2f} s  {trials / t_ingest:7.1f} trials/s")
    rate = kept / t_build
    seqs = f"({len(lib.sequences)} sequences, {len(lib.kept)} kept)"
    print(f"build-library:    {t_build:6.2f} s  {rate:7.1f} trials/s  {seqs}")
    print(f"ratio ingest / bare read: {t_ingest / t_bare:.2f}x  (target <= 2x)")
    if args.keep is None:
        shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
