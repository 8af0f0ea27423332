"""The library on disk: a directory with ``manifest.json`` and Parquet tables.

Layout (format version 2)::

    LIB/manifest.json       format_version, kind, pushlog_version, object name, object and
                            robot footprints, keyframe step, batch size, parameters
                            (thresholds …), sources (trials datasets, their logs and sha256)
    LIB/sequences.parquet   one row per sequence: id, batch, kept, reason, n, mean, m2 (3×3),
                            std, source log / configuration / trial, frames, duration
    LIB/frames.parquet      every frame of every sequence: id, frame, keyframe flag, t_rel_ns,
                            ℘O (object_in_start_*), ℘R (robot_in_object_*), command (cmd_*)
    LIB/trials.parquet      every trial's final pose, used or excluded (outlier) and why

The manifest holds every table's sha256 and its own (:mod:`pushlog.io.store`). Writes build a
temporary directory and switch it into place; an existing library is only replaced with
``overwrite``. Loading checks the format version and the digests, then the values: finite
numbers, valid footprints, positive semi-definite m2, counts and keyframes in range, so that
nothing a planner reads can be NaN, inf or out of shape.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

import numpy as np
import numpy.typing as npt

from pushlog.errors import DataError, PushlogError
from pushlog.io.atomic import atomic_path
from pushlog.io.store import (
    StoreError,
    StoreKind,
    check_finite,
    content_hash,
    described,
    features,
    read_manifest,
    read_rows,
    write_manifest,
)
from pushlog.types import OutcomeStats, Sequence, check_footprint
from pushlog.types.library import EXECUTED, RECORDED, Library, LibrarySequence, TrialOutcome

if TYPE_CHECKING:  # imported by the writers only: a library is read without it (tablecache)
    import pyarrow as pa

FORMAT_VERSION: Final = 2  # 2: checksums
KIND: Final = "pushlog library"
SEQUENCES: Final = "sequences.parquet"
FRAMES: Final = "frames.parquet"
TRIALS: Final = "trials.parquet"
_M2 = [f"m2_{a}{b}" for a in "xyt" for b in "xyt"]


class LibraryError(StoreError):
    """A library is missing, damaged, of a newer format, or empty."""


LIBRARY: Final = StoreKind(KIND, FORMAT_VERSION, LibraryError, "library", "`pushlog build-library`")


def _sequences_table(lib: Library) -> pa.Table:
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above

    rows = []
    for s in lib.sequences:
        st = s.stats
        std = st.std if st.n >= 2 else np.full(3, np.nan)
        row: dict[str, Any] = {
            "sequence_id": s.sequence_id,
            "batch": s.batch,
            "kept": s.kept,
            "reason": s.reason,
            "n": st.n,
            "mean_x": float(st.mean[0]),
            "mean_y": float(st.mean[1]),
            "mean_theta": float(st.mean[2]),
            "std_x": float(std[0]),
            "std_y": float(std[1]),
            "std_theta": float(std[2]),
            "source_log": s.source_log,
            "source_configuration": s.source_configuration,
            "source_trial": s.source_trial,
            "frames": len(s.sequence),
            "duration_s": float(s.sequence.t_ns[-1] / 1e9),
            "outliers": s.outliers,
        }
        row.update({k: float(v) for k, v in zip(_M2, st.m2.reshape(9), strict=True)})
        rows.append(row)
    return pa.Table.from_pylist(rows)


def _frames_table(lib: Library) -> pa.Table:
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above

    parts: dict[str, list[np.ndarray]] = {}

    def add(name: str, values: np.ndarray) -> None:
        parts.setdefault(name, []).append(values)

    for s in lib.sequences:
        q = s.sequence
        n = len(q)
        key = np.zeros(n, dtype=bool)
        key[q.keyframes] = True
        add("sequence_id", np.full(n, s.sequence_id, dtype=np.int32))
        add("frame", np.arange(n, dtype=np.int32))
        add("keyframe", key)
        add("t_rel_ns", q.t_ns.astype(np.int64))
        for prefix, arr in (
            ("object_in_start", q.object_in_start),
            ("robot_in_object", q.robot_in_object),
        ):
            for j, axis in enumerate(("x", "y", "theta")):
                add(f"{prefix}_{axis}", arr[:, j])
        for j, axis in enumerate(("vx", "vy", "omega")):
            add(f"cmd_{axis}", q.command[:, j])
    return pa.table({k: pa.array(np.concatenate(v)) for k, v in parts.items()})


def _trials_table(lib: Library) -> pa.Table:
    import pyarrow as pa  # noqa: PLC0415 - see TYPE_CHECKING above

    rows = [
        {
            "sequence_id": s.sequence_id,
            "log": t.log,
            "log_trial": t.log_trial,
            "final_x": t.final[0],
            "final_y": t.final[1],
            "final_theta": t.final[2],
            "used": t.used,
            "reason": t.reason,
            "origin": t.origin,
        }
        for s in lib.sequences
        for t in s.trials
    ]
    fields: list[Any] = [
        pa.field("sequence_id", pa.int64()),
        pa.field("log", pa.string()),
        pa.field("log_trial", pa.int64()),
        pa.field("final_x", pa.float64()),
        pa.field("final_y", pa.float64()),
        pa.field("final_theta", pa.float64()),
        pa.field("used", pa.bool_()),
        pa.field("reason", pa.string()),
        pa.field("origin", pa.string()),
    ]
    schema = pa.schema(fields)
    return pa.Table.from_pylist(rows, schema=schema)


def describe(lib: Library) -> dict[str, Any]:
    """Return what the manifest and the JSON export both say of a library."""
    return {
        "pushlog_version": lib.pushlog_version,
        "object": {"name": lib.object_name, "footprint": lib.object_footprint.tolist()},
        "robot": {"footprint": lib.robot_footprint.tolist()},
        "keyframe_every": lib.keyframe_every,
        "batch_size": lib.batch_size,
        "params": lib.params,
    }


def manifest(lib: Library) -> dict[str, Any]:
    """Return the manifest of a library."""
    return {
        "format_version": FORMAT_VERSION,
        "kind": KIND,
        **describe(lib),
        "sources": list(lib.sources),
        "counts": {"sequences": len(lib.sequences), "kept": len(lib.kept)},
    }


def save_library(lib: Library, out: Path, *, overwrite: bool = False) -> None:
    """Write a library directory atomically."""
    if not lib.sequences:
        raise LibraryError(f"{out}: refusing to write an empty library; ingest some trials first")
    tables = {
        SEQUENCES: described(_sequences_table(lib)),
        FRAMES: described(_frames_table(lib)),
        TRIALS: described(_trials_table(lib)),
    }
    import pyarrow.parquet as pq  # noqa: PLC0415 - see TYPE_CHECKING above

    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        for name, table in tables.items():
            pq.write_table(table, tmp / name, compression="zstd")
        write_manifest(tmp, {**manifest(lib), "features": features(tables)})


def _flag(value: object, name: str) -> bool:
    """Return a table's boolean (a string "no" would read as true through ``bool``)."""
    if not isinstance(value, bool):
        raise TypeError(f"{name} is {value!r:.40}, not true or false")
    return value


