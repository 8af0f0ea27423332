"""Topic maps: where the robot pose, the object pose and the command come from.

A topic map is YAML (see ``pipelines/sim.yaml``)::

    frame: map                          # world frame every pose is expressed in
    robot:   {tf: [map, base_link]}     # a tf chain, composed as tf does
    object:  {name: chair, tf: [map, chair]}
    command: {topic: /cmd_vel}          # Twist (log time) or TwistStamped
    events:  {topic: /pushlog/events}   # optional pushlog_msgs/msg/TrialEvent

A pose source is either ``{tf: [parent, child]}`` or ``{topic: NAME}`` (PoseStamped,
PoseWithCovarianceStamped, Odometry, TransformStamped, foxglove.PoseInFrame); a topic whose
messages are stamped in another frame (``odom``, a camera) is composed into ``frame``
through tf at each message's stamp.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from pushlog.errors import ConfigError
from pushlog.io import topics
from pushlog.limits import load_yaml
from pushlog.shipped import resolve
from pushlog.stages.registration import RegistrationParams
from pushlog.stages.tracker import TrackerParams

DEPTH_MAX_GAP_S = 1.5


@dataclass(frozen=True, slots=True)
class TagPose:
    """Where a fiducial sits on the object: the tag frame in the object frame."""

    id: int
    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float]  # x, y, z, w


@dataclass(frozen=True, slots=True)
class TagSource:
    """Object poses from fiducials: tf frames ``PREFIX<id>`` (camera -> tag) and a layout.

    apriltag_ros (ROS 2) publishes ``camera -> tag36h11:<id>`` on /tf; ar_track_alvar
    (ROS 1) publishes ``ar_track_alvar_msgs/AlvarMarkers``, which pushlog reads as the same
    transforms ``camera -> ar_marker_<id>``.
    """

    frame_prefix: str
    layout: tuple[TagPose, ...]
    layout_source: str = ""


@dataclass(frozen=True, slots=True)
class CloudSource:
    """Object poses from a depth camera's ``PointCloud2`` registered with the object's model.

    ``model``: a mesh file (PLY/OBJ/STL, metres, object frame with z up from the floor), or
    empty for the built-in model of the object. ``robot_footprint``: the robot's outline in
    base_link, whose points are cut from each cloud (the camera sees its own basket); empty
    takes the footprint the log's ``pushlog.record`` metadata holds, if any.
    """

    topic: str
    model: str = ""
    registration: RegistrationParams = field(default_factory=RegistrationParams)
    robot_footprint: tuple[tuple[float, float], ...] = ()
    # a fix older than this is no prior (register globally); objects rest between pushes,
    # so an old fix is still a good start
    prior_max_age_s: float = 5.0
    despike_deg: float = 45.0  # drop fits whose heading jumps from their neighbours' (0: off)
    max_rate_hz: float = 5.0  # clouds closer in time are skipped at reading (0: keep all)


@dataclass(frozen=True, slots=True)
class PoseSource:
    """A pose from a tf chain (``tf`` = (parent, child)), a pose topic, fiducials or clouds."""

    tf: tuple[str, str] | None = None
    topic: str | None = None
    tags: TagSource | None = None
    cloud: CloudSource | None = None

    def describe(self) -> str:
        """Return the source as the YAML a user wrote."""
        if self.tf is not None:
            return f"tf {self.tf[0]} -> {self.tf[1]}"
        if self.tags is not None:
            ids = [t.id for t in self.tags.layout]
            return f"tags {self.tags.frame_prefix}{ids} ({self.tags.layout_source})"
        if self.cloud is not None:
            model = self.cloud.model or "built-in model"
            return f"cloud {self.cloud.topic} ({model})"
        return f"topic {self.topic}"


@dataclass(frozen=True, slots=True)
class TopicMap:
    """Where each role's data comes from; defaults are the canonical topics of the recorder."""

    frame: str = topics.MAP_FRAME
    robot: PoseSource = PoseSource(tf=(topics.MAP_FRAME, topics.BASE_FRAME))
    object_name: str = "chair"
    object: PoseSource = PoseSource(tf=(topics.MAP_FRAME, "chair"))
    command: str = topics.CMD_VEL
    events: str | None = topics.EVENTS
    source: str = "(built-in default)"
    tracker: TrackerParams = field(default_factory=TrackerParams)
    # neither a pipeline nor --object named the object: each log's metadata names it
    object_from_log: bool = False
    # no pipeline given: a log pushlog did not write has its roles found from its contents,
    # by the rules of pushlog.io.detect
    detect: bool = False

    @staticmethod
    def sensed(name: str, frame_prefix: str = "tag36h11:") -> TopicMap:
        """Return the map of a ``record --sensing tags`` log of object ``name``.

        The robot through tf (map -> odom -> base_link), the object from its tags (the
        built-in model's layout); ``frame_prefix`` "ar_marker_" for ROS 1 bags.
        """
        tags = _tag_source(Path("(built-in)"), {"frame_prefix": frame_prefix}, name)
        return replace(TopicMap(), object_name=name, object=PoseSource(tags=tags))

    @staticmethod
    def depth(name: str, topic: str = "/camera/depth/points") -> TopicMap:
        """Return the map of a ``record --sensing depth`` log of object ``name``.

        Clouds come at 3 Hz, so one cloud without a fit already leaves a 0.67 s gap: the
        tracker bridges up to 1.5 s (tags: 1 s at 15 Hz).
        """
        return replace(
            TopicMap(),
            object_name=name,
            object=PoseSource(cloud=CloudSource(topic=topic)),
            tracker=TrackerParams(max_gap_s=DEPTH_MAX_GAP_S),
        )

    @staticmethod
    def for_sensing(name: str, sensing: str) -> TopicMap:
        """Return the map of a log that ``record --sensing SENSING`` wrote of object ``name``."""
        if sensing == "tags":
            return TopicMap.sensed(name)
        if sensing == "depth":
            return TopicMap.depth(name)
        return TopicMap().with_object(name)

    @property
    def tracked(self) -> bool:
        """Return whether the object's poses are raw detections for the tracker."""
        return self.object.tags is not None or self.object.cloud is not None

    def for_log(self, metadata: Mapping[str, Mapping[str, str]]) -> TopicMap:
        """Return the map for one log: the object its metadata names, if the map lets it.

        Only a map made without a pipeline file or ``--object`` (:func:`topic_map_for`)
        takes the object from the log; an explicit name always wins.
        """
        if not self.object_from_log:
            return self
        name = logged_object(metadata)
        return self.with_object(name) if name and name != self.object_name else self

    def with_object(self, name: str) -> TopicMap:
        """Return the map for another object of the same log layout (``--object NAME``).

        A tf child or pose topic named after the old object is renamed; others are kept.
        """
        old = self.object_name
        src = self.object
        if src.tf is not None and src.tf[1] == old:
            src = PoseSource(tf=(src.tf[0], name))
        elif src.topic is not None and src.topic == topics.object_pose_topic(old):
            src = PoseSource(topic=topics.object_pose_topic(name))
        return replace(self, object_name=name, object=src)


