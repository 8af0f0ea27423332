"""``pushlog ingest``: logs in, a trials dataset out (DESIGN.md "Sequences").

For each log, one at a time (memory holds one log's poses and the frames of its pushes):
extract the roles through the topic map → resample onto the grid → segment pushes (by
events when present, else from the data) → cut each push into relative frames. Then group
the pushes into configurations (events, or clustering) across all logs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pushlog
from pushlog.io.extract import extract
from pushlog.io.reader import open_log
from pushlog.io.topicmap import TopicMap
from pushlog.stages.segment import SegmentParams, segment
from pushlog.stages.timeline import ResampleParams, resample
from pushlog.stages.trials import ClusterParams, TrialFrames, cluster, push_frames


@dataclass(frozen=True, slots=True)
class IngestParams:
    """Everything that shapes a trials dataset; stored in its manifest."""

    resample: ResampleParams = field(default_factory=ResampleParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    cluster: ClusterParams = field(default_factory=ClusterParams)


@dataclass(frozen=True, slots=True)
class DroppedTrial:
    """A push or trial that was not kept, with its reason."""

    log: str
    log_trial: int
    source_configuration: int
    reason: str
    start_ns: int
    end_ns: int


@dataclass(frozen=True, slots=True)
class LogRecord:
    """Provenance of one source log."""

    path: str
    sha256: str
    format: str
    messages: int
    pushes: int
    dropped: int
    grouping: str


@dataclass
class ObjectInfo:
    """What the library needs to know of the object and the robot."""

    name: str
    object_footprint: list[list[float]]
    robot_footprint: list[list[float]]
    keyframe_every: int
    batch_size: int
    source: str


@dataclass
class TrialsDataset:
    """Kept trials (in dataset order) with their configurations, dropped ones, provenance."""

    trials: list[TrialFrames] = field(default_factory=list)
    configurations: list[int] = field(default_factory=list)
    dropped: list[DroppedTrial] = field(default_factory=list)
    logs: list[LogRecord] = field(default_factory=list)
    obj: ObjectInfo | None = None
    params: dict[str, object] = field(default_factory=dict)
    pushlog_version: str = pushlog.__version__
    source: str = ""  # where it was loaded from, and the sha256 of its files
    source_sha256: str = ""


def content_hash(path: Path) -> str:
    """Return the sha256 of a file, or of a directory's files (names and bytes, sorted)."""
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for f in files:
        if path.is_dir():
            h.update(str(f.relative_to(path)).encode())
        with f.open("rb") as fh:
            while block := fh.read(1 << 20):
                h.update(block)
    return h.hexdigest()


def object_info(metadata: dict[str, dict[str, str]], object_name: str, source: str) -> ObjectInfo:
    """Return footprints and keyframe step from a recorder log's metadata, else the model."""
    from pushlog.sim.models import OBJECTS, ROBOT  # noqa: PLC0415 - pure data, no pybullet

    rec = metadata.get("pushlog.record")
    if rec and "object_footprint" in rec:
        configs = json.loads(rec.get("configurations", "[]"))
        return ObjectInfo(
            object_name,
            json.loads(rec["object_footprint"]),
            json.loads(rec["robot_footprint"]),
            int(rec.get("keyframe_every", 10)),
            len(configs) or 7,
            f"metadata of {source}",
        )
    model = OBJECTS.get(object_name)
    robot = [list(p) for p in ROBOT.footprint]
    if model is None:
        return ObjectInfo(object_name, [], robot, 10, 7, "unknown object: no footprint")
    return ObjectInfo(
        object_name,
        [list(p) for p in model.footprint],
        robot,
        model.keyframe_every,
        7,
        f"built-in model {object_name!r}",
    )


ProgressFn = Callable[[str, int, int], None]


def ingest(
    paths: Sequence[Path],
    topic_map: TopicMap,
    params: IngestParams,
    progress: ProgressFn | None = None,
) -> TrialsDataset:
    """Ingest logs into a trials dataset (see the module docstring)."""
    ds = TrialsDataset()
    keys: list[tuple[str, int] | None] = []  # (log, configuration) from events, None to cluster
    for k, path in enumerate(paths):
        with open_log(path) as reader:
            ex = extract(reader, topic_map)
            fmt, messages, metadata = reader.format, reader.message_count, reader.metadata
        if ds.obj is None:
            ds.obj = object_info(metadata, topic_map.object_name, str(path))
        tl = resample(ex, params.resample)
        pushes, dropped = segment(tl, ex.events, params.segment)
        name = str(path)
        for i, push in enumerate(pushes):
            trial = push_frames(name, tl, push, i)
            ds.trials.append(trial)
            keys.append((name, push.configuration) if push.from_events else None)
        for i, d in enumerate(dropped):
            ds.dropped.append(
                DroppedTrial(
                    name,
                    d.trial if d.trial >= 0 else len(pushes) + i,
                    d.configuration,
                    d.reason,
                    int(tl.t_ns[d.start]),
                    int(tl.t_ns[d.end]),
                )
            )
        grouping = "events" if any(p.from_events for p in pushes) else "clustered"
        ds.logs.append(
            LogRecord(name, content_hash(path), fmt, messages, len(pushes), len(dropped), grouping)
        )
        if progress is not None:
            progress(name, k + 1, len(paths))
    ds.configurations = _configurations(ds.trials, keys, params.cluster)
    return ds


def _configurations(
    trials: list[TrialFrames], keys: list[tuple[str, int] | None], p: ClusterParams
) -> list[int]:
    """Number configurations 0, 1, … in order of first appearance across all logs."""
    free = [t for t, key in zip(trials, keys, strict=True) if key is None]
    labels = iter(cluster(free, p))
    raw = [key if key is not None else ("", "cluster", next(labels)) for key in keys]
    ids: dict[object, int] = {}
    return [ids.setdefault(r, len(ids)) for r in raw]
