"""Build ROS messages (rosbags dataclasses) for the writers, in a ROS 1 or ROS 2 typestore.

The same builder serves all three output formats: the ROS 2 typestore for MCAP and ROS 2
bags, the ROS 1 typestore (whose ``Header`` has a ``seq``) for ROS 1 bags.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from rosbags.typesys.store import Typestore

from pushlog.geometry.se2 import quaternion_from_yaw

_NUMPY_OF = {
    "bool": np.bool_,
    "int8": np.int8,
    "uint8": np.uint8,
    "byte": np.uint8,
    "char": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}

_NODE_BASE, _NODE_NAME, _NODE_ARRAY, _NODE_SEQUENCE = 1, 2, 3, 4


def _default_of(store: Typestore, node: tuple[Any, Any]) -> Any:  # noqa: ANN401 - any ROS value
    kind, arg = int(node[0]), node[1]
    if kind == _NODE_BASE:
        name = arg[0]
        if name == "string":
            return ""
        if name == "bool":
            return False
        if name in {"float32", "float64"}:
            return 0.0
        return 0
    if kind == _NODE_NAME:
        return default_message(store, arg)
    inner, length = arg
    if int(inner[0]) == _NODE_BASE and inner[1][0] in _NUMPY_OF:
        return np.zeros(length if kind == _NODE_ARRAY else 0, dtype=_NUMPY_OF[inner[1][0]])
    if kind == _NODE_ARRAY:
        return [_default_of(store, inner) for _ in range(length)]
    return []


def default_message(store: Typestore, msgtype: str, **fields: Any) -> Any:  # noqa: ANN401
    """Return a ``msgtype`` message with every field zero/empty, then ``fields`` set.

    rosbags' message classes require every field; this fills them from the typestore's field
    definitions, recursively, so callers only name what they mean.
    """
    _, fielddefs = store.fielddefs[msgtype]
    values = {  # a default only where no value is given: a plan file writes ~400 markers
        name: fields[name] if name in fields else _default_of(store, node)
        for name, node in fielddefs
    }
    unknown = set(fields) - set(values)
    if unknown:
        raise KeyError(f"{msgtype} has no field(s) {sorted(unknown)}; it has {sorted(values)}")
    return store.types[msgtype](**values)


def stamp(store: Typestore, t_ns: int) -> Any:  # noqa: ANN401
    """Return a ``builtin_interfaces/msg/Time`` for ``t_ns`` (exact to the nanosecond)."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def header(store: Typestore, t_ns: int, frame_id: str) -> Any:  # noqa: ANN401
    """Return a ``std_msgs/msg/Header`` (with ``seq`` = 0 in a ROS 1 store)."""
    return default_message(
        store, "std_msgs/msg/Header", stamp=stamp(store, t_ns), frame_id=frame_id
    )


def pose3(store: Typestore, planar: npt.ArrayLike, z: float = 0.0) -> Any:  # noqa: ANN401
    """Return a ``geometry_msgs/msg/Pose`` for a planar pose (x, y, theta) at height ``z``."""
    p = np.asarray(planar, dtype=np.float64)
    q = quaternion_from_yaw(p[2])
    t = store.types
    return t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=float(p[0]), y=float(p[1]), z=float(z)),
        orientation=t["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        ),
    )


def transform_stamped(
    store: Typestore, t_ns: int, parent: str, child: str, planar: npt.ArrayLike
) -> Any:  # noqa: ANN401
    """Return a ``geometry_msgs/msg/TransformStamped`` of ``child`` in ``parent``."""
    p = np.asarray(planar, dtype=np.float64)
    q = quaternion_from_yaw(p[2])
    t = store.types
    return t["geometry_msgs/msg/TransformStamped"](
        header=header(store, t_ns, parent),
        child_frame_id=child,
        transform=t["geometry_msgs/msg/Transform"](
            translation=t["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]), z=0.0),
            rotation=t["geometry_msgs/msg/Quaternion"](
                x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
            ),
        ),
    )


def tf_message(
    store: Typestore, t_ns: int, transforms: list[tuple[str, str, npt.ArrayLike]]
) -> Any:  # noqa: ANN401
    """Return a ``tf2_msgs/msg/TFMessage`` of (parent, child, planar pose) triples."""
    return store.types["tf2_msgs/msg/TFMessage"](
        transforms=[transform_stamped(store, t_ns, p, c, pose) for p, c, pose in transforms]
    )


def pose_stamped(store: Typestore, t_ns: int, frame_id: str, planar: npt.ArrayLike) -> Any:  # noqa: ANN401
    """Return a ``geometry_msgs/msg/PoseStamped``."""
    return store.types["geometry_msgs/msg/PoseStamped"](
        header=header(store, t_ns, frame_id), pose=pose3(store, planar)
    )


def pose_with_covariance_stamped(
    store: Typestore,
    t_ns: int,
    frame_id: str,
    planar: npt.ArrayLike,
    cov_xytheta: npt.ArrayLike,
) -> Any:  # noqa: ANN401
    """Return a ``PoseWithCovarianceStamped``; the planar 3×3 covariance fills x, y, yaw."""
    c3 = np.asarray(cov_xytheta, dtype=np.float64).reshape(3, 3)
    c6 = np.zeros((6, 6))
    idx = [0, 1, 5]
    c6[np.ix_(idx, idx)] = c3
    t = store.types
    return t["geometry_msgs/msg/PoseWithCovarianceStamped"](
        header=header(store, t_ns, frame_id),
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=pose3(store, planar), covariance=c6.reshape(36)
        ),
    )