def tag_layout(raw: Any, where: str) -> tuple[TagPose, ...]:  # noqa: ANN401 - parsed YAML
    """Parse a list of ``{id, xyz, rpy}`` (radians, tag frame in the object frame).

    Raises:
        ConfigError: on a malformed entry.
    """
    from scipy.spatial.transform import Rotation  # noqa: PLC0415

    if not isinstance(raw, list) or not raw:
        raise ConfigError(
            where,
            f"tags: expected a list of {{id, xyz, rpy}}, got {raw!r}",
            "see datasets/objects/chair.yaml",
        )
    out = []
    fix = "write {id: 0, xyz: [0.23, 0, 0.45], rpy: [1.5708, 0, 1.5708]}"
    for entry in raw:
        try:
            xyz = [float(v) for v in entry["xyz"]]
            rpy = [float(v) for v in entry.get("rpy", [0.0, 0.0, 0.0])]
            tag_id = int(entry["id"])
        except (KeyError, TypeError, ValueError, AttributeError) as err:
            raise ConfigError(where, f"tags: bad entry {entry!r} ({err})", fix) from err
        if len(xyz) != 3 or len(rpy) != 3:
            raise ConfigError(where, f"tags: entry {entry!r} needs 3 values in xyz and rpy", fix)
        q = Rotation.from_euler("xyz", rpy).as_quat()
        out.append(
            TagPose(
                tag_id,
                (xyz[0], xyz[1], xyz[2]),
                (float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            )
        )
    return tuple(out)


def _tag_source(path: Path, raw: Any, object_name: str) -> TagSource:  # noqa: ANN401
    if not isinstance(raw, dict):
        raise ConfigError(
            path,
            f"object.tags: expected a mapping, got {raw!r}",
            "write tags: {frame_prefix: 'tag36h11:', layout: ../datasets/objects/chair.yaml}",
        )
    prefix = str(raw.get("frame_prefix", "tag36h11:"))
    layout = raw.get("layout")
    if layout is None:
        from pushlog.models import OBJECTS  # noqa: PLC0415 - pure data, no pybullet

        model = OBJECTS.get(object_name)
        if model is None or not model.tags:
            raise ConfigError(
                path,
                f"object.tags: no layout given and no built-in model {object_name!r}",
                "give layout: a list of {id, xyz, rpy} or an object YAML with tags:",
            )
        from scipy.spatial.transform import Rotation  # noqa: PLC0415

        poses = []
        for tag in model.tags:
            q = Rotation.from_matrix(np.array(tag.axes())).as_quat()
            quat = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            poses.append(TagPose(tag.id, (tag.x, tag.y, tag.z), quat))
        return TagSource(prefix, tuple(poses), f"built-in model {object_name!r}")
    if isinstance(layout, str):
        file = (path.parent / layout) if not Path(layout).is_absolute() else Path(layout)
        try:
            doc = load_yaml(file, "the tag layout", "fix the layout file")
        except ConfigError as err:
            raise ConfigError(
                path,
                f"object.tags.layout: cannot read {file} ({err})",
                "give a path relative to the topic map, or a list of {id, xyz, rpy}",
            ) from err
        entries = doc.get("tags") if isinstance(doc, dict) else None
        return TagSource(prefix, tag_layout(entries, str(file)), str(file))
    return TagSource(prefix, tag_layout(layout, str(path)), str(path))


def _pose_source(path: Path, role: str, raw: Any) -> PoseSource:  # noqa: ANN401 - parsed YAML
    if not isinstance(raw, dict):
        raise ConfigError(
            path,
            f"{role}: expected a mapping, got {raw!r}",
            "write {tf: [map, base_link]} or {topic: /name}",
        )
    if "tf" in raw:
        tf = raw["tf"]
        if not (
            isinstance(tf, list) and len(tf) == 2 and all(isinstance(x, str) and x for x in tf)
        ):
            raise ConfigError(
                path,
                f"{role}.tf: expected [parent, child], got {tf!r}",
                "write e.g. tf: [map, base_link]",
            )
        return PoseSource(tf=(tf[0].lstrip("/"), tf[1].lstrip("/")))
    if "tags" in raw and role == "object":
        return PoseSource(tags=_tag_source(path, raw["tags"], str(raw.get("name", "chair"))))
    if "cloud" in raw and role == "object":
        return PoseSource(cloud=_cloud_source(path, raw["cloud"]))
    if "topic" in raw:
        topic = raw["topic"]
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise ConfigError(
                path,
                f"{role}.topic: expected a topic name, got {topic!r}",
                "write e.g. topic: /chair/pose",
            )
        return PoseSource(topic=topic)
    raise ConfigError(
        path,
        f"{role}: needs 'tf' or 'topic', got keys {sorted(raw)!r}",
        "write {tf: [map, base_link]}, {topic: /name} or (object) {tags: {...}} / {cloud: {...}}",
    )


def _cloud_source(path: Path, raw: Any) -> CloudSource:  # noqa: ANN401 - parsed YAML
    fix = "write cloud: {topic: /camera/depth/points, model: chair.ply, min_z: 0.12}"
    if not isinstance(raw, dict) or not isinstance(raw.get("topic"), str):
        raise ConfigError(path, f"object.cloud: expected a mapping with a topic, got {raw!r}", fix)
    reg_names = {f.name for f in fields(RegistrationParams)}
    own = {"topic", "model", "robot_footprint", "prior_max_age_s", "despike_deg", "max_rate_hz"}
    unknown = set(raw) - reg_names - own
    if unknown:
        raise ConfigError(
            path,
            f"object.cloud: unknown settings {sorted(unknown)!r}",
            f"use {sorted(own)} or {sorted(reg_names)}",
        )
    try:
        settings: dict[str, Any] = {
            k: (int(v) if k in {"min_points", "seed"} else float(v))
            for k, v in raw.items()
            if k in reg_names
        }
        reg = RegistrationParams(**settings)
        footprint = tuple((float(x), float(y)) for x, y in raw.get("robot_footprint") or ())
        age = float(raw.get("prior_max_age_s", 5.0))
        despike = float(raw.get("despike_deg", 45.0))
        rate = float(raw.get("max_rate_hz", 5.0))
    except (TypeError, ValueError) as err:
        raise ConfigError(path, f"object.cloud: {err}", fix) from err
    model = str(raw.get("model") or "")
    if model and not Path(model).is_absolute():
        model = str((path.parent / model).resolve())
    return CloudSource(str(raw["topic"]), model, reg, footprint, age, despike, rate)


def _object_source(path: Path, raw: Any) -> tuple[PoseSource, str]:  # noqa: ANN401 - YAML
    """Return the object's pose source and name (given, else from its frame or topic)."""
    obj = _pose_source(path, "object", raw)
    name = raw.get("name") if isinstance(raw, dict) else None
    if name is None and (obj.tags is not None or obj.cloud is not None):
        name = "chair"
    if name is None:
        name = obj.tf[1] if obj.tf else str(obj.topic).strip("/").split("/")[0]
    return obj, str(name)


def _command(path: Path, raw: Any) -> str:  # noqa: ANN401 - parsed YAML
    """Return the command topic of ``command: {topic: NAME}``."""
    if not (isinstance(raw, dict) and isinstance(raw.get("topic"), str)):
        raise ConfigError(
            path,
            f"command: expected {{topic: NAME}}, got {raw!r}",
            "write command: {topic: /cmd_vel}",
        )
    return str(raw["topic"])


def _events(path: Path, raw: Any) -> str | None:  # noqa: ANN401 - parsed YAML
    """Return the events topic of ``events: {topic: NAME}``, or None for ``events: null``."""
    if raw is None:
        return None
    if isinstance(raw, dict) and isinstance(raw.get("topic"), str):
        return str(raw["topic"])
    raise ConfigError(
        path,
        f"events: expected {{topic: NAME}} or null, got {raw!r}",
        "write events: {topic: /pushlog/events}",
    )


def parse_topic_map(doc: Any, path: Path) -> TopicMap:  # noqa: ANN401 - parsed YAML
    """Build a :class:`TopicMap` from a parsed YAML document (the ``topics:`` mapping or the root).

    Raises:
        ConfigError: on unknown keys or malformed sources.
    """
    if isinstance(doc, dict) and "topics" in doc:
        doc = doc["topics"]
    if not isinstance(doc, dict):
        raise ConfigError(
            path, f"expected a mapping of roles, got {type(doc).__name__}", "see pipelines/sim.yaml"
        )
    known = {"frame", "robot", "object", "command", "events", "tracker"}
    unknown = set(doc) - known
    if unknown:
        raise ConfigError(
            path, f"unknown role(s) {sorted(unknown)!r}", f"use only {sorted(known)!r}"
        )
    base = TopicMap()
    frame = str(doc.get("frame", base.frame)).lstrip("/")
    robot = _pose_source(path, "robot", doc["robot"]) if "robot" in doc else replace(base.robot)
    obj, object_name = (
        _object_source(path, doc["object"]) if "object" in doc else (base.object, base.object_name)
    )
    command = _command(path, doc["command"]) if "command" in doc else base.command
    events = _events(path, doc["events"]) if "events" in doc else base.events
    for role, src in (("robot", robot), ("object", obj)):
        if src.tf is not None and src.tf[0] != frame:
            raise ConfigError(
                path,
                f"{role}.tf: parent {src.tf[0]!r} is not the world frame {frame!r}",
                f"write tf: [{frame}, {src.tf[1]}] (tf composes the chain through "
                f"{src.tf[0]!r} itself) or set frame: {src.tf[0]}",
            )
    tracker = _tracker(path, doc.get("tracker"))
    return TopicMap(frame, robot, object_name, obj, command, events, str(path), tracker)


def _tracker(path: Path, raw: Any) -> TrackerParams:  # noqa: ANN401 - parsed YAML
    if raw is None:
        return TrackerParams()
    names = {f.name for f in fields(TrackerParams)}
    if not isinstance(raw, dict) or set(raw) - names:
        raise ConfigError(path, f"tracker: unknown settings {raw!r}", f"use only {sorted(names)}")
    try:
        return TrackerParams(**{k: float(v) for k, v in raw.items()})
    except (TypeError, ValueError) as err:
        raise ConfigError(path, f"tracker: {err}", "give numbers, e.g. max_gap_s: 1.0") from err


def load_topic_map(path: Path | str) -> TopicMap:
    """Read a topic map (or a pipeline file with a ``topics:`` section) from YAML.

    Raises:
        ConfigError: if the file is missing, not YAML, or malformed.
    """
    p = resolve(path)
    doc = load_yaml(p, "the topic map", "fix the syntax")
    return parse_topic_map(doc, p)


def topic_map_for(pipeline: Path | None, object_name: str | None) -> TopicMap:
    """Return the topic map of a pipeline file (default: the canonical topics) for an object.

    With neither, the canonical topics of the object each log's metadata names (a log of
    pushlog's recorder, executor or samples), else of the chair. Without a pipeline, a log
    pushlog did not write has its topics found from its contents
    (:func:`pushlog.io.detect.topic_map_of`).
    """
    if pipeline is None and not object_name:
        return TopicMap(object_from_log=True, detect=True)
    tm = load_topic_map(pipeline) if pipeline is not None else TopicMap(detect=True)
    return tm.with_object(object_name) if object_name else tm


_FRAME_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")


def logged_object(metadata: Mapping[str, Mapping[str, str]]) -> str | None:
    """Return the object a pushlog-written log's metadata names, or None.

    ``pushlog.record`` (its params' ``object_name``), ``pushlog.execute`` and ``pushlog``
    (``object``). Anything that is not a plain frame name is ignored (the log may be hostile).
    """
    names: list[object] = []
    rec = metadata.get("pushlog.record", {})
    try:
        params = json.loads(rec.get("params", "{}"))
    except (TypeError, ValueError, RecursionError):
        params = None
    if isinstance(params, dict):
        names.append(params.get("object_name"))
    names += [metadata.get(k, {}).get("object") for k in ("pushlog.execute", "pushlog")]
    for name in names:
        if isinstance(name, str) and _FRAME_NAME.fullmatch(name):
            return name
    return None
