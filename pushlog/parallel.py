"""The executor seam: the same tasks in this process, on a local process pool, or on Ray.

A stage that fans out (recording sessions, ingesting logs, evaluation plans, bench runs)
describes its work as :class:`Task` s, each with a stable identity ``key``, and a pure
module-level function ``fn(context, *args)``. The *context* (a world, a library) is shipped
once per worker, not once per task. Results come back keyed, are merged once, in task
order, by the caller, so they never depend on the order of completion.

- ``LocalExecutor(workers=1)`` runs the tasks in this process, one after another.
- ``LocalExecutor(workers=N)`` runs them on a pool of N spawned processes. A worker that
  dies takes the pool with it (``BrokenProcessPool``); the pool is rebuilt and the tasks
  without a result are submitted again, up to ``retries`` times.
- ``RayExecutor(address)`` runs them as Ray tasks (``max_retries`` re-runs a task whose
  worker died). Ray is an optional extra: ``pip install 'pushlog[ray]'``.

Seeds: :func:`task_seed` derives a task's seed from the run's seed and the task's key, so
results are the same whichever executor, worker or order runs them.

concurrent.futures and Ray give the pools; what is written here is only the seam between
them (a shared context per worker, retry of lost tasks, keyed results), which neither does.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import os
import pickle
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing import get_context
from typing import Any, Protocol

from pushlog.errors import ConfigError, PushlogError

EXECUTORS = ("local", "ray")


@dataclass(frozen=True, slots=True)
class Task:
    """One unit of work: its identity (unique in a run, stable across runs) and arguments."""

    key: str
    args: tuple[Any, ...] = ()


TaskFn = Callable[..., Any]
DoneFn = Callable[[str, Any], None]
TickFn = Callable[[], None]


def task_seed(run_seed: int, key: str) -> int:
    """Return a task's seed (0 ≤ seed < 2³¹), a function of the run's seed and the key only."""
    digest = hashlib.sha256(f"{int(run_seed)}/{key}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFF_FFFF


def default_workers() -> int:
    """Return the number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class Pool(Protocol):
    """An executor bound to one context: run batches of tasks against it."""

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Task],
        on_done: DoneFn | None = None,
        tick: TickFn | None = None,
    ) -> dict[str, Any]:
        """Run ``fn(context, *task.args)`` for every task; return the results by key."""
        ...


class Executor(Protocol):
    """Where tasks run."""

    name: str
    workers: int

    def bind(self, context: object) -> contextlib.AbstractContextManager[Pool]:
        """Ship ``context`` to the workers; yield a pool to run tasks with it."""
        ...


def _check_keys(tasks: Sequence[Task]) -> None:
    keys = [t.key for t in tasks]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ValueError(f"task key {dup!r} is not unique")


# ----------------------------------------------------------------------------------------
# In this process


class _InlinePool:
    def __init__(self, context: object) -> None:
        self.context = context

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Task],
        on_done: DoneFn | None = None,
        tick: TickFn | None = None,
    ) -> dict[str, Any]:
        _check_keys(tasks)
        out: dict[str, Any] = {}
        for t in tasks:
            out[t.key] = fn(self.context, *t.args)
            if on_done is not None:
                on_done(t.key, out[t.key])
            if tick is not None:
                tick()
        return out


# ----------------------------------------------------------------------------------------
# A local process pool

_WORKER_CONTEXT: list[object] = []


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _die_with(parent: int) -> None:
    """End this worker when the process that started it dies (a ``kill -9`` of the driver).

    Without it the pool's workers of a killed ``pushlog ingest`` kept running, holding
    hundreds of MB. Hand-written with ctypes: the standard library has no prctl and no
    maintained library in our dependencies wraps it. Linux only; elsewhere a no-op.
    """
    if not sys.platform.startswith("linux"):
        return
    import ctypes  # noqa: PLC0415 - Linux workers only

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def _install_context(blob: bytes, parent: int) -> None:
    _die_with(parent)
    _WORKER_CONTEXT[:] = [pickle.loads(blob)]  # noqa: S301 - our own bytes, from the parent


