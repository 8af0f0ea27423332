"""``pushlog ingest``: logs in, a trials dataset out (docs/method.md, "Sequences").

For each log, one at a time (memory holds one log's poses and the frames of its pushes):
extract the roles through the topic map → resample onto the grid → segment pushes (by
events when present, else from the data) → cut each push into relative frames. Then group
the pushes into configurations (events, or clustering) across all logs.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pushlog.errors import ConfigError, SchemaError
from pushlog.geometry import se2
from pushlog.io.detect import topic_map_of
from pushlog.io.extract import extract
from pushlog.io.reader import LogReader, open_log
from pushlog.io.store import content_hash
from pushlog.io.topicmap import TopicMap
from pushlog.parallel import Executor, LocalExecutor, Task
from pushlog.stages.params import ResampleParams
from pushlog.stages.registration import heading_spikes, register_clouds, registrar_for
from pushlog.stages.segment import SegmentParams, segment
from pushlog.stages.timeline import resample
from pushlog.stages.trials import ClusterParams, cluster, push_frames
from pushlog.types import PoseTrack
from pushlog.types.library import EXECUTED
from pushlog.types.log import CloudFrames, ExtractedLog
from pushlog.types.trials import (
    DroppedTrial,
    FloatArray,
    LogRecord,
    ObjectInfo,
    TrialFrames,
    TrialsDataset,
)


@dataclass(frozen=True, slots=True)
class IngestParams:
    """Everything that shapes a trials dataset; stored in its manifest."""

    resample: ResampleParams = field(default_factory=ResampleParams)
    segment: SegmentParams = field(default_factory=SegmentParams)
    cluster: ClusterParams = field(default_factory=ClusterParams)


def object_info(metadata: dict[str, dict[str, str]], object_name: str, source: str) -> ObjectInfo:
    """Return footprints and keyframe step from a recorder log's metadata, else the model."""
    from pushlog.models import OBJECTS, ROBOT  # noqa: PLC0415 - pure data, no pybullet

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

GroupKey = tuple[str, int] | None  # (configuration set, configuration) from events, or cluster


@dataclass
class LogPart:
    """What one log contributes to a trials dataset (one ingest task's result)."""

    trials: list[TrialFrames]
    keys: list[GroupKey]
    dropped: list[DroppedTrial]
    record: LogRecord
    obj: ObjectInfo


def configuration_set(metadata: dict[str, dict[str, str]], name: str) -> str:
    """Return the identity under which a log's event configurations are grouped.

    Sessions of ``pushlog record --sessions N`` draw the same configurations (their object
    and configurations metadata are equal), so their trials of configuration i are trials
    of one push and group together; any other log's configurations are its own.
    """
    rec = metadata.get("pushlog.record", {})
    if "configurations" in rec:
        params = json.loads(rec.get("params", "{}"))
        ident = json.dumps([params.get("object_name"), rec["configurations"]])
        return "configurations:" + hashlib.sha256(ident.encode()).hexdigest()[:16]
    return name


@dataclass(frozen=True, slots=True)
class ExecutionSource:
    """What an execution log says of the library it used (metadata ``pushlog.execute``)."""

    library_id: str
    sequence_starts: dict[int, FloatArray]


def execution_source(metadata: dict[str, dict[str, str]], path: str) -> ExecutionSource | None:
    """Return the library an execution log used, or None for a log that is not an execution.

    Raises:
        SchemaError: if the execution's metadata does not say which library it used.
    """
    rec = metadata.get("pushlog.execute")
    if rec is None:
        return None
    fix = "re-run the execution with this pushlog version (its log names its library)"
    try:
        starts = json.loads(rec["sequence_starts"])
        library_id = rec["library_id"]
        parsed = {int(k): np.array(v, dtype=np.float64).reshape(3) for k, v in starts.items()}
    except (KeyError, TypeError, ValueError, AttributeError) as err:
        raise SchemaError(
            path, f"execution metadata without its library ({type(err).__name__}: {err})", fix
        ) from err
    if not all(np.isfinite(v).all() for v in parsed.values()):
        raise SchemaError(path, "execution metadata has a non-finite sequence start", fix)
    return ExecutionSource(str(library_id), parsed)


def attribute_executed(
    trials: list[TrialFrames], keys: list[GroupKey], src: ExecutionSource, p: ClusterParams
) -> tuple[list[TrialFrames], list[GroupKey], int]:
    """Attribute an execution's pushes to the sequences they replayed.

    A push whose start ℘R₁ is within the clustering tolerances (``p.position``,
    ``p.heading``) of its sequence's recorded start is a trial of it: it is grouped with
    the other executions' pushes of that sequence under the library's id. One that started
    farther away is not (the robot pushed elsewhere on the object): it is kept as a push of
    its own configuration, grouped by clustering, and counted. Returns the trials, their
    group keys and that count.
    """
    out: list[TrialFrames] = []
    out_keys: list[GroupKey] = []
    off = 0
    for t, key in zip(trials, keys, strict=True):
        rec = src.sequence_starts.get(t.source_configuration)
        start = t.robot_in_object[0]
        near = rec is not None and (
            float(np.hypot(*(start[:2] - rec[:2]))) <= p.position
            and abs(float(se2.wrap(start[2] - rec[2]))) <= p.heading
        )
        if key is not None and near:
            seq = t.source_configuration
            out.append(replace(t, origin=EXECUTED, sequence_id=seq, library=src.library_id))
            out_keys.append((f"execution:{src.library_id}", seq))
        else:
            off += 1
            out.append(replace(t, origin=EXECUTED, library=src.library_id))
            out_keys.append(None)
    return out, out_keys, off


