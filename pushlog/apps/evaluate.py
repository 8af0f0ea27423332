"""``pushlog evaluate``: library proficiency as batches of sequences are added (paper Fig. 4).

Sequences join the library in batches of m (their recording order). After each batch the
planner runs ``attempts`` times (seeds 0…) to each of ``goals`` random collision-free goals
from one start, with the strict goal tolerances (no relaxation), and records the share of
goals reached (in at least one attempt), the share of attempts that succeeded, and the mean
and standard deviation of the path length (pushes) of the successful attempts. It stops
adding batches once the share of goals reached is at least ``target_share``. Robot
repositioning is not planned here: the evaluation is of the sequences.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.apps.params import EvaluateParams
from pushlog.errors import PushlogError
from pushlog.parallel import Executor, LocalExecutor, Task, task_seed
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.params import PlanParams
from pushlog.planning.planner import plan
from pushlog.planning.world import World
from pushlog.types.library import Library
from pushlog.types.plan import Status

FloatArray = npt.NDArray[np.float64]


@dataclass
class BatchRow:
    """The proficiency of the library after one batch."""

    batch: int
    sequences: int
    goals: int
    attempts: int
    share_reached: float
    success_rate: float
    mean_pushes: float
    std_pushes: float
    median_time_ms: float


@dataclass
class Evaluation:
    """All batches evaluated, and where it stopped."""

    rows: list[BatchRow] = field(default_factory=list)
    stopped_at_batch: int | None = None
    start: list[float] = field(default_factory=list)
    goals: list[list[float]] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Return the summary of ``pushlog evaluate --json``."""
        return {
            "pushlog_version": pushlog.__version__,
            "params": self.params,
            "start": self.start,
            "goals": self.goals,
            "stopped_at_batch": self.stopped_at_batch,
            "rows": [asdict(r) for r in self.rows],
        }


def random_free_poses(
    world: World, lib: Library, n: int, rng: np.random.Generator, margin: float = 0.5
) -> FloatArray:
    """Draw ``n`` poses at which the object is collision-free (uniform in the map)."""
    fp = Footprint.of(lib.object_footprint)
    checker = Checker(world.grid)
    x0, y0, x1, y1 = world.bounds
    out: list[FloatArray] = []
    for _ in range(10_000):
        if len(out) == n:
            break
        p = np.array(
            [
                rng.uniform(x0 + margin, x1 - margin),
                rng.uniform(y0 + margin, y1 - margin),
                rng.uniform(-math.pi, math.pi),
            ]
        )
        if bool(checker.free(fp, p)):
            out.append(p)
    if len(out) < n:
        raise PushlogError(
            f"{world.source}: found only {len(out)} collision-free poses for the object in "
            "10000 draws; use a map with more free space"
        )
    return np.array(out)


ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True, slots=True)
class _Context:
    """What every planning task of an evaluation shares (shipped once per worker)."""

    world: World
    lib: Library
    start: FloatArray
    goals: FloatArray
    plan_params: PlanParams


def _plan_task(ctx: _Context, batches: int, goal: int, seed: int) -> tuple[bool, int, float]:
    """Plan once to goal ``goal`` with the first ``batches`` batches; (ok, pushes, ms)."""
    r = plan(
        ctx.world,
        ctx.lib,
        ctx.start,
        ctx.goals[goal],
        ctx.plan_params,
        seed=seed,
        batches=batches,
        reposition=False,
    )
    return (r.status is Status.EXACT, len(r.steps), r.planning_time_s * 1e3)


