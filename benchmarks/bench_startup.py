"""CLI start-up: wall time of commands that do no work (target ≤ 0.4 s).

    .venv/bin/python benchmarks/bench_startup.py [--runs 7]

Runs each command ``--runs`` times in a fresh process and prints the median and the worst.
What is imported at start is kept to click and pushlog's light modules; numpy, rich, mcap,
rosbags, shapely, pyarrow and yaml are imported by the commands that use them (a test checks).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

PUSHLOG = Path(sys.executable).with_name("pushlog")
COMMANDS = (["--version"], ["--help"], ["plan", "--help"], ["library", "show", "--help"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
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
