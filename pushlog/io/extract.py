"""Extract the robot pose, the object pose, the command and the events of a log.

One streaming pass over the topics the topic map needs (plus every transform topic):
transforms go into a :class:`~pushlog.io.tf.TransformBuffer`, pose and command messages
into flat arrays. Then each role is resolved in the map frame, with tf interpolation where a
pose is stamped in another frame, and validated (finite values, time order).
"""

from __future__ import annotations

import json
from array import array
from dataclasses import dataclass

import numpy as np

from pushlog.errors import DataError, PushlogError, SchemaError, TransformError
from pushlog.geometry import se2, se3
from pushlog.io.decode import CloudSample, CommandSample, FrameSample, Kind, kind_of
from pushlog.io.reader import LogReader
from pushlog.io.tf import TransformBuffer
from pushlog.io.topicmap import CloudSource, PoseSource, TagSource, TopicMap, logged_object
from pushlog.types import CommandTrack, IntArray, PoseTrack, TrialEvent
from pushlog.types.log import CloudFrames, ExtractedLog


class _PoseRows:
    __slots__ = ("frames", "t", "v")

    def __init__(self) -> None:
        self.t: array[int] = array("q")
        self.v: array[float] = array("d")
        self.frames: list[str] = []


def transform_topics(reader: LogReader) -> list[str]:
    """Return the log's topics that carry transforms (``/tf``, ``/tf_static`` …)."""
    return sorted(
        t for t, info in reader.topics.items() if kind_of(info.msgtype) is Kind.TRANSFORMS
    )


def _check_type(reader: LogReader, topic: str, kinds: set[Kind], role: str) -> None:
    info = reader.require_topic(topic)
    kind = kind_of(info.msgtype)
    if kind not in kinds:
        from pushlog.io.decode import SUPPORTED_TYPES  # noqa: PLC0415 - only for the message

        raise SchemaError(
            reader.path,
            f"{role} topic {topic!r} has message type {info.msgtype!r}, which pushlog cannot "
            f"read a {role} from",
            f"map the role to a topic of a supported type ({', '.join(SUPPORTED_TYPES)})",
        )


