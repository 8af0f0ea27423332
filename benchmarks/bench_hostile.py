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
The machine and the file system: writes stopped at a random byte by the file-size limit (a
full disk: the old output must stay, nothing may be left beside it); planted lock links,
look-alike temporaries, links and files in place of outputs (nothing outside may change);
devices, FIFOs and directories where a file is read; MCAP chunks, ROS 1 bag headers and
rosbag2 SQLite files that claim or hold far more than they are; a library read while
another process replaces it (the hash must be of what was read).

Targets (issues: hostile input; faults of the machine): 0 traceback, 0 hang, 0 changed,
0 multiline; every case under 1 GB peak and 10 s.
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
from pushlog.apps.ingest import IngestParams, ingest
from pushlog.apps.samples import SyntheticPush, write_session
from pushlog.errors import PushlogError
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.store.library import load_library, save_library
from pushlog.io.store.plan import read_plan
from pushlog.io.store.trials import load_trials, save_trials
from pushlog.io.topicmap import TopicMap, load_topic_map
from pushlog.library.build import BuildParams, build_library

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
    from pushlog.apps.bench import load_suite, plan_params, suite_scenes  # noqa: PLC0415
    from pushlog.apps.pipeline import load_pipeline  # noqa: PLC0415
    from pushlog.io.maps import load_world  # noqa: PLC0415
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
    from pushlog.io.maps import load_world  # noqa: PLC0415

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
    from pushlog.io.maps import load_world  # noqa: PLC0415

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


# ----------------------------------------------------------------------------------------
# The machine and the file system: a full disk, links, special files, bombs, concurrency


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def _full_disk_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    """Writes that the file-size limit (RLIMIT_FSIZE, as a full disk) stops at a random byte:
    a one-line error, the old output intact, nothing left beside it."""
    from pushlog.io.store.library import load_library as load_lib  # noqa: PLC0415

    library, trials = load_lib(inputs.library), load_trials(inputs.trials)
    writers: list[tuple[str, Callable[[Path], object], Callable[[Path], object], Path]] = [
        ("library", lambda out: save_library(library, out, overwrite=True), load_lib,
         inputs.library),
        ("trials dataset", lambda out: save_trials(trials, out, overwrite=True), load_trials,
         inputs.trials),
        ("plan file", lambda out: api.plan_to_file(
            inputs.library, ROOT / "datasets" / "maps" / "empty_15x15.yaml", (7.5, 7.5, 0.0),
            (8.3, 7.6, 0.0), out=out, force=True), read_plan, inputs.plan),
    ]  # fmt: skip
    for kind, write, load, original in writers:
        truth = _fingerprint(load(original))
        for _ in range(n):
            limit = int(rng.integers(0, 400_000))

            def read(write: Callable[[Path], object] = write, load: Callable[[Path], object] = load,
                     original: Path = original, limit: int = limit,
                     truth: object = truth) -> object:  # fmt: skip
                folder = Path(tempfile.mkdtemp(dir=inputs.work))
                out = folder / original.name
                _copy_tree(original, out)
                before = _listing(folder)
                signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
                hard = resource.getrlimit(resource.RLIMIT_FSIZE)[1]
                resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))  # the soft limit only
                try:
                    write(out)
                except PushlogError:
                    resource.setrlimit(resource.RLIMIT_FSIZE, (hard, hard))
                    assert _listing(folder) == before, f"left behind: {_listing(folder)}"
                    got = _fingerprint(load(out))
                    if got != truth:
                        raise AssertionError(
                            "the old output changed after a failed write"
                        ) from None
                    raise
                resource.setrlimit(resource.RLIMIT_FSIZE, (hard, hard))
                assert _listing(folder) == before, f"left behind: {_listing(folder)}"
                load(out)  # a write that went through is whole
                return None

            yield f"full disk: {kind}", read, None


