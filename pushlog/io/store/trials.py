"""The trials dataset on disk: ``frames.parquet``, ``trials.parquet``, ``manifest.json``.

``frames.parquet``: one row per frame of every kept trial — ``log``, ``trial`` (dataset
index), ``log_trial``, ``configuration``, ``frame``, ``t_ns``, ``t_rel_ns``, world poses
``robot_{x,y,theta}``, ``object_{x,y,theta}``, relative poses
``robot_in_object_{x,y,theta}`` (℘R), ``object_in_start_{x,y,theta}`` (℘O), and the command
``cmd_{vx,vy,omega}``. ``trials.parquet``: one row per trial, kept or dropped, with its
reason. ``manifest.json``: format version, pushlog version, parameters, the topic map, the
source logs with their sha256, the object's footprints and keyframe step, counts, and the
sha256 of both tables and of itself (format version 2), verified on load before any value is
read; the values are then checked finite.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any, Final

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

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
    read_table,
    write_manifest,
)
from pushlog.stages.segment import ABORTED
from pushlog.types import check_footprint
from pushlog.types.library import EXECUTED, RECORDED
from pushlog.types.trials import DroppedTrial, LogRecord, ObjectInfo, TrialFrames, TrialsDataset

FORMAT_VERSION: Final = 2  # 2: checksums
FRAMES: Final = "frames.parquet"
TRIALS: Final = "trials.parquet"
KIND: Final = "pushlog trials"

_POSE_COLUMNS = {
    "robot": "robot_in_map",
    "object": "object_in_map",
    "robot_in_object": "robot_in_object",
    "object_in_start": "object_in_start",
}


class TrialsError(StoreError):
    """A trials dataset is missing, damaged or of a newer format."""


TRIALS_STORE: Final = StoreKind(
    KIND, FORMAT_VERSION, TrialsError, "trials dataset", "`pushlog ingest`"
)


def _frames_table(ds: TrialsDataset) -> pa.Table:
    cols: dict[str, list[Any]] = {
        k: [] for k in ("log", "trial", "log_trial", "configuration", "frame", "t_ns", "t_rel_ns")
    }
    arrays: dict[str, list[np.ndarray]] = {k: [] for k in [*_POSE_COLUMNS, "cmd"]}
    for i, (t, c) in enumerate(zip(ds.trials, ds.configurations, strict=True)):
        n = len(t)
        cols["log"].extend([t.log] * n)
        cols["trial"].append(np.full(n, i, dtype=np.int32))
        cols["log_trial"].append(np.full(n, t.log_trial, dtype=np.int32))
        cols["configuration"].append(np.full(n, c, dtype=np.int32))
        cols["frame"].append(np.arange(n, dtype=np.int32))
        cols["t_ns"].append(t.t_ns)
        cols["t_rel_ns"].append(t.t_ns - t.t_ns[0])
        for prefix, attr in _POSE_COLUMNS.items():
            arrays[prefix].append(getattr(t, attr))
        arrays["cmd"].append(t.command)
    data: dict[str, Any] = {"log": pa.array(cols["log"], pa.string()).dictionary_encode()}
    empty_i = np.zeros(0, dtype=np.int32)
    for k in ("trial", "log_trial", "configuration", "frame"):
        data[k] = np.concatenate(cols[k]) if cols[k] else empty_i
    for k in ("t_ns", "t_rel_ns"):
        data[k] = np.concatenate(cols[k]).astype(np.int64) if cols[k] else np.zeros(0, np.int64)
    for prefix in _POSE_COLUMNS:
        a = np.concatenate(arrays[prefix]) if arrays[prefix] else np.zeros((0, 3))
        for j, axis in enumerate(("x", "y", "theta")):
            data[f"{prefix}_{axis}"] = a[:, j]
    cmd = np.concatenate(arrays["cmd"]) if arrays["cmd"] else np.zeros((0, 3))
    for j, axis in enumerate(("vx", "vy", "omega")):
        data[f"cmd_{axis}"] = cmd[:, j]
    return pa.table(data)


# the trials table: one row per kept trial (trial ≥ 0) and per dropped one (trial -1)
_TRIALS_FIELDS: list[Any] = [
    pa.field("trial", pa.int32()),
    pa.field("log", pa.string()),
    pa.field("log_trial", pa.int32()),
    pa.field("configuration", pa.int32()),
    pa.field("source_configuration", pa.int32()),
    pa.field("grouping", pa.string()),
    pa.field("status", pa.string()),
    pa.field("reason", pa.string()),
    pa.field("start_ns", pa.int64()),
    pa.field("end_ns", pa.int64()),
    pa.field("frames", pa.int32()),
    pa.field("final_x", pa.float64()),
    pa.field("final_y", pa.float64()),
    pa.field("final_theta", pa.float64()),
    pa.field("origin", pa.string()),
    pa.field("sequence_id", pa.int32()),
    pa.field("library", pa.string()),
]
_TRIALS_SCHEMA = pa.schema(_TRIALS_FIELDS)


def _trials_table(ds: TrialsDataset) -> pa.Table:
    rows: list[dict[str, Any]] = []
    for i, (t, c) in enumerate(zip(ds.trials, ds.configurations, strict=True)):
        rows.append(
            {
                "trial": i,
                "log": t.log,
                "log_trial": t.log_trial,
                "configuration": c,
                "source_configuration": t.source_configuration,
                "grouping": "events" if t.from_events else "clustered",
                "status": "kept",
                "reason": "",
                "start_ns": int(t.t_ns[0]),
                "end_ns": int(t.t_ns[-1]),
                "frames": len(t),
                "final_x": float(t.final[0]),
                "final_y": float(t.final[1]),
                "final_theta": float(t.final[2]),
                "origin": t.origin,
                "sequence_id": t.sequence_id,
                "library": t.library,
            }
        )
    rows.extend(
        {
            "trial": -1,
            "log": d.log,
            "log_trial": d.log_trial,
            "configuration": -1,
            "source_configuration": d.source_configuration,
            "grouping": "",
            "status": "dropped",
            "reason": d.reason,
            "start_ns": d.start_ns,
            "end_ns": d.end_ns,
            "frames": 0,
            "final_x": float("nan"),
            "final_y": float("nan"),
            "final_theta": float("nan"),
            "origin": "",
            "sequence_id": -1,
            "library": "",
        }
        for d in ds.dropped
    )
    return pa.Table.from_pylist(rows, schema=_TRIALS_SCHEMA)


def counts(ds: TrialsDataset) -> dict[str, Any]:
    """Return kept and dropped counts, the dropped ones by reason."""
    by_reason: dict[str, int] = {}
    for d in ds.dropped:
        # "trial aborted: <the recorder's detail>" counts under one key, the segmenter's own
        key = ABORTED if d.reason.startswith(f"{ABORTED}:") else d.reason
        by_reason[key] = by_reason.get(key, 0) + 1
    executed: dict[str, dict[str, int]] = {}
    for t in ds.trials:
        if t.origin == EXECUTED:
            e = executed.setdefault(t.library, {"attributed": 0, "off_sequence": 0})
            e["attributed" if t.sequence_id >= 0 else "off_sequence"] += 1
    return {
        "kept": len(ds.trials),
        "dropped": len(ds.dropped),
        "dropped_by_reason": dict(sorted(by_reason.items())),
        "configurations": len(set(ds.configurations)),
        "executed": executed,
    }


def manifest(ds: TrialsDataset) -> dict[str, Any]:
    """Return the manifest of a dataset."""
    return {
        "format_version": FORMAT_VERSION,
        "kind": KIND,
        "pushlog_version": ds.pushlog_version,
        "params": ds.params,
        "object": asdict(ds.obj) if ds.obj else None,
        "logs": [asdict(r) for r in ds.logs],
        "counts": counts(ds),
    }


def _rate(ds: TrialsDataset) -> float | None:
    """Return the frames' rate (Hz) from the ingest parameters, for the dataset card."""
    ingest = ds.params.get("ingest")
    resample = ingest.get("resample") if isinstance(ingest, dict) else None
    rate = resample.get("rate_hz") if isinstance(resample, dict) else None
    return float(rate) if isinstance(rate, int | float) else None