def register_object(
    path: str, frames: CloudFrames, topic_map: TopicMap
) -> tuple[PoseTrack, dict[str, int]]:
    """Register a log's depth clouds into object poses; return them and what gave none.

    Raises:
        SchemaError: if no cloud fits the object's model.
        ConfigError: if the object has no model.
    """
    src = topic_map.object.cloud
    assert src is not None
    registrar = registrar_for(src.model, topic_map.object_name, src.registration, path)
    ct = register_clouds(frames, registrar, src.prior_max_age_s)
    dropped = {"object": ct.lost, "object_clouds_unfit": ct.unfit}
    if ct.t_ns.size == 0:
        raise SchemaError(
            path,
            f"none of the {len(frames)} clouds on {src.topic!r} fits the "
            f"{topic_map.object_name!r} model ({ct.lost} without a transform into "
            f"{topic_map.frame!r})",
            "check object.cloud.model (metres, object frame, z up), min_z, and that the "
            "object is in the camera's view",
        )
    t, v = ct.t_ns, ct.poses
    spikes = heading_spikes(v, max_deg=src.despike_deg) if src.despike_deg > 0 else None
    if spikes is not None and spikes.any():
        dropped["object_heading_spikes"] = int(spikes.sum())
        t, v = t[~spikes], v[~spikes]
    return PoseTrack(topic_map.frame, topic_map.object_name, t, v), dropped


def extract_log(reader: LogReader, topic_map: TopicMap) -> ExtractedLog:
    """Extract a log's roles (``io.extract``) and register its depth clouds, if any."""
    ex = extract(reader, topic_map)
    if ex.clouds is None:
        return ex
    obj, dropped = register_object(str(reader.path), ex.clouds, topic_map)
    return replace(ex, object=obj, clouds=None, dropped_samples={**ex.dropped_samples, **dropped})


def ingest_log(path: Path, topic_map: TopicMap, params: IngestParams) -> LogPart:
    """Extract, resample, segment and cut one log (a pure function of the file)."""
    with open_log(path) as reader:
        topic_map, detected = topic_map_of(topic_map, reader)
        ex = extract_log(reader, topic_map)
        fmt, messages, metadata = reader.format, reader.message_count, reader.metadata
    obj = object_info(metadata, topic_map.object_name, str(path))
    tl = resample(ex, params.resample, topic_map.tracker)
    pushes, dropped_pushes = segment(tl, ex.events, params.segment)
    name = str(path)
    group = configuration_set(metadata, name)
    trials = [push_frames(name, tl, push, i) for i, push in enumerate(pushes)]
    keys: list[GroupKey] = [
        (group, push.configuration) if push.from_events else None for push in pushes
    ]
    executed = execution_source(metadata, name)
    off = 0
    if executed is not None:
        trials, keys, off = attribute_executed(trials, keys, executed, params.cluster)
    dropped = [
        DroppedTrial(
            name,
            d.trial if d.trial >= 0 else len(pushes) + i,
            d.configuration,
            d.reason,
            int(tl.t_ns[d.start]),
            int(tl.t_ns[d.end]),
        )
        for i, d in enumerate(dropped_pushes)
    ]
    grouping = "events" if any(p.from_events for p in pushes) else "clustered"
    if executed is not None:
        grouping = "executed"
    record = LogRecord(
        name,
        content_hash(path),
        fmt,
        messages,
        len(pushes),
        len(dropped),
        grouping,
        executed.library_id if executed else "",
        off,
        detected.describe() if detected else "",
    )
    return LogPart(trials, keys, dropped, record, obj)


def _ingest_task(ctx: tuple[TopicMap, IngestParams], path: str) -> LogPart:
    return ingest_log(Path(path), ctx[0], ctx[1])


def merge_parts(parts: Sequence[LogPart], params: IngestParams) -> TrialsDataset:
    """Concatenate the logs' parts in order and group the pushes into configurations."""
    ds = TrialsDataset()
    keys: list[GroupKey] = []
    for part in parts:
        if ds.obj is None:
            ds.obj = part.obj
        elif part.obj.name != ds.obj.name:
            raise ConfigError(
                part.record.path,
                f"a log of the {part.obj.name!r} after logs of the {ds.obj.name!r} "
                f"(first: {ds.logs[0].path})",
                "ingest each object's logs into its own trials dataset",
            )
        ds.trials.extend(part.trials)
        keys.extend(part.keys)
        ds.dropped.extend(part.dropped)
        ds.logs.append(part.record)
    ds.configurations = _configurations(ds.trials, keys, params.cluster)
    return ds


def ingest(
    paths: Sequence[Path],
    topic_map: TopicMap,
    params: IngestParams,
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> TrialsDataset:
    """Ingest logs into a trials dataset (see the module docstring).

    One task per log on ``executor`` (default: this process, one log in memory at a time);
    the parts are merged once, in the order of ``paths``.
    """
    tasks = [Task(f"log{k}:{p}", (str(p),)) for k, p in enumerate(paths)]
    done = [0]

    def one_done(key: str, _part: object) -> None:
        done[0] += 1
        if progress is not None:
            progress(key.split(":", 1)[1], done[0], len(paths))

    with (executor or LocalExecutor(1)).bind((topic_map, params)) as pool:
        res = pool.map(_ingest_task, tasks, on_done=one_done)
    return merge_parts([res[t.key] for t in tasks], params)


def _configurations(trials: list[TrialFrames], keys: list[GroupKey], p: ClusterParams) -> list[int]:
    """Number configurations 0, 1, … in order of first appearance across all logs."""
    free = [t for t, key in zip(trials, keys, strict=True) if key is None]
    labels = iter(cluster(free, p))
    raw = [key if key is not None else ("", "cluster", next(labels)) for key in keys]
    ids: dict[object, int] = {}
    return [ids.setdefault(r, len(ids)) for r in raw]