def _call_in_worker(fn: TaskFn, args: tuple[Any, ...]) -> Any:  # noqa: ANN401 - any result
    return fn(_WORKER_CONTEXT[0], *args)


def start_method() -> str:
    """Return how pool workers start: ``PUSHLOG_MP``, else fork on Linux, else spawn.

    A forked worker inherits the imported modules and numba's loaded kernels, so it starts
    in milliseconds; a spawned one imports pushlog again (about 1 s here), which costs 20 %
    of a 200-plan evaluation on 2 cores. pushlog's parent process holds no pybullet or OMPL
    state while a pool runs; Ray's threads do, so a process connected to Ray spawns.
    """
    if method := os.environ.get("PUSHLOG_MP"):
        return method
    ray = sys.modules.get("ray")
    if sys.platform != "linux" or (ray is not None and ray.is_initialized()):
        return "spawn"
    return "fork"


class _ProcessPool:
    def __init__(self, workers: int, context: object, retries: int) -> None:
        self.workers = workers
        self.retries = retries
        self.blob = pickle.dumps(context, protocol=pickle.HIGHEST_PROTOCOL)
        self.pool: ProcessPoolExecutor | None = None

    def _pool(self) -> ProcessPoolExecutor:
        if self.pool is None:
            self.pool = ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=get_context(start_method()),
                initializer=_install_context,
                initargs=(self.blob, os.getpid()),
            )
        return self.pool

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Task],
        on_done: DoneFn | None = None,
        tick: TickFn | None = None,
    ) -> dict[str, Any]:
        _check_keys(tasks)
        out: dict[str, Any] = {}
        for attempt in range(self.retries + 1):
            todo = [t for t in tasks if t.key not in out]
            if not todo:
                break
            pool = self._pool()
            futures: dict[Future[Any], str] = {
                pool.submit(_call_in_worker, fn, t.args): t.key for t in todo
            }
            broken = False
            pending = set(futures)
            while pending:
                done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for f in done:
                    try:
                        result = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    out[futures[f]] = result
                    if on_done is not None:
                        on_done(futures[f], result)
                if tick is not None:
                    tick()
            if broken:
                # A worker died (killed, out of memory): every task without a result runs
                # again on a fresh pool; results already in hand are kept, never re-run.
                self.pool.shutdown(wait=False, cancel_futures=True) if self.pool else None
                self.pool = None
                if attempt == self.retries:
                    lost = sorted(t.key for t in tasks if t.key not in out)
                    raise PushlogError(
                        f"workers died {self.retries + 1} times; tasks without a result: "
                        f"{lost[:5]}{' …' if len(lost) > 5 else ''}; check memory "
                        "(dmesg) or run with --workers 1"
                    )
        return out


@dataclass
class LocalExecutor:
    """This machine: in this process (``workers=1``) or a pool of spawned processes."""

    workers: int = 0
    retries: int = 2
    name: str = "local"

    def __post_init__(self) -> None:
        """Resolve ``workers=0`` to all cores."""
        if self.workers <= 0:
            self.workers = default_workers()

    @contextlib.contextmanager
    def bind(self, context: object) -> Iterator[Pool]:
        """Yield a pool with ``context`` installed in every worker."""
        if self.workers == 1:
            yield _InlinePool(context)
            return
        pool = _ProcessPool(self.workers, context, self.retries)
        try:
            yield pool
        finally:
            pool.close()


# ----------------------------------------------------------------------------------------
# Ray

_RAY_CONTEXTS: dict[str, object] = {}


def _ray_call(fn: TaskFn, context_ref: list[Any], args: tuple[Any, ...]) -> Any:  # noqa: ANN401
    """Run one task in a Ray worker; the context is fetched once per worker and cached."""
    ray = importlib.import_module("ray")
    key = context_ref[0].hex()
    if key not in _RAY_CONTEXTS:
        _RAY_CONTEXTS.clear()
        _RAY_CONTEXTS[key] = ray.get(context_ref[0])
    return fn(_RAY_CONTEXTS[key], *args)