def save_trials(ds: TrialsDataset, out: Path, *, overwrite: bool = False) -> None:
    """Write a trials dataset directory atomically (refuses an existing one unless told)."""
    tables = {FRAMES: described(_frames_table(ds)), TRIALS: described(_trials_table(ds))}
    with atomic_path(out, overwrite=overwrite) as tmp:
        tmp.mkdir()
        for name, table in tables.items():
            pq.write_table(table, tmp / name, compression="zstd")
        card = {"features": features(tables), "rate_hz": _rate(ds)}
        write_manifest(tmp, {**manifest(ds), **card})


def load_trials(path: Path) -> TrialsDataset:
    """Read a trials dataset written by :func:`save_trials`.

    Raises:
        TrialsError: if it is missing, damaged, or of a newer format version.
    """
    fix = f"re-run `pushlog ingest ... --out {path}`"
    doc = read_manifest(path, TRIALS_STORE, fix)
    frames = read_table(path, FRAMES, doc, TRIALS_STORE, fix).to_pydict()
    trials = read_table(path, TRIALS, doc, TRIALS_STORE, fix).to_pylist()
    try:
        return _dataset(path, doc, frames, trials, fix)
    except TrialsError:
        raise
    except (KeyError, TypeError, ValueError, OverflowError, DataError, PushlogError) as err:
        raise TrialsError(
            f"{path}: damaged trials dataset ({type(err).__name__}: {err}); {fix}"
        ) from err


