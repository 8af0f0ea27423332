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

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from pushlog.errors import ConfigError
from pushlog.io import topics


@dataclass(frozen=True, slots=True)
class PoseSource:
    """A pose from a tf chain (``tf`` = (parent, child)) or from a pose topic."""

    tf: tuple[str, str] | None = None
    topic: str | None = None

    def describe(self) -> str:
        """Return the source as the YAML a user wrote."""
        if self.tf is not None:
            return f"tf {self.tf[0]} -> {self.tf[1]}"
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
        "write {tf: [map, base_link]} or {topic: /name}",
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
    known = {"frame", "robot", "object", "command", "events"}
    unknown = set(doc) - known
    if unknown:
        raise ConfigError(
            path, f"unknown role(s) {sorted(unknown)!r}", f"use only {sorted(known)!r}"
        )
    base = TopicMap()
    frame = str(doc.get("frame", base.frame)).lstrip("/")
    robot = _pose_source(path, "robot", doc["robot"]) if "robot" in doc else replace(base.robot)
    if "object" in doc:
        raw = doc["object"]
        obj = _pose_source(path, "object", raw)
        name = raw.get("name") if isinstance(raw, dict) else None
        if name is None:
            name = obj.tf[1] if obj.tf else str(obj.topic).strip("/").split("/")[0]
        object_name = str(name)
    else:
        obj, object_name = base.object, base.object_name
    command = base.command
    if "command" in doc:
        raw = doc["command"]
        if not (isinstance(raw, dict) and isinstance(raw.get("topic"), str)):
            raise ConfigError(
                path,
                f"command: expected {{topic: NAME}}, got {raw!r}",
                "write command: {topic: /cmd_vel}",
            )
        command = raw["topic"]
    events: str | None = base.events
    if "events" in doc:
        raw = doc["events"]
        if raw is None:
            events = None
        elif isinstance(raw, dict) and isinstance(raw.get("topic"), str):
            events = raw["topic"]
        else:
            raise ConfigError(
                path,
                f"events: expected {{topic: NAME}} or null, got {raw!r}",
                "write events: {topic: /pushlog/events}",
            )
    for role, src in (("robot", robot), ("object", obj)):
        if src.tf is not None and src.tf[0] != frame:
            raise ConfigError(
                path,
                f"{role}.tf: parent {src.tf[0]!r} is not the world frame {frame!r}",
                f"write tf: [{frame}, {src.tf[1]}] (tf composes the chain through "
                f"{src.tf[0]!r} itself) or set frame: {src.tf[0]}",
            )
    return TopicMap(frame, robot, object_name, obj, command, events, str(path))


def load_topic_map(path: Path | str) -> TopicMap:
    """Read a topic map (or a pipeline file with a ``topics:`` section) from YAML.

    Raises:
        ConfigError: if the file is missing, not YAML, or malformed.
    """
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise ConfigError(
            p, f"cannot read the topic map ({err.strerror})", "check the path"
        ) from err
    except yaml.YAMLError as err:
        raise ConfigError(p, f"not valid YAML ({err})", "fix the syntax") from err
    return parse_topic_map(doc, p)
