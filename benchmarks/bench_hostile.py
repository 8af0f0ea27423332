"""Hostile-input benchmark: damaged stores and logs, hostile files and options, one child each.

    .venv/bin/python benchmarks/bench_hostile.py [--cases-per-kind 200] [--seed 0] [--json]

Every case writes one damaged or hostile input and reads it the way the CLI does, in a forked
child process, so that each is measured alone: its peak RSS (``wait4``; it includes the
parent's image, printed as the baseline) and its wall time, killed after ``--timeout`` s (a
hang). Outcomes: ``error`` (a one-line PushlogError, or a click usage error), ``ok`` (read; for
a store the values must equal the undamaged store's, else ``changed``), ``traceback`` (any
other exception), ``multiline`` (an error of more than one line), ``hang``.

Kinds: bit flips, byte noise and truncations of a library, a trials dataset, a plan file, an
MCAP log and a ROS 1 bag; random YAML documents as scene, topic map, pipeline, bench suite and
demonstration; known-hostile scenes (alias bombs, huge sizes, thousands of obstacles); ROS
maps with random fields and PGM headers; random numbers for the CLI's numeric options.

Targets (issue: hostile input): 0 traceback, 0 hang, 0 changed, 0 multiline; every case under
1 GB peak and 10 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import resource
import signal
import sys
import tempfile
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from pushlog import api
from pushlog.errors import PushlogError
from pushlog.ingest import IngestParams, ingest
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.store.library import load_library, save_library
from pushlog.io.store.plan import read_plan
from pushlog.io.store.trials import load_trials, save_trials
from pushlog.io.topicmap import TopicMap, load_topic_map
from pushlog.library.build import BuildParams, build_library
from pushlog.samples import SyntheticPush, write_session

ROOT = Path(__file__).resolve().parents[1]

Case = tuple[str, Callable[[], object], object]  # kind, the read, the truth (or None)


def _fingerprint(x: object) -> object:
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return tuple(
            (f.name, _fingerprint(getattr(x, f.name)))
            for f in dataclasses.fields(x)
            if f.name not in {"source", "source_sha256"}
        )
    if isinstance(x, np.ndarray):
        return (x.shape, x.dtype.str, x.tobytes())
    if isinstance(x, list | tuple):
        return tuple(_fingerprint(v) for v in x)
    if isinstance(x, dict):
        return tuple(sorted((str(k), _fingerprint(v)) for k, v in x.items()))
    return repr(x)


def _damage(data: bytes, rng: np.random.Generator, k: int) -> bytes:
    b = bytearray(data)
    if k % 3 == 0:
        b[int(rng.integers(0, len(b)))] ^= 1 << int(rng.integers(0, 8))
    elif k % 3 == 1:
        for pos in rng.integers(0, len(b), size=int(rng.integers(2, 9))):
            b[int(pos)] ^= int(rng.integers(1, 256))
    else:
        b = b[: int(rng.integers(0, len(b)))]
    return bytes(b)


class Inputs:
    """The undamaged inputs every case starts from, made once in ``work``."""

    def __init__(self, work: Path) -> None:
        self.work = work
        configs = [
            SyntheticPush(-1, (-0.9, 0.0, 0.0), 0.4, d, w) for d in (1.0, 2.0) for w in (-0.3, 0.3)
        ]
        pushes = [dataclasses.replace(p, deceleration=0.6 * (1 + 0.05 * k)) for k in range(3)
                  for p in configs]  # fmt: skip
        self.bag = work / "log.bag"
        write_session(self.bag, pushes=pushes, events=False)
        self.mcap = work / "log.mcap"
        write_session(self.mcap)
        ds = ingest([self.bag], TopicMap(), IngestParams())
        self.trials = work / "trials"
        save_trials(ds, self.trials)
        self.library = work / "lib"
        lib = build_library(ds, BuildParams())
        save_library(lib, self.library)
        self.plan = work / "plan.mcap"
        api.plan_to_file(
            self.library,
            ROOT / "datasets" / "maps" / "empty_15x15.yaml",
            (7.5, 7.5, 0.0),
            (8.3, 7.6, 0.0),
            out=self.plan,
        )


def _store_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    stores: list[tuple[str, Path, Callable[[Path], object]]] = [
        ("library", inputs.library, load_library),
        ("trials dataset", inputs.trials, load_trials),
        ("plan file", inputs.plan, read_plan),
    ]
    for kind, path, load in stores:
        truth = _fingerprint(load(path))
        files = sorted(path.iterdir()) if path.is_dir() else [path]
        for k in range(n):
            target = files[k % len(files)]
            data = _damage(target.read_bytes(), rng, k)

            def read(path: Path = path, target: Path = target, data: bytes = data,
                     load: Callable[[Path], object] = load) -> object:  # fmt: skip
                copy = inputs.work / "case" / path.name
                _copy_tree(path, copy)
                (copy / target.name if path.is_dir() else copy).write_bytes(data)
                return _fingerprint(load(copy))

            yield kind, read, truth


def _copy_tree(src: Path, dst: Path) -> None:
    import shutil  # noqa: PLC0415

    if dst.exists():
        shutil.rmtree(dst) if dst.is_dir() else dst.unlink()
    dst.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(src, dst) if src.is_dir() else shutil.copy(src, dst)


def _log_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    for kind, path in (("MCAP log", inputs.mcap), ("ROS 1 bag", inputs.bag)):
        original = path.read_bytes()
        for k in range(n):
            data = _damage(original, rng, k)

            def read(path: Path = path, data: bytes = data) -> object:
                copy = inputs.work / "case" / path.name
                copy.parent.mkdir(exist_ok=True)
                copy.write_bytes(data)
                with open_log(copy) as reader:
                    extract(reader, TopicMap())
                return None

            yield kind, read, None


_WORDS = [
    "size", "obstacles", "objects", "box", "circle", "polygon", "center", "radius", "points",
    "yaw", "type", "pose", "chair", "cart", "image", "resolution", "origin", "topics", "frame",
    "robot", "object", "command", "events", "tf", "topic", "name", "stages", "run", "out",
    "deps", "ok_codes", "force", "vars", "profiles", "scenes", "file", "generate", "office",
    "seed", "density", "parked", "library", "plan", "zeta", "clearance", "tasks", "commands",
    "robot_in_object", "map", "base_link", "planners", "duration_range", "configs", "trials",
]  # fmt: skip


def _random_doc(rng: np.random.Generator, depth: int = 0) -> object:
    r = rng.random()
    if depth > 3 or r < 0.35:
        choice = int(rng.integers(0, 8))
        return [
            None, bool(rng.integers(0, 2)), int(rng.integers(-5, 10**6)),
            float(rng.choice([0.0, -1.0, 1e308, float("nan"), float("inf"), 0.5, 15.0])),
            str(rng.choice(_WORDS)), "[/red]\x1b]0;t\x07", "x" * int(rng.integers(0, 50)),
            float(rng.normal(0, 10)),
        ][choice]  # fmt: skip
    if r < 0.6:
        return [_random_doc(rng, depth + 1) for _ in range(int(rng.integers(0, 5)))]
    return {
        str(rng.choice(_WORDS)): _random_doc(rng, depth + 1) for _ in range(int(rng.integers(0, 5)))
    }


def _yaml_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    from pushlog.bench import load_suite, plan_params, suite_scenes  # noqa: PLC0415
    from pushlog.pipeline import load_pipeline  # noqa: PLC0415
    from pushlog.planning.world import load_world  # noqa: PLC0415
    from pushlog.sim.configurations import load_demonstration  # noqa: PLC0415

    def suite(p: Path) -> object:
        s = load_suite(p)
        plan_params(s)
        return suite_scenes(s)

    readers: dict[str, Callable[[Path], object]] = {
        "scene (random YAML)": load_world,
        "topic map (random YAML)": load_topic_map,
        "pipeline (random YAML)": load_pipeline,
        "suite (random YAML)": suite,
        "demonstration (random YAML)": lambda p: load_demonstration(p, 0),
    }
    for kind, load in readers.items():
        for _ in range(n):
            doc = _random_doc(rng)
            if kind.startswith("scene") and rng.random() < 0.7:
                doc = {"size": [float(rng.uniform(-1, 30)), float(rng.uniform(-1, 30))],
                       **(doc if isinstance(doc, dict) else {"obstacles": doc})}  # fmt: skip
            text = yaml.safe_dump(doc)

            def read(text: str = text, load: Callable[[Path], object] = load) -> object:
                p = inputs.work / "case.yaml"
                p.write_text(text)
                load(p)
                return None

            yield kind, read, None


BOMB = "".join(
    f"{chr(97 + k)}: &{chr(97 + k)} [{', '.join([f'*{chr(96 + k)}'] * 10 if k else ['1'] * 10)}]\n"
    for k in range(8)
)


def _hostile_scenes(inputs: Inputs) -> Iterator[Case]:
    from pushlog.planning.world import load_world  # noqa: PLC0415

    circles = "".join(f"- circle: {{center: [{k % 100 * 0.1}, {k // 100 * 0.1}], radius: 0.01}}\n"
                      for k in range(20_000))  # fmt: skip
    texts = [
        BOMB + "size: *h\n", BOMB + "size: [5, 5]\nobstacles: *h\n",
        BOMB + "size: [5, 5]\nobstacles: [{box: {center: *h, size: [1, 1]}}]\n",
        "size: [200, 200]\n", "size: [400, 400]\n", "size: [1.0e6, 1]\n", "size: [1.0e308, 1]\n",
        "size: " + "[" * 5000 + "]" * 5000 + "\n", "size: [10, 10]\nobstacles:\n" + circles,
        "size: [5, 5]\nobstacles: 5\n", "size: [5, 5]\nobjects: 5\n",
        "size: [5, 5]\nobstacles: [{box: 5}]\n", "size: [5, 5]\nobstacles: [{polygon: {points: "
        + str([[float(k % 7), float(k % 5)] for k in range(50_000)]) + "}}]\n",
        "size: [5, 5]\nobstacles: [{circle: {center: [1, 1], radius: 1.0e300}}]\n",
    ]  # fmt: skip
    for text in texts:

        def read(text: str = text) -> object:
            p = inputs.work / "scene.yaml"
            p.write_text(text)
            load_world(p)
            return None

        yield "hostile scene", read, None


def _ros_maps(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    from pushlog.planning.world import load_world  # noqa: PLC0415

    values = [0.05, 0.0, -1.0, float("nan"), float("inf"), 1e9, "x", None, [0, 0], [0, 0, 0],
              [0, 0, 0.5], [float("nan"), 0, 0], 1, 255]  # fmt: skip
    for _ in range(n):
        doc: dict[str, Any] = {"image": "m.pgm"}
        for key in ("resolution", "origin", "negate", "free_thresh", "occupied_thresh", "mode"):
            if rng.random() < 0.8:
                doc[key] = values[int(rng.integers(0, len(values)))]
        w, h = (int(rng.choice([0, 1, 5, 40, 100_000])) for _ in range(2))
        body = bytes(int(rng.integers(0, 256)) for _ in range(min(w * h, 2000)))
        image = f"P5\n{w} {h}\n255\n".encode() + body

        def read(doc: dict[str, Any] = doc, image: bytes = image) -> object:
            (inputs.work / "m.pgm").write_bytes(image)
            p = inputs.work / "m.yaml"
            p.write_text(yaml.safe_dump(doc))
            load_world(p)
            return None

        yield "ROS map", read, None


def _cli_cases(n: int, rng: np.random.Generator) -> Iterator[Case]:
    from pushlog.cli import main  # noqa: PLC0415

    plan = ["plan", "--library", "nolib", "--map", "nomap", "--start", "0", "0", "0", "--goal",
            "1", "1", "0"]  # fmt: skip
    options = [
        (plan, ["--node-cap", "--seed", "--time-limit", "--tries", "--zeta", "--clearance"]),
        (["ingest", "nolog.mcap", "--out", "t"], ["--rate"]),
        (["execute", "noplan.mcap"], ["--max-pushes", "--seed"]),
        (["record", "--out", "x.mcap"], ["--speed", "--noise", "--trials", "--configs"]),
        (["evaluate", "--library", "nolib", "--map", "nomap"], ["--goals", "--time-limit"]),
    ]
    invalid = ["nan", "inf", "-inf", "-1", "0", "1e308", "1e9", "x", ""]
    values = [*invalid, "1.5", "-0", "3"]
    for _ in range(n):
        base, opts = options[int(rng.integers(0, len(options)))]
        # a valid number for record starts a real recording: only invalid ones there
        pool = invalid if base[0] == "record" else values
        argv = [*base, str(rng.choice(opts)), str(rng.choice(pool))]

        def read(argv: list[str] = argv) -> object:
            os.chdir(tempfile.mkdtemp())
            sys.stderr = open(os.devnull, "w")  # noqa: SIM115, PTH123 - the child's own stderr
            try:
                main(argv)
            except SystemExit as e:
                if e.code not in (0, None):
                    raise PushlogError(f"exit {e.code}") from None
            return None

        yield "CLI numbers", read, None


def _child(case: Case, wfd: int) -> None:
    _kind, read, truth = case
    try:
        got = read()
        out = "changed" if truth is not None and got != truth else "ok"
    except PushlogError as err:
        out = "multiline" if "\n" in str(err) else "error"
    except BaseException as err:  # noqa: BLE001 - what the benchmark counts
        out = f"traceback {type(err).__name__}: {' '.join(str(err).split())[:120]}"
    os.write(wfd, out.encode())
    os._exit(0)


def run_case(case: Case, timeout: float) -> tuple[str, float, float]:
    """Run one case in a forked child; return (outcome, peak RSS MB, seconds)."""
    r, w = os.pipe()
    t0 = time.perf_counter()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        _child(case, w)
    os.close(w)
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        if time.perf_counter() - t0 > timeout:
            os.kill(pid, signal.SIGKILL)
            _, status, usage = os.wait4(pid, 0)
            os.close(r)
            return "hang", usage.ru_maxrss / 1024, time.perf_counter() - t0
        time.sleep(0.002)
    dt = time.perf_counter() - t0
    with os.fdopen(r, "rb") as f:
        out = f.read().decode() or f"traceback killed (status {status})"
    return out, usage.ru_maxrss / 1024, dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases-per-kind", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    n = args.cases_per_kind
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        inputs = Inputs(work)
        cases = [
            *_store_cases(inputs, n, rng),
            *_log_cases(inputs, n, rng),
            *_yaml_cases(inputs, n // 2, rng),
            *_hostile_scenes(inputs),
            *_ros_maps(inputs, n // 2, rng),
            *_cli_cases(n, rng),
        ]
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        by_kind: dict[str, Counter[str]] = defaultdict(Counter)
        peak: dict[str, float] = defaultdict(float)
        slow: dict[str, float] = defaultdict(float)
        bad: list[str] = []
        t0 = time.perf_counter()
        for case in cases:
            out, mb, dt = run_case(case, args.timeout)
            kind = case[0]
            by_kind[kind][out.split(" ")[0]] += 1
            peak[kind], slow[kind] = max(peak[kind], mb), max(slow[kind], dt)
            if out not in ("ok", "error"):
                bad.append(f"{kind} (case {len(bad)}): {out}")
        total = time.perf_counter() - t0
    rows = [
        {"kind": k, "cases": sum(c.values()), **dict(c), "peak_mb": round(peak[k]),
         "max_s": round(slow[k], 2)}
        for k, c in by_kind.items()
    ]  # fmt: skip
    result = {
        "cases": len(cases),
        "parent_rss_mb": round(base),
        "seconds": round(total, 1),
        "rows": rows,
        "problems": bad,
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{len(cases)} cases in {total:.0f} s; parent RSS {base:.0f} MB (in every peak)")
        print(f"{'kind':30s} {'cases':>6s} {'error':>6s} {'ok':>5s} {'other':>6s} "
              f"{'peak MB':>8s} {'max s':>6s}")  # fmt: skip
        for r in rows:
            other = r["cases"] - r.get("error", 0) - r.get("ok", 0)
            print(f"{r['kind']:30s} {r['cases']:6d} {r.get('error', 0):6d} {r.get('ok', 0):5d} "
                  f"{other:6d} {r['peak_mb']:8d} {r['max_s']:6.2f}")  # fmt: skip
        for line in bad[:40]:
            print("  problem:", line)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
