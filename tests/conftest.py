"""Shared fixtures: a seeded rng and sample logs written fresh into tmp directories."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.samples import SyntheticPush, SyntheticTrack, write_session
from pushlog.io.topicmap import TopicMap
from pushlog.library.build import BuildParams, build_library
from pushlog.types.library import Library

SAMPLES = Path(__file__).resolve().parent.parent / "datasets" / "samples"


@pytest.fixture(scope="session", autouse=True)
def _own_table_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The decoded-table cache (pushlog.io.tablecache) of the tests, and of the commands they
    run, is theirs: never the user's ~/.cache."""
    before = os.environ.get("PUSHLOG_CACHE_DIR")
    os.environ["PUSHLOG_CACHE_DIR"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if before is None:
        os.environ.pop("PUSHLOG_CACHE_DIR", None)
    else:
        os.environ["PUSHLOG_CACHE_DIR"] = before


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture
def session_log(tmp_path: Path) -> Callable[..., tuple[Path, SyntheticTrack]]:
    """Write a scripted session in a chosen format and return (path, ground truth)."""

    def make(
        name: str = "session.mcap", fmt: str | None = None, **kwargs: object
    ) -> tuple[Path, SyntheticTrack]:
        path = tmp_path / name
        track = write_session(path, fmt, **kwargs)  # type: ignore[arg-type]
        return path, track

    return make


@pytest.fixture(scope="session")
def library(tmp_path_factory: pytest.TempPathFactory) -> Library:
    """A library of 10 scripted pushes (straight and turning), 3 trials each."""
    tmp = tmp_path_factory.mktemp("lib")
    configs = [
        SyntheticPush(-1, (-0.9, 0.0, 0.0), 0.4, d, w)
        for d in (1.0, 2.0)
        for w in (-0.6, -0.3, 0.0, 0.3, 0.6)
    ]
    pushes = [
        dataclasses.replace(p, deceleration=0.6 * (1 + 0.05 * k)) for k in range(3) for p in configs
    ]
    log = tmp / "lib.bag"
    write_session(log, pushes=pushes, events=False)
    return build_library(ingest([log], TopicMap(), IngestParams()), BuildParams())


def record_cmd(out: Path, *extra: str) -> list[str]:
    """Return the command line of a small chair recording (7 configurations × 2 trials)."""
    import sys

    return [
        sys.executable,
        "-m",
        "pushlog.cli",
        "record",
        "--configs",
        "7",
        "--trials",
        "2",
        *extra,
        "--out",
        str(out),
    ]


def tiny_suite(tasks_per_scene: int) -> dict[str, object]:
    """Return a bench suite small enough for a test: the chair in the small room, 4 pushes."""
    maps = Path(__file__).resolve().parent.parent / "datasets" / "maps"
    return {
        "objects": {"chair": {"configs": 7, "trials": 3, "seed": 0}},
        "scenes": [str(maps / "small_room.yaml")],
        "tasks_per_scene": tasks_per_scene,
        "distance": [1.5, 3.0],
        "max_pushes": 4,
        "max_replans": 1,
    }


@pytest.fixture(scope="session")
def chair_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A recording in pybullet: the chair, 7 configurations × 3 trials (read it only)."""
    from pushlog.io.writer import LogFormat
    from pushlog.sim.params import RecordParams
    from pushlog.sim.recorder import record

    log = tmp_path_factory.mktemp("rec") / "chair.mcap"
    record(RecordParams(configs=7, trials=3, seed=0), log, LogFormat.MCAP)
    return log


@pytest.fixture(scope="session")
def chair(chair_log: Path) -> Library:
    """The library of :func:`chair_log`."""
    lib = build_library(ingest([chair_log], TopicMap(), IngestParams()), BuildParams())
    assert len(lib.kept) >= 5
    return lib


def reachable_goal(lib: Library, start: np.ndarray) -> np.ndarray:
    """The outcome of the library's tightest sequence from the start: one push away."""
    from pushlog.geometry import se2

    best = min(lib.kept, key=lambda q: float(np.hypot(*q.stats.std[:2])) + float(q.stats.std[2]))
    return se2.compose(start, best.stats.mean)


@contextlib.contextmanager
def cpu_hog() -> Iterator[None]:
    """Keep every core busy while the block runs (busy processes, each ending in 10 min).

    Results that must not depend on the machine's load are computed with this running and
    compared with results computed on an idle machine.
    """
    code = "import time\nt = time.time() + 600\nwhile time.time() < t:\n    pass\n"
    n = max(2, os.cpu_count() or 2)
    hogs = [subprocess.Popen([sys.executable, "-c", code]) for _ in range(n)]
    try:
        yield
    finally:
        for h in hogs:
            h.kill()
        for h in hogs:
            h.wait(timeout=30)
