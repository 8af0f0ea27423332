"""``pushlog bench --rounds N``: the learning curve of libraries updated from their executions.

Every push an execution makes is an outcome of a library sequence; its d² (the observed
rest pose against the expected one, :func:`pushlog.execution.monitor.deviation2`) is
χ²-distributed with 3 degrees of freedom when the sequence's covariance is right, so the
share of pushes with d² ≤ 7.81 (the 95 % quantile) should be 95 %: below it the library is
overconfident (replans follow), above it too cautious. This module summarises a
:class:`pushlog.apps.bench.Rounds` per round and per sequence, and writes its files.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from pushlog.apps.bench import Rounds, Run, summary_markdown, wilson, write_runs_csv
from pushlog.execution.params import CHI2_3_95

TARGET_CALIBRATION = 0.95


def step_d2(run: Run) -> list[tuple[int, float]]:
    """Return a run's pushes as (sequence id, d²), in order."""
    out = []
    for item in filter(None, run.d2.split("; ")):
        seq, d2 = item.split(":")
        out.append((int(seq), float(d2)))
    return out


def _calibration(d2s: list[float]) -> dict[str, Any]:
    within = sum(d <= CHI2_3_95 for d in d2s)
    lo, hi = wilson(within, len(d2s))
    return {
        "pushes_judged": len(d2s),
        "calibration": within / len(d2s) if d2s else math.nan,
        "calibration_ci95": [lo, hi],
    }


def round_rows(runs: list[Run]) -> list[dict[str, Any]]:
    """Return one row per round and task set (same, fresh) and per round overall."""
    rows = []
    for r in sorted({run.round for run in runs}):
        for task_set in ("same", "fresh", "all"):
            rs = [x for x in runs if x.round == r and task_set in ("all", x.task_set)]
            if not rs:
                continue
            placed = sum(x.success for x in rs)
            lo, hi = wilson(placed, len(rs))
            rows.append(
                {
                    "round": r,
                    "tasks": task_set,
                    "runs": len(rs),
                    "placed": placed,
                    "success": placed / len(rs),
                    "ci95": [lo, hi],
                    "mean_replans": sum(x.replans for x in rs) / len(rs),
                    "mean_pushes": sum(x.pushes for x in rs) / len(rs),
                    **_calibration([d for x in rs for _, d in step_d2(x)]),
                }
            )
    return rows


def sequence_rows(runs: list[Run]) -> list[dict[str, Any]]:
    """Return the calibration of every (object, sequence) in every round it was pushed."""
    by: dict[tuple[str, int, int], list[float]] = {}
    for run in runs:
        for seq, d2 in step_d2(run):
            by.setdefault((run.object, seq, run.round), []).append(d2)
    return [
        {"object": o, "sequence": s, "round": r, **_calibration(d2s)}
        for (o, s, r), d2s in sorted(by.items())
    ]


def _pct(x: float) -> str:
    return "–" if math.isnan(x) else f"{100 * x:.0f} %"