def _link_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    """Planted links and look-alike names next to an output: nothing outside it changes."""
    from pushlog.io.atomic import atomic_path, sibling_name  # noqa: PLC0415

    plants = ["lock link", "lock dir", "temp look-alike", "temp link", "output link to dir",
              "output link to file", "dangling output link", "output below a file"]  # fmt: skip
    for _ in range(n):
        chosen = [str(p) for p in rng.choice(plants, size=int(rng.integers(1, 4)), replace=False)]
        name = "x" * int(rng.choice([1, 8, 200, 240, 250])) + ".mcap"
        force = bool(rng.integers(0, 2))

        def read(chosen: list[str] = chosen, name: str = name, force: bool = force) -> object:
            folder = Path(tempfile.mkdtemp(dir=inputs.work))
            victim = folder / "victim"
            victim.mkdir()
            (victim / "precious").write_text("mine")
            out = folder / name
            lock = folder / sibling_name(out, "lock")  # the names pushlog would use
            look = folder / (sibling_name(out, "", room=12) + "abcd1234.tmp")
            link = folder / (sibling_name(out, "", room=12) + "efgh5678.tmp")
            if "output below a file" in chosen:
                chosen, out = [], victim / "precious" / name
            for plant in chosen:
                if plant == "lock link":
                    lock.rmdir() if lock.is_dir() else lock.unlink(missing_ok=True)
                    lock.symlink_to(victim / "made-by-lock")
                elif plant == "lock dir" and not (lock.exists() or lock.is_symlink()):
                    lock.mkdir()
                elif plant == "temp look-alike":
                    look.mkdir()
                    (look / "mine").write_text("mine")
                elif plant == "temp link":
                    link.symlink_to(victim)
                elif plant.startswith(("output link", "dangling")) and not out.is_symlink():
                    target = {"output link to dir": victim, "output link to file":
                              victim / "precious"}.get(plant, folder / "nowhere")  # fmt: skip
                    out.symlink_to(target)
            try:
                with atomic_path(out, overwrite=force) as tmp:
                    tmp.write_bytes(b"\x89MCAP0\r\n")
            finally:
                assert _listing(victim) == ["precious"], f"wrote into the link: {_listing(victim)}"
                assert (victim / "precious").read_text() == "mine", "a user's file changed"
                if look.exists() or "temp look-alike" in chosen:
                    assert (look / "mine").read_text() == "mine", "a user's directory removed"
            return None

        yield "links and names", read, None


def _special_file_cases(inputs: Inputs) -> Iterator[Case]:
    """Devices, FIFOs and directories where a file is read: refused, never read for ever."""
    from pushlog.apps.bench import load_suite  # noqa: PLC0415
    from pushlog.apps.pipeline import load_pipeline  # noqa: PLC0415
    from pushlog.io.maps import load_world  # noqa: PLC0415
    from pushlog.sim.configurations import load_configurations  # noqa: PLC0415

    readers: dict[str, Callable[[Path], object]] = {
        "map": load_world, "pipeline": load_pipeline, "suite": load_suite,
        "topic map": load_topic_map, "commands": lambda p: load_configurations([p], 0),
        "log": lambda p: open_log(p).close(), "library": load_library, "trials": load_trials,
        "plan": read_plan,
    }  # fmt: skip
    for special in ("/dev/zero", "/dev/urandom", "fifo", "directory", "store file fifo"):
        for load in readers.values():

            def read(special: str = special, load: Callable[[Path], object] = load) -> object:
                folder = Path(tempfile.mkdtemp(dir=inputs.work))
                if special == "fifo":
                    path = folder / "f.yaml"
                    os.mkfifo(path)
                elif special == "directory":
                    path = folder / "d.yaml"
                    path.mkdir()
                elif special == "store file fifo":
                    path = folder / "lib"
                    _copy_tree(inputs.library, path)
                    (path / "sequences.parquet").unlink()
                    os.mkfifo(path / "sequences.parquet")
                else:
                    path = Path(special)
                load(path)
                return None

            yield f"special file: {special}", read, None


