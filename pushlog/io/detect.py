"""Find a log's roles without a topic map: the robot, the object, the command, the events.

A lab's bag usually says what it holds by its types and names: one pose topic of the
pushed object (``/chair/pose``, a PoseStamped), the robot through tf (map -> odom ->
base_link) or a localization topic (``/amcl_pose``, ``/odom``), ``/cmd_vel``. The rules,
in order, each said in :attr:`Detected.notes`:

* **frame**: ``map`` if a transform names it or a pose topic is stamped in it, else
  ``odom`` if one is, else ``map``.
* **robot**: the tf chain frame -> ``base_link`` (or ``base_footprint``) if the transforms
  connect them; else a pose topic whose name says robot (``amcl``, ``odom``, ``robot``,
  ``base``), AMCL's first, then the robot's odometry.
* **object**: the one pose topic left (with ``object_name``: the one whose name has it);
  else a tf frame named after the object (``object_name`` or a model pushlog knows).
* **command**: ``/cmd_vel`` if it is a Twist topic, else the only Twist/TwistStamped topic.
* **events**: ``/pushlog/events`` when the log has it.

Anything left ambiguous fails with the candidates and the topic-map key that settles it;
``pushlog topicmap LOG --out map.yaml`` writes the detected map to edit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import islice

import yaml

from pushlog.errors import SchemaError
from pushlog.io import topics
from pushlog.io.decode import FrameSample, Kind, kind_of
from pushlog.io.reader import LogReader
from pushlog.io.tf import TransformBuffer
from pushlog.io.topicmap import PoseSource, TopicMap

ROBOT_FRAMES = ("base_link", "base_footprint")
ROBOT_WORDS = ("amcl", "odom", "robot", "base", "localization", "localisation")
# not an object's pose: goals, initial poses, plans, ground truth written next to estimates
NOT_OBJECT_WORDS = ("goal", "initialpose", "initial_pose", "plan", "ground_truth", "target")
TF_MESSAGES = 20_000  # transform messages read to learn the frames (a minute of 100 Hz tf)
TOPIC_MAP_HINT = "pushlog topicmap {log} --out map.yaml writes the map it would use, to edit"


@dataclass(frozen=True, slots=True)
class Detected:
    """A topic map found from a log's contents, and what was chosen, one note per role."""

    topic_map: TopicMap
    notes: tuple[str, ...]

    def describe(self) -> str:
        """Return the choices on one line."""
        return "; ".join(self.notes)


def _frames(reader: LogReader) -> TransformBuffer:
    buffer = TransformBuffer()
    tf_topics = [t for t, i in reader.topics.items() if kind_of(i.msgtype) is Kind.TRANSFORMS]
    static = {t for t in tf_topics if t.rstrip("/").endswith("tf_static")}
    for topic, samples in islice(reader.samples(tf_topics), TF_MESSAGES):
        for s in samples:
            if isinstance(s, FrameSample):
                buffer.add(s, static=topic in static)
    return buffer


def _stamped_in(reader: LogReader, poses: list[str]) -> dict[str, str]:
    """Return the frame each pose topic's first message is stamped in."""
    frames: dict[str, str] = {}
    for topic in poses:
        for _, samples in islice(reader.samples([topic]), 1):
            first = next((s for s in samples if isinstance(s, FrameSample)), None)
            if first is not None:
                frames[topic] = first.parent.lstrip("/")
    return frames


def _has_word(topic: str, words: tuple[str, ...]) -> bool:
    name = topic.lower()
    return any(w in name for w in words)


def _robot(frame: str, buffer: TransformBuffer, poses: list[str]) -> tuple[PoseSource, str] | None:
    for child in ROBOT_FRAMES:
        if buffer.chain(frame, child) is not None:
            return PoseSource(tf=(frame, child)), f"robot: tf {frame} -> {child}"
    named = [t for t in poses if _has_word(t, ROBOT_WORDS)]
    for words in (("amcl",), ("robot", "base", "locali"), ("odom",)):
        pick = [t for t in named if _has_word(t, words)]
        if len(pick) == 1:
            return PoseSource(topic=pick[0]), f"robot: topic {pick[0]}"
    return None


def _object_name(topic: str) -> str:
    parts = [p for p in topic.strip("/").split("/") if p and p not in ("pose", "poses")]
    return parts[0] if parts else "object"