def twist(store: Typestore, command: npt.ArrayLike) -> Any:  # noqa: ANN401
    """Return a ``geometry_msgs/msg/Twist`` for a planar command (vx, vy, omega)."""
    c = np.asarray(command, dtype=np.float64)
    v3 = store.types["geometry_msgs/msg/Vector3"]
    return store.types["geometry_msgs/msg/Twist"](
        linear=v3(x=float(c[0]), y=float(c[1]), z=0.0),
        angular=v3(x=0.0, y=0.0, z=float(c[2])),
    )


def string(store: Typestore, text: str) -> Any:  # noqa: ANN401
    """Return a ``std_msgs/msg/String``."""
    return store.types["std_msgs/msg/String"](data=text)


@dataclass(frozen=True, slots=True)
class MarkerSpec:
    """A review shape: a closed outline (LINE_STRIP) or a text label in a frame.

    ``points`` (K, 2) metres in ``frame_id``; ``rgba`` 0..1.
    """

    namespace: str
    marker_id: int
    frame_id: str
    points: tuple[tuple[float, float], ...]
    rgba: tuple[float, float, float, float] = (0.2, 0.6, 1.0, 1.0)
    width: float = 0.02
    text: str = ""
    z: float = 0.0


_LINE_STRIP = 4
_TEXT_VIEW_FACING = 9


def marker_array(store: Typestore, t_ns: int, specs: list[MarkerSpec]) -> Any:  # noqa: ANN401
    """Return a ``visualization_msgs/msg/MarkerArray`` of outlines and labels."""
    t = store.types
    markers = []
    for spec in specs:
        r, g, b, a = spec.rgba
        color = t["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a)
        if spec.text:
            x, y = spec.points[0] if spec.points else (0.0, 0.0)
            markers.append(
                default_message(
                    store,
                    "visualization_msgs/msg/Marker",
                    header=header(store, t_ns, spec.frame_id),
                    ns=spec.namespace,
                    id=spec.marker_id,
                    type=_TEXT_VIEW_FACING,
                    pose=pose3(store, (x, y, 0.0), z=spec.z),
                    scale=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.2),
                    color=color,
                    text=spec.text,
                    frame_locked=True,
                )
            )
            continue
        pts = list(spec.points)
        if pts and pts[0] != pts[-1]:
            pts.append(pts[0])
        markers.append(
            default_message(
                store,
                "visualization_msgs/msg/Marker",
                header=header(store, t_ns, spec.frame_id),
                ns=spec.namespace,
                id=spec.marker_id,
                type=_LINE_STRIP,
                pose=pose3(store, (0.0, 0.0, 0.0), z=spec.z),
                scale=t["geometry_msgs/msg/Vector3"](x=spec.width, y=0.0, z=0.0),
                color=color,
                points=[
                    t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0) for x, y in pts
                ],
                frame_locked=True,
            )
        )
    return t["visualization_msgs/msg/MarkerArray"](markers=markers)


def trial_event(
    store: Typestore,
    t_ns: int,
    kind: int,
    object_name: str,
    configuration: int,
    trial: int,
    detail: str = "",
) -> Any:  # noqa: ANN401
    """Return a ``pushlog_msgs/msg/TrialEvent``."""
    return store.types["pushlog_msgs/msg/TrialEvent"](
        header=header(store, t_ns, object_name),
        kind=kind,
        object=object_name,
        configuration=configuration,
        trial=trial,
        detail=detail,
    )


Transform3 = tuple[str, str, tuple[float, float, float], tuple[float, float, float, float]]


def pose_xyzq(
    store: Typestore, xyz: tuple[float, float, float], q: tuple[float, float, float, float]
) -> Any:  # noqa: ANN401
    """Return a ``geometry_msgs/msg/Pose`` from a translation and a quaternion (x, y, z, w)."""
    t = store.types
    return t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
        orientation=t["geometry_msgs/msg/Quaternion"](
            x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
        ),
    )