def _bomb_cases(inputs: Inputs, n: int, rng: np.random.Generator) -> Iterator[Case]:
    """Small files that claim, or hold, far more than they are."""
    import struct  # noqa: PLC0415
    import zlib  # noqa: PLC0415

    import zstandard  # noqa: PLC0415
    from mcap.data_stream import RecordBuilder  # noqa: PLC0415
    from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Schema  # noqa: PLC0415

    def mcap(claim_factor: float, padding: int, content_size: bool) -> bytes:
        inner = RecordBuilder()
        Schema(id=1, name="std_msgs/msg/Float64", encoding="ros2msg",
               data=b"float64 data").write(inner)  # fmt: skip
        Channel(id=1, schema_id=1, topic="/x", message_encoding="cdr", metadata={}).write(inner)
        for k in range(3):
            Message(channel_id=1, sequence=k, log_time=k, publish_time=k,
                    data=bytes(12)).write(inner)  # fmt: skip
        raw = inner.end() + bytes(padding)
        packed = zstandard.ZstdCompressor(write_content_size=content_size).compress(raw)
        claim = max(0, min(int(len(raw) * claim_factor), 2**64 - 1))
        out = RecordBuilder()
        Header(profile="ros2", library="bomb").write(out)
        Chunk(message_start_time=0, message_end_time=2, uncompressed_size=claim,
              uncompressed_crc=zlib.crc32(raw), compression="zstd",
              data=packed).write(out)  # fmt: skip
        DataEnd(data_section_crc=0).write(out)
        Footer(summary_start=0, summary_offset_start=0, summary_crc=0).write(out)
        return b"\x89MCAP0\r\n" + out.end() + b"\x89MCAP0\r\n"

    def bag(header_len: int, chunk_claim: int) -> bytes:
        def fields(*fs: bytes) -> bytes:
            return b"".join(struct.pack("<I", len(f)) + f for f in fs)

        head = fields(b"op=\x03", b"index_pos=" + bytes(8), b"conn_count=" + bytes(4),
                      b"chunk_count=" + bytes(4))  # fmt: skip
        chunk = fields(b"op=\x05", b"compression=none", b"size=" + struct.pack("<I", chunk_claim))
        body = b"#ROSBAG V2.0\n" + struct.pack("<I", len(head)) + head + struct.pack("<I", 0)
        body += struct.pack("<I", len(chunk)) + chunk + struct.pack("<I", 0)
        return body + struct.pack("<I", header_len) + bytes(64)

    for _ in range(n):
        factor = float(rng.choice([0.01, 0.5, 1.0, 2.0, 1e3, 1e6, 1e9, 1e12]))
        padding = int(rng.choice([0, 1000, 1_000_000, 30_000_000]))
        data = mcap(factor, padding, bool(rng.integers(0, 2)))

        yield "bomb: MCAP chunk", _extracting(inputs.work / "bomb.mcap", data), None
        blob = bag(int(rng.choice([10, 1 << 20, 30 << 20, 2**31])),
                   int(rng.choice([0, 100, 1 << 30, 2**32 - 1])))  # fmt: skip
        yield "bomb: ROS 1 bag header", _extracting(inputs.work / "bomb.bag", blob), None


def _extracting(path: Path, data: bytes) -> Callable[[], object]:
    """Return a case's read: write ``data`` to ``path``, open it as a log and extract it."""

    def read() -> object:
        path.write_bytes(data)
        with open_log(path) as reader:
            extract(reader, TopicMap())
        return None

    return read


