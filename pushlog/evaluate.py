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
from pushlog.errors import PushlogError
from pushlog.library.model import Library
from pushlog.planning.collision import Checker, Footprint
from pushlog.planning.planner import plan
from pushlog.planning.rrt import PlanParams, Status
from pushlog.planning.world import World

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class EvaluateParams:
    """The proficiency evaluation's design (defaults: the paper's)."""

    goals: int = 20
    attempts: int = 10
    target_share: float = 0.9
    seed: int = 0
    time_limit_s: float = 10.0
    node_cap: int = 33_750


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


def evaluate(
    world: World,
    lib: Library,
    start: npt.ArrayLike | None,
    params: EvaluateParams,
    progress: ProgressFn | None = None,
) -> Evaluation:
    """Run the proficiency evaluation (see the module docstring)."""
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
    total = len(batches) * params.goals * params.attempts
    done = 0
    for b in batches:
        n_seq = sum(1 for q in lib.kept if q.batch <= b)
        reached, ok, pushes, times = 0, 0, [], []
        for goal in goals:
            any_ok = False
            for attempt in range(params.attempts):
                r = plan(
                    world, lib, s, goal, plan_params, seed=attempt, batches=b + 1, reposition=False
                )
                times.append(r.planning_time_s * 1e3)
                if r.status is Status.EXACT:
                    any_ok = True
                    ok += 1
                    pushes.append(len(r.steps))
                done += 1
                if progress is not None:
                    progress(done, total)
            reached += int(any_ok)
        row = BatchRow(
            batch=b,
            sequences=n_seq,
            goals=params.goals,
            attempts=params.attempts,
            share_reached=reached / params.goals,
            success_rate=ok / (params.goals * params.attempts),
            mean_pushes=float(np.mean(pushes)) if pushes else math.nan,
            std_pushes=float(np.std(pushes, ddof=1)) if len(pushes) > 1 else math.nan,
            median_time_ms=float(np.median(times)),
        )
        result.rows.append(row)
        if row.share_reached >= params.target_share:
            result.stopped_at_batch = b
            break
    return result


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