def rounds_markdown(result: Rounds) -> str:
    """Return the learning curve, the per-sequence calibration and the usual bench summary."""
    lines = [
        "# Learning from executions",
        "",
        (
            "Each round runs every task; then every execution's pushes update the library the "
            "next round plans with. *calibration*: the share of pushes whose outcome fell "
            f"inside the library's 95 % ellipsoid (d² ≤ {CHI2_3_95:.2f}); "
            f"{100 * TARGET_CALIBRATION:.0f} % if the covariances are right."
        ),
        "",
        (
            "| round | tasks | runs | placed (95 % CI) | mean replans | mean pushes "
            "| calibration (95 % CI) | pushes judged |"
        ),
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in round_rows(result.runs):
        lo, hi = row["ci95"]
        clo, chi = row["calibration_ci95"]
        lines.append(
            f"| {row['round']} | {row['tasks']} | {row['runs']} | "
            f"{_pct(row['success'])} ({_pct(lo)}–{_pct(hi)}) | {row['mean_replans']:.2f} "
            f"| {row['mean_pushes']:.1f} | {_pct(row['calibration'])} "
            f"({_pct(clo)}–{_pct(chi)}) | {row['pushes_judged']} |"
        )
    lines += [
        "",
        "## Libraries",
        "",
        "| object | round | sequences | reliable | recorded trials | executed trials |",
        "|---|---|---|---|---|---|",
    ]
    for name, libs in result.libraries.items():
        for r, lib in enumerate(libs):
            trials = [t for s in lib.sequences for t in s.trials]
            executed = sum(t.origin == "executed" for t in trials)
            lines.append(
                f"| {name} | {'recorded' if r == 0 else f'after round {r}'} "
                f"| {len(lib.sequences)} | {len(lib.kept)} | {len(trials) - executed} "
                f"| {executed} |"
            )
    seqs = [s for s in sequence_rows(result.runs) if s["pushes_judged"] >= 5]
    lines += [
        "",
        "## Calibration per sequence (pushed at least 5 times in a round)",
        "",
        "| object | sequence | round | pushes | calibration |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {s['object']} | {s['sequence']} | {s['round']} | {s['pushes_judged']} "
        f"| {_pct(s['calibration'])} |"
        for s in seqs
    ]
    lines += ["", "Every sequence and round: `calibration.csv`.", ""]
    return "\n".join(lines) + "\n" + summary_markdown(result.runs)


def write_rounds(result: Rounds, out: Path, *, overwrite: bool = False) -> dict[str, Any]:
    """Write runs.csv, calibration.csv, summary.md, learning.png and each round's libraries.

    ``libraries/NAME/round0`` is the recorded library, ``roundR`` the one after round R.
    """
    from pushlog.io.atomic import atomic_path  # noqa: PLC0415
    from pushlog.io.store.library import save_library  # noqa: PLC0415

    rounds, seqs = round_rows(result.runs), sequence_rows(result.runs)
    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        write_runs_csv(result.runs, tmp / "runs.csv")
        with (tmp / "calibration.csv").open("w", newline="") as f:
            cols = ["object", "sequence", "round", "pushes_judged", "calibration"]
            w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            w.writerows(seqs)
        (tmp / "summary.md").write_text(rounds_markdown(result))
        _plot(rounds, tmp / "learning.png")
        for name, libs in result.libraries.items():
            for r, lib in enumerate(libs):
                save_library(lib, tmp / "libraries" / name / f"round{r}")
    return {"rounds": rounds, "sequences": seqs}


def _plot(rows: list[dict[str, Any]], path: Path) -> None:
    """Draw placed, replans and calibration per round, for the same and the fresh tasks."""
    import matplotlib as mpl  # noqa: PLC0415 - plotting is optional at import time

    mpl.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    fig, axes = plt.subplots(1, 3, figsize=(13, 4), dpi=110)
    for task_set, style in (("same", "o-"), ("fresh", "s--")):
        rs = [r for r in rows if r["tasks"] == task_set]
        x = [r["round"] for r in rs]
        axes[0].errorbar(
            x,
            [100 * r["success"] for r in rs],
            yerr=[
                [100 * (r["success"] - r["ci95"][0]) for r in rs],
                [100 * (r["ci95"][1] - r["success"]) for r in rs],
            ],
            fmt=style,
            capsize=3,
            label=f"{task_set} tasks",
        )
        axes[1].plot(x, [r["mean_replans"] for r in rs], style, label=f"{task_set} tasks")
        axes[2].plot(x, [100 * r["calibration"] for r in rs], style, label=f"{task_set} tasks")
    axes[0].set_title("placed (%, 95 % CI)")
    axes[1].set_title("mean replans per run")
    axes[2].set_title(f"calibration: pushes with d² ≤ {CHI2_3_95:.2f} (%)")
    axes[2].axhspan(92, 98, color="#2ca02c", alpha=0.12, label="95 ± 3 %")
    for ax in axes:
        ax.set_xlabel("round")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
        ax.set_xticks(sorted({r["round"] for r in rows}))
    fig.suptitle("libraries updated from their own executions, round after round", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