def _db3_bombs(inputs: Inputs) -> Iterator[Case]:
    """rosbag2 SQLite files with views for tables, huge cells, missing tables."""
    sample = ROOT / "datasets" / "samples" / "chair_pushes_sqlite3"
    statements = [
        ["ALTER TABLE message_definitions RENAME TO old",
         ("CREATE VIEW message_definitions AS WITH RECURSIVE r(id, topic_type, encoding, "
          "encoded_message_definition, type_description_hash) AS (SELECT 1, 'a', 'b', 'c', "
          "'d' UNION ALL SELECT id + 1, topic_type, encoding, encoded_message_definition, "
          "type_description_hash FROM r) SELECT * FROM r")],
        [("INSERT INTO message_definitions VALUES "
          "(99, 'x/msg/Y', 'ros2msg', zeroblob(50000000), '')")],
        ["ALTER TABLE topics RENAME TO old", "CREATE VIEW topics AS SELECT * FROM old"],
        ["UPDATE topics SET name = hex(zeroblob(5000000))"],
        ["DROP TABLE messages"],
    ]  # fmt: skip
    for sqls in statements:

        def read_db3(sqls: list[str] = sqls) -> object:
            import shutil  # noqa: PLC0415
            import sqlite3  # noqa: PLC0415

            folder = Path(tempfile.mkdtemp(dir=inputs.work)) / "bag"
            shutil.copytree(sample, folder)
            db = sqlite3.connect(next(folder.glob("*.db3")))
            for sql in sqls:
                db.execute(sql)
            db.commit()
            db.close()
            with open_log(folder) as reader:
                extract(reader, TopicMap())
            return None

        yield "bomb: rosbag2 SQLite", read_db3, None


_REWRITER = """
import pickle, sys
from pathlib import Path
from pushlog.io.store.library import save_library
libs = pickle.loads(Path(sys.argv[2]).read_bytes())
k = 0
for line in sys.stdin:
    k += 1
    save_library(libs[k % 2], Path(sys.argv[1]), overwrite=True)
    print("done", flush=True)
"""


def _concurrent_cases(inputs: Inputs, n: int) -> Iterator[Case]:
    """A plan made while `build-library --force` replaces its library: the recorded hash is
    the hash of the library whose steps the plan holds (a torn read otherwise)."""
    import pickle  # noqa: PLC0415
    import subprocess  # noqa: PLC0415

    from pushlog.io.store import content_hash  # noqa: PLC0415
    from pushlog.io.store.library import load_library_snapshot  # noqa: PLC0415

    for _ in range(n):

        def read() -> object:
            folder = Path(tempfile.mkdtemp(dir=inputs.work))
            first = load_library(inputs.library)
            other = dataclasses.replace(first, sequences=first.sequences[:-1])
            truth = {}
            for k, lib in enumerate((first, other)):
                save_library(lib, folder / f"quiet{k}")
                truth[content_hash(folder / f"quiet{k}")] = [s.sequence_id for s in lib.sequences]
            out = folder / "lib"
            save_library(first, out)
            (folder / "libs.pickle").write_bytes(pickle.dumps((first, other)))
            proc = subprocess.Popen(
                [sys.executable, "-c", _REWRITER, str(out), str(folder / "libs.pickle")],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            )  # fmt: skip
            assert proc.stdin is not None
            assert proc.stdout is not None
            try:
                for _ in range(20):
                    proc.stdin.write("go\n")
                    proc.stdin.flush()
                    lib, sha = load_library_snapshot(out)
                    proc.stdout.readline()
                    if [s.sequence_id for s in lib.sequences] != truth.get(sha):
                        raise AssertionError("a torn read: one library's hash, the other's steps")
            finally:
                proc.kill()
                proc.wait()
            return None

        yield "concurrent read and replace", read, None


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
    ap.add_argument("--only", default="", help="run only the kinds whose name contains this")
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
            *_full_disk_cases(inputs, n // 2, rng),
            *_link_cases(inputs, n, rng),
            *_special_file_cases(inputs),
            *_bomb_cases(inputs, n, rng),
            *_db3_bombs(inputs),
            *_concurrent_cases(inputs, max(1, n // 20)),
        ]
        cases = [c for c in cases if args.only in c[0]]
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
