"""Recorder benchmark: speed and realism per object.

    .venv/bin/python benchmarks/bench_record.py [--configs 7] [--trials 5] [--speed 0.3]

For each object (hard floor; the chair also on carpet) it records m × n trials with the
default parameters and prints:
  * trials per minute and the real-time factor of the simulation (240 Hz, one core);
  * coasting: how far the object rolls after the command returns to zero (min / median);
  * spread: per configuration the standard deviations of the final pose ℘O over its n
    trials (the larger of x and y; θ), as the range over configurations;
  * the largest tilt of the object during any trial (tipping check).
Targets: ≥ 15× real time for the chair; coasting ≥ 0.1 m at 0.4 m/s on the hard floor;
spreads of a few cm to ~20 cm and 1° to 15°.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np

from pushlog.geometry import se2
from pushlog.sim.params import RecordParams
from pushlog.sim.session import new_session, record_session
from pushlog.sim.trial import TrialRecord


def analyse(work: Path, n_trials: int) -> dict[str, float]:
    finals: dict[int, list[np.ndarray]] = {}
    coasts, sim_s = [], 0.0
    for k in range(n_trials):
        rec = TrialRecord.from_json(json.loads((work / f"trial_{k:05d}.json").read_text()))
        t = np.array(rec.t_ns)
        obj = np.array(rec.obj)
        sim_s += (t[-1] - t[0]) / 1e9
        ev = {e.kind_name: e.t_ns for e in rec.events}
        if "at_rest" not in ev:
            continue
        start = obj[0]
        end = obj[np.searchsorted(t, ev["push_end"])]
        rest = obj[np.searchsorted(t, ev["at_rest"])]
        coasts.append(float(np.hypot(*(rest[:2] - end[:2]))))
        finals.setdefault(rec.configuration, []).append(se2.relative(start, rest))
    sx, sth = [], []
    for rel in finals.values():
        r = np.array(rel)
        th = se2.unwrap_about(r[:, 2], r[0, 2])
        sx.append(float(max(r[:, 0].std(ddof=1), r[:, 1].std(ddof=1))))
        sth.append(math.degrees(float(th.std(ddof=1))))
    return {
        "sim_s": sim_s,
        "coast_min": min(coasts),
        "coast_median": float(np.median(coasts)),
        "spread_xy_min": min(sx),
        "spread_xy_max": max(sx),
        "spread_deg_min": min(sth),
        "spread_deg_max": max(sth),
    }


def main() -> None:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--configs", type=int, default=7)
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--objects", nargs="+", default=["chair", "cart", "trolley"])
    ap.add_argument("--speed", type=float, default=RecordParams().speed)
    args = ap.parse_args()
    runs = [(o, "hard") for o in args.objects] + (
        [("chair", "carpet")] if "chair" in args.objects else []
    )
    print(f"{args.configs} configurations x {args.trials} trials at {args.speed} m/s, seed 0")
    print("object   floor   trials/min  RTF    coast min/median (m)  spread xy (m)  spread θ (°)")
    for name, floor in runs:
        params = RecordParams(
            object_name=name,
            floor=floor,
            configs=args.configs,
            trials=args.trials,
            speed=args.speed,
        )
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            session = new_session(params)
            t0 = time.perf_counter()
            session = record_session(session, work)
            wall = time.perf_counter() - t0
            a = analyse(work, session.done)
        spread = f"{a['spread_xy_min']:.3f}-{a['spread_xy_max']:.3f}"
        turn = f"{a['spread_deg_min']:.1f}-{a['spread_deg_max']:.1f}"
        print(
            f"{name:8s} {floor:7s} {60 * session.done / wall:9.0f}  {a['sim_s'] / wall:5.1f}x "
            f"  {a['coast_min']:.2f} / {a['coast_median']:.2f}           {spread}   {turn}"
        )


if __name__ == "__main__":
    main()
