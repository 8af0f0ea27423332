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
untimed run first (a fresh install compiles the kernels once).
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


def _time_plan(library: Path, runs: int) -> None:
    """Print the whole `pushlog plan` command's wall time over ``runs`` fresh processes."""
    if not (library / "manifest.json").is_file():
        sys.exit(f"{library}: no library there; run `make demo` (or pass --plan DIR)")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            str(PUSHLOG),
            "plan",
            "--library",
            str(library),
            "--map",
            str(MAPS / "cluttered_room.yaml"),
            "--start",
            "4.5",
            "5.2",
            "0",
            "--goal",
            "8.5",
            "4.8",
            "0",
            "--improve",
            "3000",
            "--out",
            str(Path(tmp) / "plan.mcap"),
            "--force",
        ]
        subprocess.run(cmd, capture_output=True, check=True)  # a fresh install compiles here
        times, cpu = [], []
        for _ in range(runs):
            t0, c0 = time.perf_counter(), _children_cpu()
            subprocess.run(cmd, capture_output=True, check=True)
            times.append(time.perf_counter() - t0)
            cpu.append(_children_cpu() - c0)
    times.sort()
    cpu.sort()
    p90 = times[max(0, math.ceil(0.9 * len(times)) - 1)]
    print(
        f"pushlog plan (cluttered room, --improve 3000), {runs} runs: median "
        f"{statistics.median(times):.3f} s  p90 {p90:.3f} s  worst {times[-1]:.3f} s  "
        f"over 1 s: {sum(t > 1.0 for t in times)}"
    )
    print(
        f"  CPU time (user + sys): median {statistics.median(cpu):.3f} s  "
        f"p90 {cpu[max(0, math.ceil(0.9 * len(cpu)) - 1)]:.3f} s  worst {cpu[-1]:.3f} s  "
        f"over 0.5 s: {sum(c > 0.5 for c in cpu)}  (kernels: {_backend()})"
    )


def _children_cpu() -> float:
    """User + system CPU seconds of this process's finished children so far."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _backend() -> str:
    """Which kernels a fresh ``pushlog`` process uses: ``aot`` or ``jit``."""
    code = "from pushlog.planning import kernels; print(kernels.BACKEND)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--plan", type=Path, metavar="LIBRARY", help="time a whole plan command")
    args = ap.parse_args()
    if args.plan is not None:
        _time_plan(args.plan, args.runs)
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