def _origin(value: object) -> str:
    """Return a trial's origin (a library without the column holds recordings only)."""
    if value is None:
        return RECORDED
    if value not in (RECORDED, EXECUTED):
        raise TypeError(f"origin is {value!r:.40}, not {RECORDED!r} or {EXECUTED!r}")
    return str(value)


def _outcomes(trials: list[dict[str, Any]]) -> dict[int, list[TrialOutcome]]:
    """Return every trial's outcome, by sequence id, in table order."""
    by_seq: dict[int, list[TrialOutcome]] = {}
    for t in trials:
        by_seq.setdefault(int(t["sequence_id"]), []).append(
            TrialOutcome(
                t["log"],
                int(t["log_trial"]),
                (t["final_x"], t["final_y"], t["final_theta"]),
                _flag(t["used"], "used"),
                t["reason"],
                _origin(t.get("origin")),
            )
        )
    return by_seq


def _library_sequence(
    r: dict[str, Any],
    frames: dict[str, list[Any]],
    sel: npt.NDArray[np.int64],
    outcomes: tuple[TrialOutcome, ...],
) -> LibrarySequence:
    """Rebuild one sequence from its row of the sequences table and its frames (``sel``)."""

    def col(name: str) -> np.ndarray:
        out: np.ndarray = np.asarray(frames[name])[sel]
        return out

    def pose(prefix: str) -> np.ndarray:
        return np.column_stack([col(f"{prefix}_x"), col(f"{prefix}_y"), col(f"{prefix}_theta")])

    seq = Sequence(
        sequence_id=int(r["sequence_id"]),
        t_ns=col("t_rel_ns").astype(np.int64),
        robot_in_object=pose("robot_in_object"),
        object_in_start=pose("object_in_start"),
        command=np.column_stack([col("cmd_vx"), col("cmd_vy"), col("cmd_omega")]),
        keyframes=np.flatnonzero(col("keyframe")),
    )
    stats = OutcomeStats(
        int(r["n"]),
        np.array([r["mean_x"], r["mean_y"], r["mean_theta"]]),
        np.array([r[m] for m in _M2]).reshape(3, 3),
    )
    return LibrarySequence(
        seq,
        stats,
        _flag(r["kept"], "kept"),
        str(r["reason"]),
        int(r["batch"]),
        str(r["source_log"]),
        int(r["source_configuration"]),
        int(r["source_trial"]),
        outcomes,
    )


def load_library(path: Path) -> Library:
    """Read a library written by :func:`save_library`.

    Raises:
        LibraryError: if it is missing, damaged, or of a newer format version.
    """
    fix = f"rebuild it with `pushlog build-library TRIALS --out {path} --force`"
    doc = read_manifest(path, LIBRARY, fix)
    seqs = read_rows(path, SEQUENCES, doc, LIBRARY, fix, "rows")
    frames = read_rows(path, FRAMES, doc, LIBRARY, fix, "columns")
    trials = read_rows(path, TRIALS, doc, LIBRARY, fix, "rows")
    try:
        return _library(path, doc, (seqs, frames, trials), fix)
    except LibraryError:
        raise
    except (KeyError, TypeError, ValueError, OverflowError, DataError, PushlogError) as err:
        raise LibraryError(f"{path}: damaged library ({type(err).__name__}: {err}); {fix}") from err