def import_ray() -> Any:  # noqa: ANN401 - the ray module, untyped here
    """Import Ray, or say how to install it."""
    try:
        return importlib.import_module("ray")
    except ImportError as err:
        raise ConfigError(
            "--executor ray", "Ray is not installed", "pip install 'pushlog[ray]'"
        ) from err


class _RayPool:
    def __init__(self, ray: Any, context: object, retries: int) -> None:  # noqa: ANN401
        self.ray = ray
        self.context_ref = [ray.put(context)]
        self.remote = ray.remote(num_cpus=1, max_retries=retries)(_ray_call)

    def map(
        self,
        fn: TaskFn,
        tasks: Sequence[Task],
        on_done: DoneFn | None = None,
        tick: TickFn | None = None,
    ) -> dict[str, Any]:
        _check_keys(tasks)
        ray = self.ray
        refs = {self.remote.remote(fn, self.context_ref, t.args): t.key for t in tasks}
        out: dict[str, Any] = {}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
            for ref in done:
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    cause = getattr(err, "cause", None)
                    if isinstance(cause, PushlogError):
                        raise cause from None
                    raise
                except ray.exceptions.WorkerCrashedError as err:
                    raise PushlogError(
                        f"task {refs[ref]!r}: its Ray workers died on every retry ({err}); "
                        "check the workers' memory and logs (ray logs)"
                    ) from None
                out[refs[ref]] = result
                if on_done is not None:
                    on_done(refs[ref], result)
            if tick is not None:
                tick()
        return out


def normal_priority_workers() -> None:
    """Have a local Ray instance started after this run its workers at normal priority.

    Ray starts workers niced (15): on a machine busy with anything else they get a few per
    cent of a core and a run that takes a minute idle takes an hour. pushlog's tasks are the
    job the user is waiting for, so a local instance runs them like the driver. An
    explicit ``RAY_worker_niceness`` in the environment is kept.
    """
    os.environ.setdefault("RAY_worker_niceness", "0")


@dataclass
class RayExecutor:
    """A Ray cluster at ``address`` (or ``RAY_ADDRESS``), else a local Ray instance."""

    address: str | None = None
    workers: int = 0
    retries: int = 3
    name: str = "ray"

    def __post_init__(self) -> None:
        """Resolve ``workers=0`` to all cores (only used to size a local instance)."""
        if self.workers <= 0:
            self.workers = default_workers()

    @contextlib.contextmanager
    def bind(self, context: object) -> Iterator[Pool]:
        """Connect to (or start) Ray, put ``context`` in its object store, yield a pool."""
        ray = import_ray()
        started = False
        if not ray.is_initialized():
            address = self.address or os.environ.get("RAY_ADDRESS") or None
            kwargs: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "configure_logging": False,
            }
            if address is None:
                kwargs["num_cpus"] = self.workers
                normal_priority_workers()
            try:
                ray.init(address=address, **kwargs)
            except ConnectionError as err:
                raise ConfigError(
                    "--address",
                    f"cannot reach a Ray cluster at {address!r} ({err})",
                    "start one with `ray start --head` or drop --address for a local instance",
                ) from None
            started = True
        try:
            yield _RayPool(ray, context, self.retries)
        finally:
            if started:
                ray.shutdown()


def make_executor(name: str, workers: int = 0, address: str | None = None) -> Executor:
    """Return the executor named on the command line.

    Raises:
        ConfigError: on an unknown name, a bad worker count, or Ray missing.
    """
    if workers < 0:
        raise ConfigError("--workers", f"must be >= 0, got {workers}", "pass --workers 2")
    if name == "local":
        if address:
            raise ConfigError(
                "--address", "only used with --executor ray", "add --executor ray or drop it"
            )
        return LocalExecutor(workers)
    if name == "ray":
        import_ray()
        return RayExecutor(address, workers)
    raise ConfigError("--executor", f"unknown executor {name!r}", f"use one of {EXECUTORS}")
