"""Fingerprint every artifact of a fixed set of pushlog runs, to compare two versions.

Runs the CLI (record → ingest → build-library → plan → execute, ideal and with tags, and a
one-task bench) in a scratch directory with fixed seeds and prints one sha256 per artifact
and per CLI output. Run it before and after a change that must not change behaviour::

    .venv/bin/python benchmarks/fingerprint.py --out before.json
    # ... change the code ...
    .venv/bin/python benchmarks/fingerprint.py --compare before.json

Fields that measure the wall clock (``*time_s`` other than simulated time, ``wall_time``)
are blanked before hashing; everything else — every message of every MCAP, every Parquet
row, every manifest entry — counts byte for byte. MCAP files are hashed by their records
(topic, stamps, payload, metadata) rather than their bytes, so that a change in chunking
alone would show; a change of the bytes is reported apart.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import yaml
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parent.parent
CLOCK_KEY = re.compile(r"(planning_time|wall_time|wall_s|time_ms|_ms$|median_time)")


def _scrub(obj: Any) -> Any:  # noqa: ANN401 - any JSON value
    if isinstance(obj, dict):
        return {k: ("<clock>" if CLOCK_KEY.search(str(k)) else _scrub(v)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_scrub(v) for v in obj]
    if isinstance(obj, str) and str(ROOT) in obj:  # the checkout's path (model files)
        return _scrub(obj.replace(str(ROOT), "<root>"))
    if isinstance(obj, str) and obj[:1] in "{[":
        try:
            return json.dumps(_scrub(json.loads(obj)), sort_keys=True)
        except ValueError:
            return obj
    return obj


def _hash_mcap(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            h.update(
                f"{channel.topic}|{schema.name if schema else ''}|{message.log_time}|".encode()
            )
            h.update(message.data)
        for meta in reader.iter_metadata():
            h.update(meta.name.encode())
            h.update(json.dumps(_scrub(dict(meta.metadata)), sort_keys=True).encode())
    return h.hexdigest()[:16]


def _hash_file(path: Path) -> str:
    if path.suffix == ".mcap":
        return _hash_mcap(path)
    if path.suffix == ".json":
        doc = _scrub(json.loads(path.read_text()))
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]
    if path.suffix == ".csv":
        # the csv module, not split(","): quoted fields (a pose "x,y,theta") hold commas
        rows = list(csv.reader(io.StringIO(path.read_text())))
        head = rows[0] if rows else []
        keep = [i for i, c in enumerate(head) if not CLOCK_KEY.search(c)]
        text = "\n".join(",".join(r[i] for i in keep if i < len(r)) for r in rows)
        return hashlib.sha256(text.encode()).hexdigest()[:16]
    if path.suffix == ".md":
        text = _unclock(path.read_text())
        return hashlib.sha256(text.encode()).hexdigest()[:16]
    return hashlib.sha256(path.read_bytes()).hexdigest()[:16]


def _run(work: Path, args: list[str], ok: tuple[int, ...] = (0,)) -> str:
    proc = subprocess.run(
        [sys.executable, "-m", "pushlog.cli", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode not in ok:
        raise SystemExit(f"pushlog {' '.join(args)} exited {proc.returncode}:\n{proc.stderr}")
    try:
        out = json.dumps(_scrub(json.loads(proc.stdout)), sort_keys=True)
    except ValueError:
        out = proc.stdout
    err = re.sub(r"\d+:\d\d:\d\d|-:--:--", "<eta>", proc.stderr)  # progress bars
    text = _unclock(out + "\n--\n" + err).replace(str(work), "<work>")
    return text.replace(str(ROOT), "<root>")


def _unclock(text: str) -> str:
    """Blank wall-clock durations (``0.19 s``, ``in 5.4 s``, ``12 ms``) in CLI output."""
    text = re.sub(r"\d+ trials/min", "<rate>", text)
    return re.sub(r"\d+(\.\d+)? (s|ms)\b", "<t>", text)


def fingerprint(work: Path) -> dict[str, str]:
    """Run the fixed set of commands in ``work`` and return artifact → hash."""
    w = str(work)
    scene = "datasets/maps/small_room.yaml"
    outputs: dict[str, str] = {}
    cmds: list[tuple[str, list[str] | str, tuple[int, ...]]] = [
        ("record", ["record", "--configs", "7", "--trials", "3", "--out", f"{w}/chair.mcap"], (0,)),
        (
            "record-ros1",
            [
                "record",
                "--object",
                "cart",
                "--configs",
                "5",
                "--trials",
                "2",
                "--format",
                "ros1",
                "--out",
                f"{w}/cart.bag",
            ],
            (0,),
        ),
        (
            "record-tags",
            [
                "record",
                "--configs",
                "5",
                "--trials",
                "2",
                "--sensing",
                "tags",
                "--seed",
                "3",
                "--out",
                f"{w}/tags.mcap",
            ],
            (0,),
        ),
        (
            "record-depth",
            "record --configs 3 --trials 1 --sensing depth --seed 2 --out {w}/depth.mcap",
            (0,),
        ),
        (
            "ingest-depth",
            (
                "ingest {w}/depth.mcap --pipeline pipelines/real-ros2-depth.yaml "
                "--out {w}/depth-trials --json --workers 1"
            ),
            (0,),
        ),
        (
            "info-depth",
            "info --json --pipeline pipelines/real-ros2-depth.yaml {w}/depth.mcap",
            (0,),
        ),
        (
            "ingest",
            ["ingest", f"{w}/chair.mcap", "--out", f"{w}/trials", "--json", "--workers", "1"],
            (0,),
        ),
        (
            "ingest-ros1",
            [
                "ingest",
                f"{w}/cart.bag",
                "--object",
                "cart",
                "--out",
                f"{w}/cart-trials",
                "--json",
                "--workers",
                "1",
            ],
            (0,),
        ),
        (
            "ingest-tags",
            [
                "ingest",
                f"{w}/tags.mcap",
                "--pipeline",
                "pipelines/real-ros2-tags.yaml",
                "--out",
                f"{w}/tags-trials",
                "--json",
                "--workers",
                "1",
            ],
            (0,),
        ),
        ("build", ["build-library", f"{w}/trials", "--out", f"{w}/lib"], (0,)),
        ("build-ros1", ["build-library", f"{w}/cart-trials", "--out", f"{w}/cart-lib"], (0,)),
        ("show", ["library", "show", f"{w}/lib", "--json"], (0,)),
        ("export", ["library", "export", f"{w}/lib", "--json"], (0,)),
        (
            "plan",
            [
                "plan",
                "--library",
                f"{w}/lib",
                "--map",
                scene,
                "--start",
                "1.5",
                "1.5",
                "0",
                "--goal",
                "4.2",
                "2.0",
                "1.0",
                "--tries",
                "8",
                "--out",
                f"{w}/plan.mcap",
                "--json",
            ],
            (0, 3),
        ),
        (
            "execute",
            ["execute", f"{w}/plan.mcap", "--out", f"{w}/run.mcap", "--max-pushes", "10", "--json"],
            (0, 8),
        ),
        (
            "execute-tags",
            [
                "execute",
                f"{w}/plan.mcap",
                "--out",
                f"{w}/run-tags.mcap",
                "--max-pushes",
                "6",
                "--sensing",
                "tags",
                "--json",
            ],
            (0, 8),
        ),
        ("review", ["review", f"{w}/run.mcap", "--json"], (0,)),
    ]
    for name, raw, ok in cmds:
        args = raw.format(w=w).split() if isinstance(raw, str) else raw
        outputs[f"cli:{name}"] = hashlib.sha256(_run(work, args, ok).encode()).hexdigest()[:16]
    suite = {
        "objects": {"chair": {"configs": 7, "trials": 3, "seed": 0}},
        "scenes": [scene],
        "tasks_per_scene": 1,
        "distance": [1.5, 3.0],
        "max_pushes": 4,
        "max_replans": 1,
    }
    (work / "suite.yaml").write_text(yaml.safe_dump(suite))
    _run(
        work,
        ["bench", "--suite", f"{w}/suite.yaml", "--out", f"{w}/bench", "--workers", "1", "--json"],
    )
    for path in sorted(work.rglob("*")):
        if path.is_file() and path.name != "suite.yaml" and "cache" not in path.parts:
            outputs[str(path.relative_to(work))] = _hash_file(path)
    return outputs


def main() -> None:
    """Print the fingerprints; with --compare, the artifacts that differ."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, help="write the fingerprints to this JSON file")
    ap.add_argument("--compare", type=Path, help="compare with fingerprints written before")
    ap.add_argument("--keep", type=Path, help="copy the scratch directory here (to diff artifacts)")
    args = ap.parse_args()
    # one fixed scratch path: artifacts record the paths they were made from
    work = Path(tempfile.gettempdir()) / "pushlog-fingerprint"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        fp = fingerprint(work)
        if args.keep:
            shutil.copytree(work, args.keep, dirs_exist_ok=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if args.out:
        args.out.write_text(json.dumps(fp, indent=1, sort_keys=True) + "\n")
    for k, v in sorted(fp.items()):
        print(f"{v}  {k}")
    if args.compare:
        old = json.loads(args.compare.read_text())
        diff = sorted(k for k in set(old) | set(fp) if old.get(k) != fp.get(k))
        print(f"\n{len(fp) - len(diff)} of {len(set(old) | set(fp))} artifacts identical")
        for k in diff:
            print(f"  differs: {k} ({old.get(k)} -> {fp.get(k)})")
        sys.exit(1 if diff else 0)


if __name__ == "__main__":
    main()