SNAPSHOT_TRIES = 5


def load_library_snapshot(path: Path) -> tuple[Library, str]:
    """Read a library and return it with the content hash of exactly what was read.

    A writer may replace the library (``build-library --force``) while it is read: the
    hash is taken before and after the read, and the read is repeated until both agree,
    so that the hash a plan records is the hash of the library it was made with.

    Raises:
        LibraryError: as :func:`load_library`, or if it changed on every try.
    """

    def identity() -> str:
        try:
            return content_hash(path) if path.is_dir() else ""
        except (OSError, PushlogError):
            return ""  # missing or unreadable: load_library says which

    for _ in range(SNAPSHOT_TRIES):
        before = identity()
        try:
            lib = load_library(path)
        except LibraryError:
            if identity() != before:
                continue  # a torn read of a library being replaced: read it again
            raise
        if identity() == before:
            return lib, before
    raise LibraryError(
        f"{path}: the library changed on each of {SNAPSHOT_TRIES} reads (another pushlog is "
        "replacing it again and again); wait for that writer to finish and run this again"
    )


def _library(
    path: Path,
    doc: dict[str, Any],
    tables: tuple[list[dict[str, Any]], dict[str, list[Any]], list[dict[str, Any]]],
    fix: str,
) -> Library:
    """Build the library from its verified manifest and tables, checking every value."""
    seqs, frames, trials = tables
    footprint = check_footprint("the object", doc["object"]["footprint"])
    robot = check_footprint("the robot", doc["robot"]["footprint"])
    name = doc["object"]["name"]
    every, batch = _count(doc, "keyframe_every"), _count(doc, "batch_size")
    if not isinstance(name, str) or not isinstance(doc.get("sources", []), list):
        raise TypeError("object name or sources of the wrong type")
    for column in FRAMES_NUMERIC:
        check_finite(path / FRAMES, f"column {column}", frames[column], LibraryError, fix)
    sid = np.asarray(frames["sequence_id"], dtype=np.int64)
    outcomes = _outcomes(trials)
    out = []
    for r in seqs:
        k = int(r["sequence_id"])
        sel = np.flatnonzero(sid == k)
        if sel.size != r["frames"]:
            raise LibraryError(
                f"{path}: sequence {k} has {sel.size} frames, {SEQUENCES} says {r['frames']}; {fix}"
            )
        out.append(_library_sequence(r, frames, sel, tuple(outcomes.get(k, []))))
        _check_m2(path, out[-1], fix)
    return Library(
        name,
        footprint,
        robot,
        every,
        batch,
        tuple(out),
        doc.get("params") or {},
        tuple(doc.get("sources") or ()),
        str(doc.get("pushlog_version")),
    )


FRAMES_NUMERIC: Final = (
    "t_rel_ns",
    *(f"{p}_{a}" for p in ("robot_in_object", "object_in_start") for a in ("x", "y", "theta")),
    "cmd_vx",
    "cmd_vy",
    "cmd_omega",
)


def _count(doc: dict[str, Any], key: str) -> int:
    """Return a manifest's positive integer ``key`` (JSON gives floats, bools, strings too)."""
    v = doc[key]
    if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 1_000_000:
        raise ValueError(f"{key} {v!r} is not an integer from 1 to 1000000")
    return v


def _check_m2(path: Path, s: LibrarySequence, fix: str) -> None:
    """Fail unless a sequence's m2 is symmetric positive semi-definite and its count >= 1.

    Welford's m2 is a sum of outer products: symmetric and PSD up to rounding, so anything
    beyond a relative 1e-9 is damage, and a planner would invert it.
    """
    m2, n = s.stats.m2, s.stats.n
    scale = max(1.0, float(np.abs(m2).max()))
    tol = 1e-9 * scale
    if n < 1 or np.abs(m2 - m2.T).max() > tol or np.linalg.eigvalsh(m2).min() < -tol:
        raise LibraryError(
            f"{path}: sequence {s.sequence_id} has a count of {n} or an m2 that is not "
            f"positive semi-definite; {fix}"
        )


def require_kept(lib: Library, where: Path | str) -> None:
    """Fail clearly on an empty library or one without a reliable sequence.

    Raises:
        LibraryError: naming the library and the fix.
    """
    if not lib.sequences:
        raise LibraryError(
            f"{where}: the library is empty; build it from trials with `pushlog build-library`"
        )
    if not lib.kept:
        raise LibraryError(
            f"{where}: none of the library's {len(lib.sequences)} sequences passed the reliability "
            "filter; record more trials or rebuild with larger --max-std-xy/--max-std-theta"
        )