def evaluate(
    world: World,
    lib: Library,
    start: npt.ArrayLike | None,
    params: EvaluateParams,
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> Evaluation:
    """Run the proficiency evaluation (see the module docstring).

    One task per (batch, goal, attempt), run by ``executor`` (default: this process); a
    batch's tasks all run before the stop rule looks at it. Attempt seeds derive from
    ``params.seed`` and the (goal, attempt) identity, so every executor gives the same rows
    (except the measured planning times).
    """
    rng = np.random.default_rng(params.seed)
    s = (
        np.asarray(start, dtype=np.float64)
        if start is not None
        else random_free_poses(world, lib, 1, rng)[0]
    )
    goals = random_free_poses(world, lib, params.goals, rng)
    batches = sorted({q.batch for q in lib.kept})
    if not batches:
        raise PushlogError(
            "the library has no reliable sequence to evaluate; rebuild it with more trials"
        )
    result = Evaluation(start=s.tolist(), goals=goals.tolist(), params=asdict(params))
    plan_params = PlanParams(node_cap=params.node_cap, time_limit_s=params.time_limit_s)
    ctx = _Context(world, lib, s, goals, plan_params)
    total = len(batches) * params.goals * params.attempts
    done = [0]

    def one_done(_key: str, _result: object) -> None:
        done[0] += 1
        if progress is not None:
            progress(done[0], total)

    with (executor or LocalExecutor(1)).bind(ctx) as pool:
        for b in batches:
            tasks = [
                Task(
                    f"batch{b}/goal{g}/attempt{a}",
                    (b + 1, g, task_seed(params.seed, f"goal{g}/attempt{a}")),
                )
                for g in range(params.goals)
                for a in range(params.attempts)
            ]
            res = pool.map(_plan_task, tasks, on_done=one_done)
            row = _row(b, sum(1 for q in lib.kept if q.batch <= b), params, tasks, res)
            result.rows.append(row)
            if row.share_reached >= params.target_share:
                result.stopped_at_batch = b
                break
    return result


def _row(
    b: int,
    n_seq: int,
    params: EvaluateParams,
    tasks: list[Task],
    res: dict[str, tuple[bool, int, float]],
) -> BatchRow:
    """Summarise one batch's plans, in task order."""
    outcomes = [res[t.key] for t in tasks]
    per_goal = [
        outcomes[g * params.attempts : (g + 1) * params.attempts] for g in range(params.goals)
    ]
    pushes = [n for ok, n, _ in outcomes if ok]
    return BatchRow(
        batch=b,
        sequences=n_seq,
        goals=params.goals,
        attempts=params.attempts,
        share_reached=sum(any(ok for ok, _, _ in g) for g in per_goal) / params.goals,
        success_rate=len(pushes) / (params.goals * params.attempts),
        mean_pushes=float(np.mean(pushes)) if pushes else math.nan,
        std_pushes=float(np.std(pushes, ddof=1)) if len(pushes) > 1 else math.nan,
        median_time_ms=float(np.median([t for _, _, t in outcomes])),
    )


def write_evaluation(ev: Evaluation, out: Path, *, overwrite: bool = False) -> None:
    """Write ``proficiency.csv``, ``proficiency.png`` and ``summary.json`` into ``out``."""
    from pushlog.io.atomic import atomic_path  # noqa: PLC0415

    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        with (tmp / "proficiency.csv").open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(asdict(ev.rows[0]).keys()))
            w.writeheader()
            for r in ev.rows:
                w.writerow(asdict(r))
        (tmp / "summary.json").write_text(json.dumps(ev.to_json(), indent=2) + "\n")
        _plot(ev, tmp / "proficiency.png")


def _plot(ev: Evaluation, path: Path) -> None:
    import matplotlib as mpl  # noqa: PLC0415

    mpl.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    n = [r.sequences for r in ev.rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=110)
    axes[0].plot(n, [r.mean_pushes for r in ev.rows], "o-")
    axes[0].set_title("(a) mean path length")
    axes[1].plot(n, [r.std_pushes for r in ev.rows], "o-", color="#d62728")
    axes[1].set_title("(b) std of path length")
    axes[2].plot(
        n, [100 * r.share_reached for r in ev.rows], "o-", color="#2ca02c", label="goals reached"
    )
    axes[2].plot(
        n,
        [100 * r.success_rate for r in ev.rows],
        "s--",
        color="#7f7f7f",
        label="attempts succeeded",
    )
    axes[2].axhline(100 * ev.params.get("target_share", 0.9), color="k", lw=0.6, ls=":")
    axes[2].set_title("(c) share reached (%)")
    axes[2].legend(fontsize=8)
    for ax in axes:
        ax.set_xlabel("sequences in the library")
        ax.grid(True, lw=0.3)
    axes[0].set_ylabel("pushes")
    design = f"{ev.params.get('goals')} goals × {ev.params.get('attempts')} attempts per batch"
    fig.suptitle(f"library proficiency: {design}", fontsize=10)
    axes[2].set_ylim(0, 105)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