def tf_message_3d(store: Typestore, t_ns: int, transforms: list[Transform3]) -> Any:  # noqa: ANN401
    """Return a ``tf2_msgs/msg/TFMessage`` of (parent, child, xyz, quaternion) transforms."""
    t = store.types
    return t["tf2_msgs/msg/TFMessage"](
        transforms=[
            t["geometry_msgs/msg/TransformStamped"](
                header=header(store, t_ns, parent),
                child_frame_id=child,
                transform=t["geometry_msgs/msg/Transform"](
                    translation=t["geometry_msgs/msg/Vector3"](
                        x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])
                    ),
                    rotation=t["geometry_msgs/msg/Quaternion"](
                        x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
                    ),
                ),
            )
            for parent, child, xyz, q in transforms
        ]
    )


def alvar_markers(
    store: Typestore,
    t_ns: int,
    frame_id: str,
    markers: list[tuple[int, tuple[float, float, float], tuple[float, float, float, float]]],
) -> Any:  # noqa: ANN401
    """Return ``ar_track_alvar_msgs/msg/AlvarMarkers`` of (id, xyz, quaternion) in a frame."""
    t = store.types
    return t["ar_track_alvar_msgs/msg/AlvarMarkers"](
        header=header(store, t_ns, frame_id),
        markers=[
            t["ar_track_alvar_msgs/msg/AlvarMarker"](
                header=header(store, t_ns, frame_id),
                id=int(i),
                confidence=0,
                pose=t["geometry_msgs/msg/PoseStamped"](
                    header=header(store, t_ns, frame_id), pose=pose_xyzq(store, xyz, q)
                ),
            )
            for i, xyz, q in markers
        ],
    )


def apriltag_detections(store: Typestore, t_ns: int, frame_id: str, ids: list[int]) -> Any:  # noqa: ANN401
    """Return ``apriltag_msgs/msg/AprilTagDetectionArray`` naming the detected tag ids."""
    return store.types["apriltag_msgs/msg/AprilTagDetectionArray"](
        header=header(store, t_ns, frame_id),
        detections=[
            default_message(
                store,
                "apriltag_msgs/msg/AprilTagDetection",
                family="36h11",
                id=int(i),
                homography=np.zeros(9),
            )
            for i in ids
        ],
    )


POINTFIELD_FLOAT32 = 7  # sensor_msgs/msg/PointField.FLOAT32


def point_cloud2(store: Typestore, t_ns: int, frame_id: str, points: npt.ArrayLike) -> Any:  # noqa: ANN401
    """Return an unorganised ``sensor_msgs/msg/PointCloud2`` of x, y, z (float32)."""
    xyz = np.ascontiguousarray(np.asarray(points, dtype="<f4").reshape(-1, 3))
    t = store.types
    fields = [
        t["sensor_msgs/msg/PointField"](
            name=name, offset=4 * k, datatype=POINTFIELD_FLOAT32, count=1
        )
        for k, name in enumerate("xyz")
    ]
    return t["sensor_msgs/msg/PointCloud2"](
        header=header(store, t_ns, frame_id),
        height=1,
        width=len(xyz),
        fields=fields,
        is_bigendian=False,
        point_step=12,
        row_step=12 * len(xyz),
        data=np.frombuffer(xyz.tobytes(), dtype=np.uint8),
        is_dense=True,
    )


def read_review_markers(
    path: Path,
) -> tuple[dict[str, list[list[tuple[float, float]]]], list[float]]:
    """Return the map-frame outlines of the review markers by namespace, and the d² values."""
    out: dict[str, list[list[tuple[float, float]]]] = {}
    values: list[float] = []
    wanted = {
        "/pushlog/plan/markers",
        "/pushlog/execute/expected",
        "/pushlog/execute/scene",
        "/pushlog/execute/d2",
    }
    from rosbags.highlevel import AnyReader  # noqa: PLC0415

    from pushlog.io.typestores import ros2_typestore  # noqa: PLC0415

    with AnyReader([path], default_typestore=ros2_typestore()) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _t, raw in reader.messages(connections=conns):
            if conn.topic not in wanted:  # be strict about what came back
                continue
            msg: Any = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/pushlog/execute/d2":
                values.append(float(np.asarray(msg.data).reshape(-1)[0]))
                continue
            for mk in msg.markers:
                if mk.type == 4 and mk.header.frame_id == "map":  # LINE_STRIP in map
                    kind = str(mk.ns).split("/")[0]
                    out.setdefault(kind, []).append([(float(p.x), float(p.y)) for p in mk.points])
    return out, values