def _check_finite(path: str, what: str, t: IntArray, values: np.ndarray) -> None:
    """Fail on a NaN or inf, and on a rotation quaternion that is not of unit length.

    Transforms (x, y, z, qx, qy, qz, qw) follow tf2's rule: a quaternion whose squared norm is
    more than 0.01 from 1 is refused (tf2 drops it as TF_DENORMALIZED_QUATERNION); one of zero
    or enormous length has no rotation to normalise to (a flipped bit in a bag can make one).
    """
    bad = ~np.all(np.isfinite(values), axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise SchemaError(
            path,
            f"{what} has a non-finite value {values[i].tolist()} at stamp {int(t[i])} ns",
            "fix the recorder or drop the bad messages before ingesting",
        )
    if values.ndim == 2 and values.shape[1] == 7:
        with np.errstate(over="ignore"):
            off = ~(np.abs(np.sum(values[:, 3:] ** 2, axis=1) - 1.0) <= 0.01)
        if off.any():
            i = int(np.argmax(off))
            raise SchemaError(
                path,
                f"{what} has a rotation quaternion {values[i, 3:].tolist()} that is not of unit "
                f"length at stamp {int(t[i])} ns",
                "normalise the quaternions in the recorder (tf2 drops such transforms too)",
            )


def _check_monotonic(path: str, what: str, t: IntArray) -> None:
    back = np.flatnonzero(np.diff(t) < 0)
    if back.size:
        i = int(back[0])
        raise SchemaError(
            path,
            f"time goes backwards on {what} at message {i + 1}: "
            f"{int(t[i])} ns -> {int(t[i + 1])} ns",
            "the recording's clock jumped; split the log at the jump or re-record",
        )


def _wanted_topics(reader: LogReader, topic_map: TopicMap, *, strict: bool) -> dict[str, str]:
    """Return the topics to read with their role (tf, pose, command, events).

    With ``strict`` a missing or mistyped role topic raises; otherwise it is left out.
    """
    wanted = dict.fromkeys(transform_topics(reader), "tf")
    checks: list[tuple[str | None, set[Kind], str]] = [
        (topic_map.robot.topic, {Kind.POSE, Kind.TRANSFORMS}, "pose"),
        (topic_map.object.topic, {Kind.POSE, Kind.TRANSFORMS}, "pose"),
        (topic_map.command, {Kind.COMMAND}, "command"),
    ]
    if topic_map.events in reader.topics:
        checks.append((topic_map.events, {Kind.EVENT}, "event"))
    if topic_map.object.cloud is not None:
        checks.append((topic_map.object.cloud.topic, {Kind.CLOUD}, "cloud"))
    for topic, kinds, role in checks:
        if topic is None:
            continue
        try:
            _check_type(reader, topic, kinds, role)
        except SchemaError:
            if strict:
                raise
            continue
        wanted[topic] = role
    return wanted


@dataclass
class Scan:
    """What one pass over a log collected, by role."""

    buffer: TransformBuffer
    rows: dict[str, _PoseRows]
    commands: list[CommandSample]
    events: list[TrialEvent]
    clouds: list[CloudSample]


def scan(reader: LogReader, topic_map: TopicMap, *, strict: bool = True) -> Scan:
    """Stream the log once and collect transforms, pose rows, commands, events and clouds.

    With ``strict`` a missing or mistyped role topic raises; otherwise it is skipped (for
    ``pushlog info``, which reports each role on its own).
    """
    wanted = _wanted_topics(reader, topic_map, strict=strict)
    tf_topics = [t for t, role in wanted.items() if role == "tf"]
    pose_topics = {t for t, role in wanted.items() if role == "pose"}
    buffer = TransformBuffer()
    rows = {t: _PoseRows() for t in pose_topics}
    commands: list[CommandSample] = []
    events: list[TrialEvent] = []
    clouds: list[CloudSample] = []
    src = topic_map.object.cloud
    min_step = int(1e9 / src.max_rate_hz) if src is not None and src.max_rate_hz > 0 else 0
    last_cloud = -(2**62)
    static_topics = {t for t in tf_topics if t.rstrip("/").endswith("tf_static")}
    for topic, samples in reader.samples(wanted):
        for s in samples:
            if isinstance(s, CloudSample):
                if src is None or s.t_ns - last_cloud < min_step:
                    continue
                last_cloud = s.t_ns
                clouds.append(s._replace(points=thin(s.points, src.registration.voxel / 2)))
            elif topic in rows and isinstance(s, FrameSample):
                r = rows[topic]
                r.t.append(s.t_ns)
                r.v.extend((s.tx, s.ty, s.tz, s.qx, s.qy, s.qz, s.qw))
                r.frames.append(s.parent)
            elif isinstance(s, FrameSample):
                buffer.add(s, static=topic in static_topics)
            elif isinstance(s, CommandSample):
                commands.append(s)
            elif isinstance(s, TrialEvent):
                events.append(s)
    return Scan(buffer, rows, commands, events, clouds)


def _no_chain(
    reader: LogReader, buffer: TransformBuffer, target: str, source: str, role: str
) -> TransformError:
    groups = [sorted(g) for g in buffer.connected_groups()]
    poses = sorted(t for t, i in reader.topics.items() if kind_of(i.msgtype) is Kind.POSE)
    fix = (
        f"set {role}: {{tf: [{target}, FRAME]}} with a frame of the trees, or {role}: "
        f"{{topic: NAME}} with one of the pose topics {poses}, in a topic map passed with "
        f"--pipeline (`pushlog topicmap {reader.path}` writes one to edit), or pass --object"
    )
    named = logged_object(reader.metadata)
    if named is not None and named not in (target, source) and any(named in g for g in groups):
        fix = f"the log's metadata names the object {named!r}: pass --object {named}"
    return TransformError(
        reader.path,
        f"no transform chain from {target!r} to {source!r}; "
        f"the tf frames form the trees {groups!r}",
        fix,
    )


def _resolve(
    reader: LogReader,
    topic_map: TopicMap,
    role: str,
    src: PoseSource,
    sc: Scan,
    dropped: dict[str, int],
) -> PoseTrack:
    buffer = sc.buffer
    path = str(reader.path)
    frame = topic_map.frame
    try:
        buffer.edges()
    except DataError as err:
        raise SchemaError(
            reader.path, str(err), "the recording's clock jumped; split the log or re-record"
        ) from err
    for (parent, child), edge in buffer.edges().items():
        _check_finite(path, f"transform {parent} -> {child}", edge.t_ns, edge.values)
    if src.tags is not None:
        return _resolve_tags(reader, topic_map, src.tags, buffer, dropped)
    if src.cloud is not None:  # registered by stages.registration (ExtractedLog.clouds)
        return PoseTrack(frame, topic_map.object_name, np.zeros(0, np.int64), np.zeros((0, 3)))
    if src.tf is not None:
        return _resolve_tf(reader, role, src.tf, buffer, dropped)
    assert src.topic is not None
    return _resolve_topic(reader, topic_map, role, src.topic, sc, dropped)


def _resolve_tf(
    reader: LogReader,
    role: str,
    link: tuple[str, str],
    buffer: TransformBuffer,
    dropped: dict[str, int],
) -> PoseTrack:
    """Return a pose track read off a tf chain (``parent -> child``) at its own stamps."""
    parent, child = link
    chain = buffer.chain(parent, child)
    if chain is None:
        raise _no_chain(reader, buffer, parent, child, role)
    stamps = buffer.native_stamps(chain)
    if stamps.size == 0:
        raise TransformError(
            reader.path,
            f"{role} chain {parent} -> {child} has only static transforms",
            "log the moving link on /tf, not /tf_static",
        )
    tf, valid = buffer.lookup(chain, stamps)
    dropped[role] = int((~valid).sum())
    if not valid.any():
        raise TransformError(
            reader.path,
            f"{role} chain {parent} -> {child} never has all its links at one stamp",
            "log every link of the chain over the same span",
        )
    return PoseTrack(parent, child, stamps[valid], tf.planar()[valid])


def _resolve_topic(
    reader: LogReader,
    topic_map: TopicMap,
    role: str,
    topic: str,
    sc: Scan,
    dropped: dict[str, int],
) -> PoseTrack:
    """Return a pose track read off a pose topic, each message moved into the map frame."""
    buffer, frame, path = sc.buffer, topic_map.frame, str(reader.path)
    r = sc.rows[topic]
    t = np.frombuffer(r.t, dtype=np.int64).copy()
    v = np.frombuffer(r.v, dtype=np.float64).reshape(-1, 7).copy()
    if t.size == 0:
        raise SchemaError(
            reader.path,
            f"{role} topic {topic!r} has no messages",
            "pick a topic that was recorded",
        )
    _check_finite(path, f"{role} topic {topic!r}", t, v)
    _check_monotonic(path, f"{role} topic {topic!r}", t)
    poses = se3.Transforms(v[:, :3], v[:, 3:])
    valid = np.ones(t.size, dtype=bool)
    frames = np.array([f.lstrip("/") for f in r.frames])
    for msg_frame in sorted(set(frames.tolist()) - {frame}):
        sel = frames == msg_frame
        chain = buffer.chain(frame, msg_frame)
        if chain is None:
            raise _no_chain(reader, buffer, frame, msg_frame, role)
        tf, ok = buffer.lookup(chain, t[sel])
        composed = se3.compose(tf, se3.Transforms(poses.translation[sel], poses.rotation[sel]))
        poses.translation[sel] = composed.translation
        poses.rotation[sel] = composed.rotation
        valid[sel] &= ok
    dropped[role] = int((~valid).sum())
    if not valid.any():
        raise TransformError(
            reader.path,
            f"{role} topic {topic!r}: no message has a transform into {frame!r} at its stamp",
            "log tf over the span of the pose messages",
        )
    return PoseTrack(
        frame, topic_map.object_name if role == "object" else role, t[valid], poses.planar()[valid]
    )


def _resolve_tags(
    reader: LogReader,
    topic_map: TopicMap,
    tags: TagSource,
    buffer: TransformBuffer,
    dropped: dict[str, int],
) -> PoseTrack:
    """Compose every tag detection into an object pose in the map frame, at its own stamp.

    A detection is a transform camera -> ``PREFIX<id>``; the chain map -> … -> camera is
    looked up at the detection's stamp (interpolated, never extrapolated), and the tag's
    pose on the object (the layout) is undone: map_T_object = map_T_tag · (object_T_tag)⁻¹.
    """
    frame = topic_map.frame
    edges = buffer.edges()
    t_all: list[IntArray] = []
    poses: list[np.ndarray] = []
    lost = 0
    seen = []
    for tag in tags.layout:
        name = f"{tags.frame_prefix}{tag.id}"
        own = [e for (_, child), e in edges.items() if child == name]
        if not own:
            continue
        chain = buffer.chain(frame, name)
        if chain is None:
            raise _no_chain(reader, buffer, frame, name, "object")
        stamps = own[0].t_ns
        tf, ok = buffer.lookup(chain, stamps)
        obj_in_tag = se3.invert(
            se3.Transforms(
                np.tile(np.asarray(tag.xyz), (int(ok.sum()), 1)),
                np.tile(np.asarray(tag.quat), (int(ok.sum()), 1)),
            )
        )
        composed = se3.compose(se3.Transforms(tf.translation[ok], tf.rotation[ok]), obj_in_tag)
        t_all.append(stamps[ok])
        poses.append(composed.planar())
        lost += int((~ok).sum())
        seen.append(tag.id)
    if not t_all:
        names = sorted({child for _, child in edges})
        raise SchemaError(
            reader.path,
            f"no detection of the object's tags {[t.id for t in tags.layout]} (tf frames "
            f"{tags.frame_prefix}<id>); the log's tf frames are {names}",
            "check object.tags.frame_prefix and the layout's ids in the topic map",
        )
    t = np.concatenate(t_all)
    v = np.concatenate(poses)
    order = np.argsort(t, kind="stable")
    dropped["object"] = lost
    _check_finite(str(reader.path), "tag detections", t[order], v[order])
    return PoseTrack(frame, topic_map.object_name, t[order], v[order])


def thin(points: np.ndarray, voxel: float) -> np.ndarray:
    """Keep the first point of every ``voxel``-sized cell, as float32.

    A cloud is kept until it is registered: a dense camera's clouds would not fit in
    memory otherwise.
    """
    pts = np.asarray(points, dtype=np.float32)
    if voxel <= 0 or len(pts) == 0:
        return pts
    cells = np.floor(pts / voxel).astype(np.int64) + (1 << 20)  # 21 bits a coordinate
    key = (cells[:, 0] << 42) | (cells[:, 1] << 21) | cells[:, 2]
    _, first = np.unique(key, return_index=True)
    return pts[np.sort(first)]


def _contact_outlines(
    reader: LogReader, topic_map: TopicMap
) -> tuple[np.ndarray, np.ndarray] | None:
    """Return the robot's and the object's outline where they touch, if the object is known.

    The robot: the topic map's footprint (object.cloud.robot_footprint), else the recorder's
    metadata, else the built-in robot; the object: a built-in model's parts at the robot's
    heights, else the recorder's footprint, else None (the tracker runs without contacts).
    """
    from pushlog.models import OBJECTS, ROBOT  # noqa: PLC0415 - pure data, no pybullet

    robot = _robot_outline(reader, topic_map.object.cloud)
    model = OBJECTS.get(topic_map.object_name)
    obj = (
        model.outline_between(*ROBOT.heights)
        if model is not None
        else _recorded_outline(reader, "object_footprint")
    )
    if len(obj) < 3:
        return None
    return np.asarray(robot or ROBOT.footprint, dtype=np.float64), np.asarray(obj, dtype=np.float64)


def _recorded_outline(reader: LogReader, key: str) -> tuple[tuple[float, float], ...]:
    """Return an outline from the recorder's metadata (robot_footprint, object_footprint)."""
    raw = reader.metadata.get("pushlog.record", {}).get(key)
    if not raw:
        return ()
    try:
        return tuple((float(x), float(y)) for x, y in json.loads(raw))
    except (ValueError, TypeError):
        return ()


def _robot_outline(reader: LogReader, src: CloudSource | None) -> tuple[tuple[float, float], ...]:
    """Return the topic map's robot footprint, else the recorder's, else ()."""
    return (src.robot_footprint if src else ()) or _recorded_outline(reader, "robot_footprint")


def _cloud_frames(
    reader: LogReader,
    topic_map: TopicMap,
    src: CloudSource,
    sc: Scan,
    robot: PoseTrack | None,
    limit: int | None = None,
) -> CloudFrames:
    """Return the clouds with their map ← sensor transforms, for ``stages.registration``.

    ``limit``: only the first clouds (``pushlog info`` checks the role that way).
    """
    if not sc.clouds:
        raise SchemaError(
            reader.path,
            f"cloud topic {src.topic!r} has no messages",
            "pick the depth camera's PointCloud2 topic that was recorded",
        )
    frame = topic_map.frame
    outline = np.asarray(_robot_outline(reader, src), dtype=np.float64).reshape(-1, 2)
    clouds = sorted(sc.clouds, key=lambda c: c.t_ns)[:limit]
    stamps = np.array([c.t_ns for c in clouds], dtype=np.int64)
    frames = np.array([c.frame for c in clouds])
    rotation = np.zeros((len(clouds), 4))
    translation = np.zeros((len(clouds), 3))
    ok = np.zeros(len(clouds), dtype=bool)
    for name in sorted(set(frames.tolist())):
        chain = sc.buffer.chain(frame, name)
        if chain is None:
            raise _no_chain(reader, sc.buffer, frame, name, "object")
        tf, valid = sc.buffer.lookup(chain, stamps)
        sel = frames == name
        rotation[sel], translation[sel], ok[sel] = tf.rotation[sel], tf.translation[sel], valid[sel]
    robot_at = (
        se2.interpolate_in_time(stamps, robot.t_ns, robot.poses)
        if robot is not None and len(outline)
        else None
    )
    return CloudFrames(
        src.topic,
        stamps,
        tuple(c.points for c in clouds),
        rotation,
        translation,
        ok,
        robot_at,
        outline,
        len(sc.clouds),
    )


INFO_CLOUDS = 20  # pushlog info registers this many clouds to check an object.cloud role


@dataclass(frozen=True, slots=True)
class RoleStatus:
    """Whether a role of the topic map resolves in a log, and why not."""

    role: str
    source: str
    ok: bool
    detail: str
    samples: int = 0


@dataclass(frozen=True, slots=True)
class LogInspection:
    """What ``pushlog info`` reports beyond the reader's summary."""

    roles: tuple[RoleStatus, ...]
    tf_edges: tuple[tuple[str, str, int, bool], ...]  # parent, child, count, static
    events: tuple[TrialEvent, ...]
    # the first INFO_CLOUDS clouds of an object.cloud role, for the caller to register
    clouds: CloudFrames | None = None


def inspect(reader: LogReader, topic_map: TopicMap) -> LogInspection:
    """Resolve each role on its own and report which work and why the others do not."""
    sc = scan(reader, topic_map, strict=False)
    buffer, rows, commands, events = sc.buffer, sc.rows, sc.commands, sc.events
    statuses: list[RoleStatus] = []
    dropped: dict[str, int] = {}
    robot: PoseTrack | None = None
    clouds: CloudFrames | None = None
    for role, src in (("robot", topic_map.robot), ("object", topic_map.object)):
        try:
            if src.topic is not None and src.topic not in rows:
                _check_type(reader, src.topic, {Kind.POSE, Kind.TRANSFORMS}, "pose")
            if src.cloud is not None:
                _check_type(reader, src.cloud.topic, {Kind.CLOUD}, "cloud")
            track = _resolve(reader, topic_map, role, src, sc, dropped)
            if role == "robot":
                robot = track
            if src.cloud is not None:
                clouds = _cloud_frames(reader, topic_map, src.cloud, sc, robot, INFO_CLOUDS)
            statuses.append(RoleStatus(role, src.describe(), True, "ok", len(track)))
        except PushlogError as err:
            statuses.append(RoleStatus(role, src.describe(), False, reason(err)))
    try:
        _check_type(reader, topic_map.command, {Kind.COMMAND}, "command")
        statuses.append(
            RoleStatus("command", f"topic {topic_map.command}", True, "ok", len(commands))
        )
    except PushlogError as err:
        statuses.append(RoleStatus("command", f"topic {topic_map.command}", False, reason(err)))
    if topic_map.events is not None:
        if topic_map.events in reader.topics:
            statuses.append(
                RoleStatus("events", f"topic {topic_map.events}", True, "ok", len(events))
            )
        else:
            statuses.append(
                RoleStatus(
                    "events",
                    f"topic {topic_map.events}",
                    False,
                    "absent (optional: pushes are segmented from the data)",
                )
            )
    try:
        edges = tuple(
            (p, c, int(e.t_ns.size), e.static) for (p, c), e in sorted(buffer.edges().items())
        )
    except DataError:
        edges = ()
    return LogInspection(
        tuple(statuses), edges, tuple(sorted(events, key=lambda e: e.t_ns)), clouds
    )


def reason(err: PushlogError) -> str:
    """Return what an error says went wrong (its problem, without the fix)."""
    problem = getattr(err, "problem", None)
    return str(problem) if problem else str(err)


def extract(reader: LogReader, topic_map: TopicMap) -> ExtractedLog:
    """Extract robot pose, object pose, command and events from an open log.

    Raises:
        SchemaError: a required topic is missing or of an unusable type, a value is NaN/inf,
            or time goes backwards.
        TransformError: a transform chain never connects.
    """
    sc = scan(reader, topic_map)
    commands, events = sc.commands, sc.events
    dropped: dict[str, int] = {}
    robot = _resolve(reader, topic_map, "robot", topic_map.robot, sc, dropped)
    obj = _resolve(reader, topic_map, "object", topic_map.object, sc, dropped)
    if not commands:
        raise SchemaError(
            reader.path,
            f"command topic {topic_map.command!r} has no messages",
            "record the velocity command",
        )
    ct = np.array([c.t_ns for c in commands], dtype=np.int64)
    cv = np.array([(c.vx, c.vy, c.wz) for c in commands], dtype=np.float64)
    _check_finite(str(reader.path), f"command topic {topic_map.command!r}", ct, cv)
    _check_monotonic(str(reader.path), f"command topic {topic_map.command!r}", ct)
    return ExtractedLog(
        path=str(reader.path),
        frame=topic_map.frame,
        object_name=topic_map.object_name,
        robot=robot,
        object=obj,
        command=CommandTrack(ct, cv),
        events=tuple(sorted(events, key=lambda e: e.t_ns)),
        dropped_samples=dropped,
        detections=topic_map.tracked,
        outlines=_contact_outlines(reader, topic_map) if topic_map.tracked else None,
        clouds=(
            _cloud_frames(reader, topic_map, topic_map.object.cloud, sc, robot)
            if topic_map.object.cloud is not None
            else None
        ),
    )
