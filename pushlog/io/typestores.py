"""Typestores for reading and writing: ROS 2 Humble and ROS 1 Noetic, plus pushlog's types.

The ROS 1 Noetic store in rosbags lacks ``tf2_msgs/TFMessage`` and the legacy
``tf/tfMessage``; both are registered here, as is ``pushlog_msgs/msg/TrialEvent``.
"""

from __future__ import annotations

import hashlib
import json
from functools import cache
from importlib.resources import files

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from pushlog.io.lazystore import LazyTypestore, lazy_store

EVENT_MSGTYPE = "pushlog_msgs/msg/TrialEvent"
PLAN_STEP_MSGTYPE = "pushlog_msgs/msg/PlanStep"

_TF_MESSAGE = "geometry_msgs/TransformStamped[] transforms\n"


def event_msgdef() -> str:
    """Return the text of ``pushlog_msgs/msg/TrialEvent``."""
    return files("pushlog.io").joinpath("msg/TrialEvent.msg").read_text(encoding="utf-8")


def plan_step_msgdef(*, flat: bool = False) -> str:
    """Return the text of ``pushlog_msgs/msg/PlanStep`` (``flat``: as pushlog 0.1 wrote it)."""
    name = "msg/PlanStepFlat.msg" if flat else "msg/PlanStep.msg"
    return files("pushlog.io").joinpath(name).read_text(encoding="utf-8")


@cache
def ros2_typestore() -> Typestore:
    """Return the ROS 2 Humble typestore with pushlog's types registered."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    store.register(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    return store


@cache
def ros2_flat_plan_typestore() -> Typestore:
    """Return the ROS 2 store that reads plans written before PlanStep held Pose2D fields."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(plan_step_msgdef(flat=True), PLAN_STEP_MSGTYPE))
    return store


@cache
def ros1_typestore() -> Typestore:
    """Return the ROS 1 Noetic typestore with tf messages and pushlog's types registered."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types = {}
    types.update(get_types_from_msg(_TF_MESSAGE, "tf2_msgs/msg/TFMessage"))
    types.update(get_types_from_msg(_TF_MESSAGE, "tf/msg/tfMessage"))
    types.update(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    types.update(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    store.register(types)
    return store


# Perception messages the simulated sensors write. They are *not* in the reading stores:
# a log that holds them carries their definitions (MCAP schemas, bag connection headers),
# and pushlog reads them from there, as it would any lab's custom type.
ALVAR_MARKERS_MSGTYPE = "ar_track_alvar_msgs/msg/AlvarMarkers"
APRILTAG_ARRAY_MSGTYPE = "apriltag_msgs/msg/AprilTagDetectionArray"
_SENSING_MSGS = {
    "ar_track_alvar_msgs/msg/AlvarMarker": "AlvarMarker.msg",
    ALVAR_MARKERS_MSGTYPE: "AlvarMarkers.msg",
    "apriltag_msgs/msg/Point": "AprilTagPoint.msg",
    "apriltag_msgs/msg/AprilTagDetection": "AprilTagDetection.msg",
    APRILTAG_ARRAY_MSGTYPE: "AprilTagDetectionArray.msg",
}


def _sensing_types() -> dict[str, object]:
    types: dict[str, object] = {}
    for name, file in _SENSING_MSGS.items():
        text = files("pushlog.io").joinpath(f"msg/{file}").read_text(encoding="utf-8")
        types.update(get_types_from_msg(text, name))
    return types


def _own_texts_key() -> str:
    """A digest of the ``.msg`` texts of the types pushlog adds to the stores."""
    texts = [event_msgdef(), plan_step_msgdef()]
    texts += [
        files("pushlog.io").joinpath(f"msg/{f}").read_text("utf-8") for f in _SENSING_MSGS.values()
    ]
    return hashlib.sha256("\0".join(texts).encode()).hexdigest()[:16]


@cache
def ros2_writer_typestore() -> LazyTypestore:
    """Return the ROS 2 store the writer builds messages in: reading store + sensing types.

    Lazy (:mod:`pushlog.io.lazystore`): a type's class is built when it is first used.
    """
    return lazy_store(f"ros2_humble writer {_own_texts_key()}", _full_ros2_writer_typestore)


def _full_ros2_writer_typestore() -> Typestore:
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    store.register(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    store.register(_sensing_types())  # type: ignore[arg-type]
    return store


@cache
def ros1_writer_typestore() -> LazyTypestore:
    """Return the ROS 1 store the writer builds messages in: reading store + sensing types.

    Lazy, as :func:`ros2_writer_typestore`.
    """
    return lazy_store(f"ros1_noetic writer {_own_texts_key()}", _full_ros1_writer_typestore)


def _full_ros1_writer_typestore() -> Typestore:
    store = get_typestore(Stores.ROS1_NOETIC)
    types: dict[str, object] = {}
    types.update(get_types_from_msg(_TF_MESSAGE, "tf2_msgs/msg/TFMessage"))
    types.update(get_types_from_msg(_TF_MESSAGE, "tf/msg/tfMessage"))
    types.update(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    types.update(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    types.update(_sensing_types())
    store.register(types)  # type: ignore[arg-type]
    return store


def _ros1_name(msgtype: str) -> str:
    """``geometry_msgs/msg/Twist`` -> ``geometry_msgs/Twist``, ROS 1's spelling."""
    return msgtype.replace("/msg/", "/")


