"""Typestores for reading and writing: ROS 2 Humble and ROS 1 Noetic, plus pushlog's types.

The ROS 1 Noetic store in rosbags lacks ``tf2_msgs/TFMessage`` and the legacy
``tf/tfMessage``; both are registered here, as is ``pushlog_msgs/msg/TrialEvent``.
"""

from __future__ import annotations

from functools import cache
from importlib.resources import files

from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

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


@cache
def ros2_writer_typestore() -> Typestore:
    """Return the ROS 2 store the writer builds messages in: reading store + sensing types."""
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    store.register(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    store.register(_sensing_types())  # type: ignore[arg-type]
    return store


@cache
def ros1_writer_typestore() -> Typestore:
    """Return the ROS 1 store the writer builds messages in: reading store + sensing types."""
    store = get_typestore(Stores.ROS1_NOETIC)
    types: dict[str, object] = {}
    types.update(get_types_from_msg(_TF_MESSAGE, "tf2_msgs/msg/TFMessage"))
    types.update(get_types_from_msg(_TF_MESSAGE, "tf/msg/tfMessage"))
    types.update(get_types_from_msg(event_msgdef(), EVENT_MSGTYPE))
    types.update(get_types_from_msg(plan_step_msgdef(), PLAN_STEP_MSGTYPE))
    types.update(_sensing_types())
    store.register(types)  # type: ignore[arg-type]
    return store
