"""The executor seam: the same results in-process, on a process pool and on Ray."""

from __future__ import annotations

import dataclasses
import hashlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import psutil
import pytest

from pushlog.apps.evaluate import evaluate
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.params import EvaluateParams
from pushlog.errors import ConfigError
from pushlog.io.maps import load_world
from pushlog.io.store.trials import save_trials
from pushlog.io.topicmap import TopicMap
from pushlog.library.build import BuildParams, build_library, merge_libraries
from pushlog.parallel import LocalExecutor, RayExecutor, Task, make_executor, task_seed
from pushlog.types.library import Library
from tests.conftest import cpu_hog, record_cmd, tiny_suite

MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"


def _square(_ctx: object, x: int) -> int:
    return x * x


def _tree_hash(path: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in path.rglob("*") if p.is_file()):
        h.update(str(f.relative_to(path)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def ray_instance() -> Iterator[Any]:
    """A local Ray instance with two CPUs, shared by this module's tests."""
    ray = pytest.importorskip("ray")
    from pushlog.parallel import normal_priority_workers

    normal_priority_workers()  # as pushlog's own local instances: a busy machine cannot starve it
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def sessions(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two recorded sessions of the chair (7 configurations × 2 trials), one worker each."""
    out = tmp_path_factory.mktemp("rec") / "sessions"
    subprocess.run(
        record_cmd(out, "--sessions", "2", "--workers", "2"),
        check=True,
        capture_output=True,
    )
    return out


def test_task_seeds_depend_on_the_seed_and_the_key_only() -> None:
    assert task_seed(3, "goal1/attempt2") == task_seed(3, "goal1/attempt2")
    assert task_seed(3, "goal1/attempt2") != task_seed(4, "goal1/attempt2")
    assert task_seed(3, "goal1/attempt2") != task_seed(3, "goal2/attempt1")
    assert 0 <= task_seed(123, "x") < 2**31


def test_pool_returns_results_by_key_and_rejects_duplicate_keys() -> None:
    tasks = [Task(f"t{k}", (k,)) for k in range(7)]
    with LocalExecutor(2).bind(None) as pool:
        assert pool.map(_square, tasks) == {f"t{k}": k * k for k in range(7)}
        with pytest.raises(ValueError, match="not unique"):
            pool.map(_square, [Task("a", (1,)), Task("a", (2,))])
    with pytest.raises(ConfigError, match="--workers"):
        make_executor("local", -1)
    with pytest.raises(ConfigError, match="--address"):
        make_executor("local", 2, "auto")


def _rows(lib: Library, executor: LocalExecutor | RayExecutor) -> list[dict[str, Any]]:
    world = load_world(MAPS / "small_room.yaml")
    lib = dataclasses.replace(
        lib,
        sequences=tuple(dataclasses.replace(s, batch=k // 5) for k, s in enumerate(lib.sequences)),
    )
    ev = evaluate(
        world,
        lib,
        (1.2, 1.2, 0.0),
        # no clock at all: on a machine busy with other work an attempt can take minutes;
        # the node cap alone decides
        EvaluateParams(goals=4, attempts=3, target_share=1.01, node_cap=10_000, time_limit_s=None),
        executor=executor,
    )
    rows = [dataclasses.asdict(r) for r in ev.rows]
    for r in rows:
        del r["median_time_ms"]  # measured, not computed
    return rows


def test_evaluate_is_identical_in_process_on_a_pool_and_on_ray(
    library: Library, ray_instance: Any
) -> None:
    """The same rows wherever the attempts run, and with every core busy (no clock decides)."""
    inline = _rows(library, LocalExecutor(1))
    assert len(inline) == 2 and inline[0]["goals"] == 4
    with cpu_hog():
        assert _rows(library, LocalExecutor(1)) == inline
        assert _rows(library, LocalExecutor(2)) == inline
        assert ray_instance.is_initialized()
        assert _rows(library, RayExecutor(workers=2)) == inline


def test_ingest_is_identical_in_process_on_a_pool_and_on_ray(
    sessions: Path, tmp_path: Path, ray_instance: Any
) -> None:
    logs = sorted(sessions.iterdir())
    hashes = []
    for k, ex in enumerate((LocalExecutor(1), LocalExecutor(2), RayExecutor(workers=2))):
        ds = ingest(logs, TopicMap().with_object("chair"), IngestParams(), executor=ex)
        save_trials(ds, tmp_path / f"t{k}")
        hashes.append(_tree_hash(tmp_path / f"t{k}"))
    assert ray_instance.is_initialized()
    assert hashes[0] == hashes[1] == hashes[2]


def test_sessions_group_into_one_library_equal_to_merging_their_libraries(
    sessions: Path,
) -> None:
    logs = sorted(sessions.iterdir())
    assert [p.name for p in logs] == ["session-000.mcap", "session-001.mcap"]
    assert logs[0].read_bytes() != logs[1].read_bytes()  # own noise per session
    tm = TopicMap().with_object("chair")
    all_at_once = build_library(ingest(logs, tm, IngestParams()), BuildParams())
    per_session = [build_library(ingest([p], tm, IngestParams()), BuildParams()) for p in logs]
    merged = merge_libraries(per_session, BuildParams())
    assert len(all_at_once.sequences) == len(merged.sequences) == 7
    for a, b in zip(all_at_once.sequences, merged.sequences, strict=True):
        assert a.stats.n == b.stats.n == 4
        assert np.allclose(a.stats.mean, b.stats.mean, rtol=0, atol=1e-12)
        assert np.allclose(a.stats.m2, b.stats.m2, rtol=1e-9, atol=1e-12)
        assert a.kept == b.kept
        assert a.batch == b.batch
        assert {t.log for t in a.trials} == {t.log for t in b.trials} == {str(p) for p in logs}


def _workers_of(proc: psutil.Process) -> list[psutil.Process]:
    """The pool's workers: forked (the parent's command line) or spawned (spawn_main)."""
    return [
        c
        for c in proc.children(recursive=True)
        if "resource_tracker" not in " ".join(c.cmdline())
        and "forkserver" not in " ".join(c.cmdline())
    ]


def test_a_killed_worker_leaves_no_partial_or_duplicate_output(
    sessions: Path, tmp_path: Path
) -> None:
    out = tmp_path / "killed"
    cmd = record_cmd(out, "--sessions", "2", "--workers", "2")
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    parent = psutil.Process(proc.pid)
    deadline = time.monotonic() + 120
    killed = False
    while time.monotonic() < deadline and proc.poll() is None and not killed:
        partial = out.with_name(out.name + ".partial")
        if any(partial.glob("session-*.mcap.partial/trial_00003.json")):
            workers = _workers_of(parent)
            if workers:
                os.kill(workers[0].pid, signal.SIGKILL)
                killed = True
        time.sleep(0.05)
    _, err = proc.communicate(timeout=300)
    assert killed, "the recording finished before a worker could be killed"
    assert proc.returncode == 0, err.decode()
    assert sorted(p.name for p in out.iterdir()) == ["session-000.mcap", "session-001.mcap"]
    assert not list(tmp_path.glob("*.partial"))
    for name in ("session-000.mcap", "session-001.mcap"):  # as if nothing had happened
        assert (out / name).read_bytes() == (sessions / name).read_bytes()


def test_bench_rows_are_identical_in_process_and_on_a_pool() -> None:
    """Executions in one process (in sequence) equal those in separate workers."""
    from pushlog.apps.bench import run_suite

    suite = tiny_suite(2)
    rows = []
    for ex in (LocalExecutor(1), LocalExecutor(2)):
        runs = run_suite(suite, executor=ex)
        measured = {"planning_time_s": None, "wall_time_s": None}  # clocks, not results
        # repr: a NaN (no prediction) equals a NaN
        rows.append(
            [{k: repr(v) for k, v in {**dataclasses.asdict(r), **measured}.items()} for r in runs]
        )
    assert [(r["task"], r["planner"]) for r in rows[0]] == [
        ("0", "'pushlog'"),
        ("0", "'baseline'"),
        ("1", "'pushlog'"),
        ("1", "'baseline'"),
    ]
    assert rows[0] == rows[1]


def test_a_killed_ray_worker_is_retried_without_partial_or_duplicate_output(
    sessions: Path, tmp_path: Path, ray_instance: Any
) -> None:
    import threading

    from pushlog.io.writer import LogFormat
    from pushlog.sim.params import RecordParams
    from pushlog.sim.recorder import record_sessions
    from pushlog.sim.session import partial_dir

    out = tmp_path / "ray_killed"
    killed: list[int] = []

    def killer() -> None:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not killed:
            if any(partial_dir(out).glob("session-*.mcap.partial/trial_00003.json")):
                for p in psutil.process_iter(["pid", "cmdline"]):
                    if "ray::_ray_call" in " ".join(p.info["cmdline"] or []):
                        os.kill(p.info["pid"], signal.SIGKILL)
                        killed.append(p.info["pid"])
                        break
            time.sleep(0.05)

    watcher = threading.Thread(target=killer)
    watcher.start()
    done = record_sessions(
        RecordParams(configs=7, trials=2), 2, out, LogFormat.MCAP, RayExecutor(workers=2)
    )
    watcher.join()
    assert ray_instance.is_initialized()
    assert killed, "the recording finished before a Ray worker could be killed"
    assert [p.name for p, *_ in done] == ["session-000.mcap", "session-001.mcap"]
    assert sorted(p.name for p in out.iterdir()) == ["session-000.mcap", "session-001.mcap"]
    assert not partial_dir(out).exists()
    for name in ("session-000.mcap", "session-001.mcap"):
        assert (out / name).read_bytes() == (sessions / name).read_bytes()


def test_a_bad_log_gives_the_same_one_line_error_on_a_pool(tmp_path: Path) -> None:
    """A task's error is the task's error in the driver, not a 'dead worker'."""
    import pickle

    from pushlog.errors import LogFormatError, OutputExistsError, SchemaError

    for err in (
        LogFormatError("a.mcap", "truncated", "re-record"),
        SchemaError("b.bag", "no topic", "map it"),
        ConfigError("c.yaml", "bad key", "fix it"),
        OutputExistsError("d"),
    ):
        back = pickle.loads(pickle.dumps(err))  # noqa: S301 - our own bytes
        assert type(back) is type(err) and str(back) == str(err)
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 100)
    messages = []
    for ex in (LocalExecutor(1), LocalExecutor(2)):
        with pytest.raises(LogFormatError) as info:
            ingest([bad], TopicMap(), IngestParams(), executor=ex)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "broken.mcap" in messages[0]


_DRIVER = """
import os, sys, time
from pushlog.parallel import LocalExecutor, Task

def task(_ctx, k):
    os.write(1, f"{os.getpid()}\\n".encode())  # one write: the two workers' lines never mix
    time.sleep(600)

with LocalExecutor(workers=2).bind(None) as pool:
    pool.map(task, [Task(f"t{k}", (k,)) for k in range(2)])
"""


def _alive(pid: int) -> bool:
    """Return whether ``pid`` runs (a zombie nobody reaps counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    return "\nState:\tZ" not in state


@pytest.mark.skipif(sys.platform != "linux", reason="the parent-death signal is Linux's")
def test_workers_end_with_a_killed_driver() -> None:
    """kill -9 of a command's driver (an `ingest` of many logs) must not leave its pool's
    workers running: they held hundreds of MB for as long as their task took."""
    proc = subprocess.Popen([sys.executable, "-c", _DRIVER], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    workers = [int(proc.stdout.readline()) for _ in range(2)]  # both tasks are running
    assert all(_alive(w) for w in workers)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    for _ in range(600):  # the kernel signals them when the driver dies; allow them to go
        if not any(_alive(w) for w in workers):
            break
        time.sleep(0.05)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, "pool workers outlived their killed driver"