def detect_topic_map(reader: LogReader, object_name: str | None = None) -> Detected:
    """Return the topic map a log's types, names and tf frames point to.

    Raises:
        SchemaError: when a role has no candidate or several, naming them and the fix.
    """
    log = reader.path
    hint = TOPIC_MAP_HINT.format(log=log)
    buffer = _frames(reader)
    names = {n for edge in buffer.edges() for n in edge}
    poses = sorted(t for t, i in reader.topics.items() if kind_of(i.msgtype) is Kind.POSE)
    stamped = set(_stamped_in(reader, poses).values())
    # map if anything is in it (a tf frame, a pose topic's stamps: AMCL's, a tracker's),
    # else odom if anything is, else map
    frame = "odom" if "map" not in names | stamped and "odom" in names | stamped else "map"
    notes = [f"frame: {frame}"]

    robot = _robot(frame, buffer, poses)
    if robot is None:
        raise SchemaError(
            log,
            f"cannot tell where the robot's pose is: no tf chain {frame} -> "
            f"{' or '.join(ROBOT_FRAMES)} (frames {sorted(names)}), pose topics {poses}",
            "set robot: {tf: [map, BASE_FRAME]} or robot: {topic: /NAME} in a topic map and "
            f"pass it with --pipeline; {hint}",
        )
    notes.append(robot[1])

    obj, name, note = _object_source(reader, frame, buffer, poses, robot[0], object_name)
    notes.append(note)
    command = _command_topic(reader)
    notes.append(f"command: {command}")
    events = topics.EVENTS if topics.EVENTS in reader.topics else None
    if events:
        notes.append(f"events: {events}")
    tm = replace(
        TopicMap(),
        frame=frame,
        robot=robot[0],
        object_name=name,
        object=obj,
        command=command,
        events=events,
        source=f"(detected in {log})",
    )
    return Detected(tm, tuple(notes))


def _object_source(
    reader: LogReader,
    frame: str,
    buffer: TransformBuffer,
    poses: list[str],
    robot: PoseSource,
    object_name: str | None,
) -> tuple[PoseSource, str, str]:
    """Return the object's pose source, its name and a note: the one pose topic, else tf.

    Raises:
        SchemaError: when no pose topic or tf frame is the object's, or several are.
    """
    from pushlog.models import OBJECTS  # noqa: PLC0415 - pure data, no pybullet

    log, names = reader.path, {n for edge in buffer.edges() for n in edge}
    left = [t for t in poses if t != robot.topic and not _has_word(t, NOT_OBJECT_WORDS)]
    left = [t for t in left if not _has_word(t, ROBOT_WORDS)]
    if object_name:
        left = [t for t in left if object_name.lower() in t.lower()]
    known = [object_name] if object_name else sorted(OBJECTS)
    framed = [n for n in known if n in names and buffer.chain(frame, n) is not None]
    if len(left) == 1:
        name = object_name or _object_name(left[0])
        return PoseSource(topic=left[0]), name, f"object {name}: topic {left[0]}"
    if not left and len(framed) == 1:
        name = framed[0]
        return PoseSource(tf=(frame, name)), name, f"object {name}: tf {frame} -> {name}"
    found = f"pose topics {left}" if left else f"no pose topic; tf frames {sorted(names)}"
    raise SchemaError(
        log,
        f"cannot tell which is the object's pose ({found})",
        "set object: {topic: /NAME/pose} (or object: {tf: [map, FRAME]}) in a topic map "
        f"and pass it with --pipeline; {TOPIC_MAP_HINT.format(log=log)}",
    )


def _command_topic(reader: LogReader) -> str:
    """Return the robot's command topic: /cmd_vel, else the one Twist topic.

    Raises:
        SchemaError: when there is no /cmd_vel and not exactly one Twist topic.
    """
    twists = sorted(t for t, i in reader.topics.items() if kind_of(i.msgtype) is Kind.COMMAND)
    if topics.CMD_VEL in twists:
        return topics.CMD_VEL
    if len(twists) == 1:
        return twists[0]
    raise SchemaError(
        reader.path,
        f"cannot tell which topic is the robot's command (Twist topics {twists})",
        "set command: {topic: /NAME} in a topic map and pass it with --pipeline; "
        f"{TOPIC_MAP_HINT.format(log=reader.path)}",
    )


def pushlog_written(reader: LogReader) -> bool:
    """Return whether pushlog's recorder, executor or samples wrote the log (its metadata)."""
    return any(name == "pushlog" or name.startswith("pushlog.") for name in reader.metadata)


def topic_map_of(tm: TopicMap, reader: LogReader) -> tuple[TopicMap, Detected | None]:
    """Return the topic map to read ``reader`` with, and what was detected, if anything.

    A map given by a pipeline file is used as it is; without one (``tm.detect``) a log
    pushlog wrote is read in its canonical topics (the object its metadata names) and any
    other log has its roles detected (:func:`detect_topic_map`; ``--object`` narrows it).
    """
    if not tm.detect or pushlog_written(reader):
        return tm.for_log(reader.metadata), None
    found = detect_topic_map(reader, None if tm.object_from_log else tm.object_name)
    return found.topic_map, found


def topic_map_yaml(tm: TopicMap, comment: str = "") -> str:
    """Return a topic map as the YAML ``--pipeline`` reads (tf and topic sources)."""

    def source(src: PoseSource) -> dict[str, object]:
        if src.tf is not None:
            return {"tf": list(src.tf)}
        if src.topic is not None:
            return {"topic": src.topic}
        raise ValueError("only tf and topic sources are written")

    doc: dict[str, object] = {
        "frame": tm.frame,
        "robot": source(tm.robot),
        "object": {"name": tm.object_name, **source(tm.object)},
        "command": {"topic": tm.command},
        "events": {"topic": tm.events} if tm.events else None,
    }
    head = "".join(f"# {line}\n" for line in comment.splitlines())
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
