"""Canonical topics and frames of pushlog trial logs (REP-105 frames).

The recorder writes these; the default topic map reads them. A real robot's logs use their
own names, mapped in a topic-map YAML under ``pipelines/``.

======================  ===============================  ====================================
topic                   type                             content
======================  ===============================  ====================================
``/tf``                 ``tf2_msgs/msg/TFMessage``       ``map → base_link``, ``map → <object>``
``/tf_static``          ``tf2_msgs/msg/TFMessage``       fixed frames (sensors)
``/cmd_vel``            ``geometry_msgs/msg/Twist``      the robot's body-frame command
``/robot/pose``         ``geometry_msgs/msg/PoseStamped``  robot pose in ``map``
``/<object>/pose``      ``geometry_msgs/msg/PoseStamped``  object pose in ``map``
``/pushlog/markers``    ``visualization_msgs/msg/MarkerArray``  footprints for review
``/pushlog/events``     ``pushlog_msgs/msg/TrialEvent``  trial start/push start/…/at rest
``/pushlog/metadata``   ``std_msgs/msg/String``          JSON metadata (ROS 1 bags only)
======================  ===============================  ====================================
"""

from __future__ import annotations

from typing import Final

MAP_FRAME: Final = "map"
ODOM_FRAME: Final = "odom"
BASE_FRAME: Final = "base_link"

TF: Final = "/tf"
TF_STATIC: Final = "/tf_static"
CMD_VEL: Final = "/cmd_vel"
ROBOT_POSE: Final = "/robot/pose"
MARKERS: Final = "/pushlog/markers"
EVENTS: Final = "/pushlog/events"
METADATA: Final = "/pushlog/metadata"
MAP: Final = "/map"

# Published once and kept for late subscribers (ROS 2 transient_local, ROS 1 latched): a
# player re-offers them with that QoS, so a subscriber that joins later still gets them.
LATCHED: Final = frozenset({TF_STATIC, MAP, METADATA})

TF_MSGTYPE: Final = "tf2_msgs/msg/TFMessage"
TWIST_MSGTYPE: Final = "geometry_msgs/msg/Twist"
POSE_MSGTYPE: Final = "geometry_msgs/msg/PoseStamped"
MARKERS_MSGTYPE: Final = "visualization_msgs/msg/MarkerArray"
STRING_MSGTYPE: Final = "std_msgs/msg/String"


def object_pose_topic(object_name: str) -> str:
    """Return the canonical pose topic of an object, e.g. ``/chair/pose``."""
    return f"/{object_name}/pose"