def _origin(row: dict[str, Any]) -> dict[str, Any]:
    """Return a kept trial's origin fields (a dataset without them holds recordings)."""
    origin = row.get("origin") or RECORDED
    if origin not in (RECORDED, EXECUTED):
        raise TypeError(f"origin is {origin!r:.40}, not {RECORDED!r} or {EXECUTED!r}")
    seq = row.get("sequence_id")
    return {
        "origin": origin,
        "sequence_id": -1 if seq is None else int(seq),
        "library": str(row.get("library") or ""),
    }


def _dataset(
    path: Path,
    doc: dict[str, Any],
    frames: dict[str, list[Any]],
    trials: list[dict[str, Any]],
    fix: str,
) -> TrialsDataset:
    """Build the dataset from its verified manifest and tables, checking the values."""
    for column, values in frames.items():
        if column.endswith(("_x", "_y", "_theta", "_ns")) or column.startswith("cmd_"):
            check_finite(path / FRAMES, f"column {column}", values, TrialsError, fix)
    ds = TrialsDataset(
        pushlog_version=str(doc.get("pushlog_version")),
        params=doc.get("params") or {},
        source=str(path),
        source_sha256=content_hash(path),
    )
    ds.obj = _object_info(path, doc, fix)
    ds.logs = [LogRecord(**r) for r in doc.get("logs", [])]
    kept = sorted((r for r in trials if r["status"] == "kept"), key=lambda r: r["trial"])
    ds.trials = _kept_trials(path, frames, kept, fix)
    ds.configurations = [int(r["configuration"]) for r in kept]
    ds.dropped = [
        DroppedTrial(
            r["log"], r["log_trial"], r["source_configuration"], r["reason"], r["start_ns"],
            r["end_ns"],
        )
        for r in trials
        if r["status"] == "dropped"
    ]  # fmt: skip
    return ds


def _kept_trials(
    path: Path, frames: dict[str, list[Any]], kept: list[dict[str, Any]], fix: str
) -> list[TrialFrames]:
    """Return the kept trials' frames, each trial's rows as many as its table row says."""
    out: list[TrialFrames] = []
    trial_col = np.asarray(frames["trial"], dtype=np.int64)
    order = np.argsort(trial_col, kind="stable")
    bounds = np.searchsorted(trial_col[order], np.arange(len(kept) + 1))

    def col(name: str) -> np.ndarray:
        return np.asarray(frames[name])[order]

    poses = {
        p: np.column_stack([col(f"{p}_x"), col(f"{p}_y"), col(f"{p}_theta")]) for p in _POSE_COLUMNS
    }
    cmd = np.column_stack([col("cmd_vx"), col("cmd_vy"), col("cmd_omega")])
    t_ns = col("t_ns").astype(np.int64)
    for k, r in enumerate(kept):
        sl = slice(int(bounds[k]), int(bounds[k + 1]))
        if sl.stop - sl.start != r["frames"]:
            raise TrialsError(
                f"{path}: trial {k} has {sl.stop - sl.start} frames, the trials table says "
                f"{r['frames']}; {fix}"
            )
        out.append(
            TrialFrames(
                log=r["log"],
                log_trial=r["log_trial"],
                source_configuration=r["source_configuration"],
                from_events=r["grouping"] == "events",
                t_ns=t_ns[sl],
                robot_in_map=poses["robot"][sl],
                object_in_map=poses["object"][sl],
                command=cmd[sl],
                robot_in_object=poses["robot_in_object"][sl],
                object_in_start=poses["object_in_start"][sl],
                **_origin(r),
            )
        )
    return out


def _object_info(path: Path, doc: dict[str, Any], fix: str) -> ObjectInfo | None:
    """Return the manifest's object record with its footprints and counts checked."""
    obj = ObjectInfo(**doc["object"]) if doc.get("object") else None
    if obj is not None:
        check_footprint(f"{path}: the object", obj.object_footprint)
        check_footprint(f"{path}: the robot", obj.robot_footprint)
        for key in ("keyframe_every", "batch_size"):
            v = getattr(obj, key)
            if not isinstance(v, int) or isinstance(v, bool) or not 1 <= v <= 1_000_000:
                raise TrialsError(f"{path}: {key} {v!r} is not an integer from 1 to 1000000; {fix}")
    return obj
