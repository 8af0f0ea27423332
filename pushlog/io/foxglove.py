"""Foxglove's own encoding: protobuf ``foxglove.*`` schemas in MCAP, JSON commands.

What a web tool or a Foxglove SDK script writes; pushlog reads such logs like any other
(``pushlog.io.reader``). Used for the shipped sample ``chair_pushes_foxglove.mcap``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.geometry import se2
from pushlog.io import topics


def _messages(
    t_ns: Sequence[int],
    robot: Sequence[npt.ArrayLike],
    obj: Sequence[npt.ArrayLike],
    object_name: str,
) -> Iterator[tuple[str, int, Any]]:
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms  # noqa: PLC0415
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame  # noqa: PLC0415

    for k, t in enumerate(t_ns):
        sec, nsec = divmod(t, 1_000_000_000)
        tfs = FrameTransforms()
        for child, pose in (
            (topics.BASE_FRAME, np.asarray(robot[k])),
            (object_name, np.asarray(obj[k])),
        ):
            ft = tfs.transforms.add()
            ft.timestamp.seconds, ft.timestamp.nanos = sec, nsec
            ft.parent_frame_id, ft.child_frame_id = topics.MAP_FRAME, child
            ft.translation.x, ft.translation.y = float(pose[0]), float(pose[1])
            q = se2.quaternion_from_yaw(pose[2])
            ft.rotation.z, ft.rotation.w = float(q[2]), float(q[3])
        yield topics.TF, t, tfs
        pif = PoseInFrame()
        pif.timestamp.seconds, pif.timestamp.nanos = sec, nsec
        pif.frame_id = topics.MAP_FRAME
        pif.pose.position.x, pif.pose.position.y = (
            float(np.asarray(obj[k])[0]),
            float(np.asarray(obj[k])[1]),
        )
        q = se2.quaternion_from_yaw(np.asarray(obj[k])[2])
        pif.pose.orientation.z, pif.pose.orientation.w = float(q[2]), float(q[3])
        yield topics.object_pose_topic(object_name), t, pif


def write_foxglove_session(
    path: Path,
    t_ns: Sequence[int],
    robot: Sequence[npt.ArrayLike],
    obj: Sequence[npt.ArrayLike],
    command: Sequence[tuple[float, float, float]],
    object_name: str,
) -> None:
    """Write poses (tf and the object's PoseInFrame) and every other stamp's command."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms  # noqa: PLC0415
    from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame  # noqa: PLC0415
    from mcap.writer import Writer as McapWriter  # noqa: PLC0415
    from mcap_protobuf.schema import build_file_descriptor_set  # noqa: PLC0415

    with path.open("wb") as f:
        writer = McapWriter(f)
        writer.start(profile="", library=f"pushlog {pushlog.__version__} samples")
        channels: dict[str, int] = {}
        for topic, cls in (
            (topics.TF, FrameTransforms),
            (topics.object_pose_topic(object_name), PoseInFrame),
        ):
            sid = writer.register_schema(
                name=cls.DESCRIPTOR.full_name,
                encoding="protobuf",
                data=build_file_descriptor_set(cls).SerializeToString(),
            )
            channels[topic] = writer.register_channel(
                topic=topic, message_encoding="protobuf", schema_id=sid
            )
        twist_schema = writer.register_schema(
            name="geometry_msgs/msg/Twist",
            encoding="jsonschema",
            data=json.dumps(
                {
                    "type": "object",
                    "properties": {"linear": {"type": "object"}, "angular": {"type": "object"}},
                }
            ).encode(),
        )
        channels[topics.CMD_VEL] = writer.register_channel(
            topic=topics.CMD_VEL, message_encoding="json", schema_id=twist_schema
        )
        for k, (topic, t, msg) in enumerate(_messages(t_ns, robot, obj, object_name)):
            data = msg.SerializeToString()
            writer.add_message(channels[topic], log_time=t, data=data, publish_time=t)
            if k % 2 == 0:
                c = command[k // 2]
                data = {
                    "linear": {"x": c[0], "y": c[1], "z": 0.0},
                    "angular": {"x": 0.0, "y": 0.0, "z": c[2]},
                }
                writer.add_message(
                    channels[topics.CMD_VEL],
                    log_time=t,
                    data=json.dumps(data).encode(),
                    publish_time=t,
                )
        writer.finish()  # type: ignore[no-untyped-call]