@cache
def _ros1_own_texts() -> dict[str, str]:
    """Each message type's own ``.msg`` text, comments included, by its ROS 1 name.

    The standard types' texts as ROS 1 distributes them (``msg/ros1_definitions.json``,
    written by ``tools/ros1_definitions.py`` from ROS 1's genpy classes); pushlog's and
    the sensing types' from the ``.msg`` files they are built from.
    """
    raw = files("pushlog.io").joinpath("msg/ros1_definitions.json").read_text(encoding="utf-8")
    texts: dict[str, str] = json.loads(raw)
    texts[_ros1_name(EVENT_MSGTYPE)] = event_msgdef()
    texts[_ros1_name(PLAN_STEP_MSGTYPE)] = plan_step_msgdef()
    for name, file in _SENSING_MSGS.items():
        texts[_ros1_name(name)] = (
            files("pushlog.io").joinpath(f"msg/{file}").read_text(encoding="utf-8")
        )
    return texts


def _ros1_depends(store: Typestore, msgtype: str) -> list[str]:
    """The message types ``msgtype`` embeds, depth first in field order (ROS 2 names)."""
    out: list[str] = []
    for _, field in store.fielddefs[msgtype][1]:
        node: object = field
        while isinstance(node, tuple) and node[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            node = node[1][0]  # an array's element type
        if not isinstance(node, tuple) or node[0] != Nodetype.NAME:
            continue
        name = str(node[1])
        if not name.startswith("builtin_interfaces/"):  # time, duration: ROS 1 builtins
            out.append(name)
            out.extend(_ros1_depends(store, name))
    return out


def ros1_full_text(store: Typestore, msgtype: str) -> str | None:
    """Return ``msgtype``'s definition as ROS 1's rosbag writes it in a connection header.

    That is genmsg's "full text": the type's own text with its comments, then each embedded
    type once, depth first in field order, each after a line of 80 ``=`` and
    ``MSG: package/Type``. ROS 1's ``rosbag check`` compares this text with the installed
    class's and asks for a migration when they differ, md5 sums equal or not; rosbags
    writes definitions without comments. None when a type's text is not known here (the
    caller then writes rosbags' definition, which has the same md5 sum).
    """
    texts = _ros1_own_texts()
    own = texts.get(_ros1_name(msgtype))
    if own is None or msgtype not in store.fielddefs:
        return None
    parts = [own]
    seen: set[str] = set()
    for dep in _ros1_depends(store, msgtype):
        name = _ros1_name(dep)
        if name in seen:
            continue
        seen.add(name)
        text = texts.get(name)
        if text is None:
            return None
        parts.append("=" * 80 + "\nMSG: " + name + "\n" + text)
    return "\n".join(parts)
