"""CLI start-up: wall time of commands that do no work (target ≤ 0.4 s), and of a whole plan.

    .venv/bin/python benchmarks/bench_startup.py [--runs 7]
    .venv/bin/python benchmarks/bench_startup.py --plan pushlog-demo/libs/chair --runs 25

Runs each command ``--runs`` times in a fresh process and prints the median and the worst.
What is imported at start is kept to click and pushlog's light modules; numpy, rich, mcap,
rosbags, shapely, pyarrow and yaml are imported by the commands that use them (a test checks).

``--plan LIBRARY`` times the whole ``pushlog plan`` command instead (targets: ≤ 1 s wall,
≤ 0.5 s of CPU time, user + system, with the kernels compiled ahead of time): start-up,
loading the library (``make demo`` records one at pushlog-demo/libs/chair) and the cluttered
room, planning with ``--improve 3000`` and robot repositioning, writing the plan MCAP; one
untimed run first (a fresh install compiles the kernels once). ``--against CHECKOUT`` runs
another checkout's ``pushlog plan`` in turn with this one's and prints the ratio run by run
(``git worktree add /tmp/old <commit>``; CPU speed on shared machines drifts by 2×). Each
round also times a fixed Python loop, and the command's CPU time over the loop's is printed
with what it comes to at the loop's fastest round::

    .venv/bin/python benchmarks/bench_startup.py --plan pushlog-demo/libs/chair --runs 20 \\
        --against /tmp/old
"""

from __future__ import annotations

import argparse
import math
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PUSHLOG = Path(sys.executable).with_name("pushlog")
COMMANDS = (["--version"], ["--help"], ["plan", "--help"], ["library", "show", "--help"])
MAPS = Path(__file__).resolve().parent.parent / "datasets" / "maps"
LOOP = [sys.executable, "-S", "-c", "sum(range(3 * 10**7))"]  # the speed reference


def _plan_cmd(library: Path, out: Path) -> list[str]:
    """The demo's query: the cluttered room, ``--improve 3000``, written to ``out``."""
    return [
        sys.executable, "-m", "pushlog.cli", "plan", "--library", str(library.resolve()),
        "--map", str(MAPS / "cluttered_room.yaml"), "--start", "4.5", "5.2", "0",
        "--goal", "8.5", "4.8", "0", "--improve", "3000", "--out", str(out), "--force",
    ]  # fmt: skip


def _time_plan(library: Path, runs: int, against: Path | None) -> None:
    """Print the whole `pushlog plan` command's wall and CPU time over ``runs`` processes.

    ``against``: another checkout of pushlog, run in turn with this one (its pushlog is
    imported from its directory, with this interpreter): on a machine whose speed drifts,
    the ratio of the two is the number that holds.
    """
    if not (library / "manifest.json").is_file():
        sys.exit(f"{library}: no library there; run `make demo` (or pass --plan DIR)")
    here = Path(__file__).resolve().parent.parent
    trees = [here] + ([against.resolve()] if against is not None else [])
    with tempfile.TemporaryDirectory() as tmp:
        cmd = _plan_cmd(library, Path(tmp) / "plan.mcap")
        for tree in trees:  # a fresh install compiles here
            subprocess.run(cmd, capture_output=True, check=True, cwd=tree)
        wall: dict[Path, list[float]] = {t: [] for t in trees}
        cpu: dict[Path, list[float]] = {t: [] for t in trees}
        loop: list[float] = []
        for _ in range(runs):
            c0 = _children_cpu()
            subprocess.run(LOOP, capture_output=True, check=True)
            loop.append(_children_cpu() - c0)
            for tree in trees:
                t0, c0 = time.perf_counter(), _children_cpu()
                subprocess.run(cmd, capture_output=True, check=True, cwd=tree)
                wall[tree].append(time.perf_counter() - t0)
                cpu[tree].append(_children_cpu() - c0)
    for tree in trees:
        times, used = sorted(wall[tree]), sorted(cpu[tree])
        print(
            f"pushlog plan (cluttered room, --improve 3000) from {tree}, {runs} runs "
            f"(kernels: {_backend(tree)}):\n"
            f"  wall: median {statistics.median(times):.3f} s  p90 {_p90(times):.3f} s  "
            f"worst {times[-1]:.3f} s  over 1 s: {sum(t > 1.0 for t in times)}\n"
            f"  CPU (user + sys): median {statistics.median(used):.3f} s  "
            f"p90 {_p90(used):.3f} s  worst {used[-1]:.3f} s  over 0.5 s: "
            f"{sum(c > 0.5 for c in used)}"
        )
    _print_speed(cpu[here], loop)
    if against is not None:
        ratios = sorted(a / b for a, b in zip(cpu[here], cpu[trees[1]], strict=True))
        print(
            f"CPU time, this checkout / {trees[1]}, run by run: median "
            f"{statistics.median(ratios):.2f}  ({ratios[0]:.2f}–{ratios[-1]:.2f})"
        )


def _print_speed(used: list[float], loop: list[float]) -> None:
    """Say what the machine's drift does: each round also times one fixed Python loop.

    The command's CPU time over the loop's, round by round, is the machine's speed taken
    out; times the loop's fastest round it is the command's CPU time at the speed this
    machine reaches unshared (its speed drifts by 2-2.5x under other tenants' load).
    """
    ratios = sorted(c / t for c, t in zip(used, loop, strict=True))
    best = min(loop)
    print(
        f"the fixed loop ({' '.join(LOOP[1:])}): median {statistics.median(loop):.3f} s, "
        f"fastest {best:.3f} s, slowest {max(loop):.3f} s\n"
        f"  pushlog plan / loop, round by round: median {statistics.median(ratios):.2f} "
        f"({ratios[0]:.2f}–{ratios[-1]:.2f}); at the loop's fastest: "
        f"{statistics.median(ratios) * best:.3f} s of CPU"
    )


def _p90(values: list[float]) -> float:
    return values[max(0, math.ceil(0.9 * len(values)) - 1)]


def _children_cpu() -> float:
    """User + system CPU seconds of this process's finished children so far."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _backend(tree: Path) -> str:
    """Which kernels a fresh process in ``tree`` uses: ``aot``, ``jit`` or (older) numba."""
    code = "from pushlog.planning import kernels; print(kernels.BACKEND)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=tree
    )
    return out.stdout.strip() or "numba (no pushlog.planning.kernels)"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--plan", type=Path, metavar="LIBRARY", help="time a whole plan command")
    ap.add_argument(
        "--against", type=Path, metavar="CHECKOUT", help="with --plan: alternate with this tree"
    )
    args = ap.parse_args()
    if args.plan is not None:
        _time_plan(args.plan, args.runs, args.against)
        return
    for cmd in COMMANDS:
        times = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            subprocess.run([str(PUSHLOG), *cmd], capture_output=True, check=True)
            times.append(time.perf_counter() - t0)
        print(
            f"pushlog {' '.join(cmd):24s} median {statistics.median(times):.3f} s  "
            f"worst {max(times):.3f} s"
        )


if __name__ == "__main__":
    main()
