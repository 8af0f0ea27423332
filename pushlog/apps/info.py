"""``pushlog info``: a ``rosbag info`` / ``mcap info`` for pushing logs, as plain data."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from pushlog.apps.ingest import register_object
from pushlog.errors import PushlogError
from pushlog.io.detect import topic_map_of
from pushlog.io.extract import RoleStatus, inspect, reason
from pushlog.io.reader import LogReader, log_size_bytes
from pushlog.io.topicmap import TopicMap
from pushlog.types import EventKind, TrialEvent
from pushlog.types.log import CloudFrames


def trials_from_events(events: tuple[TrialEvent, ...]) -> list[dict[str, Any]]:
    """Group events into trials: configuration, index, start, push start/end, rest, end."""
    trials: dict[tuple[str, int, int], dict[str, Any]] = {}
    for e in events:
        if e.trial < 0:
            continue
        key = (e.object_name, e.configuration, e.trial)
        row = trials.setdefault(
            key,
            {"object": e.object_name, "configuration": e.configuration, "trial": e.trial},
        )
        row.setdefault(e.kind_name + "_ns", e.t_ns)
        if e.kind == EventKind.TRIAL_ABORTED:
            row["aborted"] = e.detail or "aborted"
    return sorted(trials.values(), key=lambda r: (r.get("trial_start_ns", 0), r["trial"]))


def _registered(
    reader: LogReader, topic_map: TopicMap, status: RoleStatus, clouds: CloudFrames | None
) -> RoleStatus:
    """Return an object.cloud role's status once its first clouds are registered."""
    if status.role != "object" or clouds is None or not status.ok:
        return status
    try:
        track, _ = register_object(str(reader.path), clouds, topic_map)
    except PushlogError as err:
        return replace(status, ok=False, detail=reason(err), samples=0)
    detail = f"ok ({len(track)} of the first {len(clouds)} of {clouds.total} clouds fit)"
    return replace(status, detail=detail, samples=len(track))


def describe_log(reader: LogReader, topic_map: TopicMap) -> dict[str, Any]:
    """Return everything ``pushlog info`` shows about an open log, JSON-ready.

    Without a pipeline, a log pushlog did not write is described with the roles detected in
    it (``pushlog.io.detect``); when they cannot be, with the canonical ones and the reason.
    """
    try:
        topic_map, detected = topic_map_of(topic_map, reader)
        source = f"detected: {detected.describe()}" if detected else topic_map.source
    except PushlogError as err:
        topic_map = topic_map.for_log(reader.metadata)
        source = f"{topic_map.source}; not detected: {reason(err)}"
    insp = inspect(reader, topic_map)
    roles = [_registered(reader, topic_map, r, insp.clouds) for r in insp.roles]
    span_ns = max(0, reader.end_ns - reader.start_ns)
    out: dict[str, Any] = {
        "path": str(reader.path),
        "format": reader.format,
        "size_bytes": log_size_bytes(Path(reader.path)),
        "start_ns": reader.start_ns,
        "end_ns": reader.end_ns,
        "duration_s": span_ns / 1e9,
        "messages": reader.message_count,
        "topics": [
            {"topic": t.topic, "type": t.msgtype, "count": t.count, "encoding": t.encoding}
            for t in sorted(reader.topics.values(), key=lambda t: t.topic)
        ],
        "tf": [{"parent": p, "child": c, "count": n, "static": s} for p, c, n, s in insp.tf_edges],
        "topic_map": source,
        "roles": [
            {
                "role": r.role,
                "source": r.source,
                "resolved": r.ok,
                "detail": r.detail,
                "samples": r.samples,
            }
            for r in roles
        ],
        "trials": trials_from_events(insp.events),
        "metadata": reader.metadata,
    }
    if reader.salvage is not None:
        s = reader.salvage
        out["salvage"] = {
            "recovered_messages": s.recovered_messages,
            "lost_messages": s.lost_messages,
            "complete_chunks": s.complete_chunks,
            "bad_chunks": s.bad_chunks,
            "truncated": s.truncated,
            "stopped_at_byte": s.stopped_at_byte,
            "summary": s.describe(),
        }
    return out
