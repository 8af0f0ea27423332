"""Turn messages of the supported types into pushlog's flat samples.

Supported (ROS 1 and ROS 2 names, Foxglove protobuf and JSON schemas):

* transforms: ``tf2_msgs/msg/TFMessage``, ``tf/msg/tfMessage``,
  ``geometry_msgs/msg/TransformStamped``, ``foxglove.FrameTransform``, ``foxglove.FrameTransforms``
* poses: ``geometry_msgs/msg/PoseStamped``, ``geometry_msgs/msg/PoseWithCovarianceStamped``,
  ``nav_msgs/msg/Odometry``, ``foxglove.PoseInFrame``
* commands: ``geometry_msgs/msg/Twist`` (stamped with the log time),
  ``geometry_msgs/msg/TwistStamped``
* events: ``pushlog_msgs/msg/TrialEvent``
* point clouds: ``sensor_msgs/msg/PointCloud2`` (x, y, z of any layout)

Every sample is a :class:`FrameSample`: the pose of ``child`` in ``parent`` at ``t_ns``.

The hot types (TFMessage, PoseStamped, Twist, TwistStamped) have fixed layouts; they are
parsed from CDR and ROS 1 bytes with ``struct`` at known offsets, because rosbags' generic
deserialiser builds a dataclass tree per message and costs about 40 % of a bare MCAP read
(measured in ``benchmarks/bench_io.py``). Everything else goes through rosbags or the MCAP
decoders and is read from the resulting objects.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from enum import Enum
from typing import Any, NamedTuple

import numpy as np

from pushlog.types import TrialEvent


class Kind(Enum):
    """What pushlog reads from a message type."""

    TRANSFORMS = "transforms"
    POSE = "pose"
    COMMAND = "command"
    EVENT = "event"
    CLOUD = "cloud"


class FrameSample(NamedTuple):
    """Pose of ``child`` in ``parent`` at ``t_ns``: translation (m) and quaternion (x, y, z, w).

    ``cov_xyyaw`` holds the planar 3×3 covariance (row-major, 9 values) when the message
    carries one, else is empty.
    """

    t_ns: int
    parent: str
    child: str
    tx: float
    ty: float
    tz: float
    qx: float
    qy: float
    qz: float
    qw: float
    cov_xyyaw: tuple[float, ...] = ()


class CommandSample(NamedTuple):
    """A body-frame velocity command at ``t_ns``."""

    t_ns: int
    vx: float
    vy: float
    wz: float


class CloudSample(NamedTuple):
    """A point cloud at ``t_ns`` in ``frame``: its finite points (N, 3) as float64."""

    t_ns: int
    frame: str
    points: Any  # numpy (N, 3) float64 (Any: NamedTuple fields cannot be generic arrays here)


Sample = FrameSample | CommandSample | TrialEvent | CloudSample

_KINDS: dict[str, Kind] = {
    "tf2_msgs/msg/TFMessage": Kind.TRANSFORMS,
    "tf/msg/tfMessage": Kind.TRANSFORMS,
    "geometry_msgs/msg/TransformStamped": Kind.TRANSFORMS,
    "foxglove.FrameTransform": Kind.TRANSFORMS,
    "foxglove.FrameTransforms": Kind.TRANSFORMS,
    # fiducial detections are transforms camera -> marker, named as ar_track_alvar's tf
    "ar_track_alvar_msgs/msg/AlvarMarkers": Kind.TRANSFORMS,
    "geometry_msgs/msg/PoseStamped": Kind.POSE,
    "geometry_msgs/msg/PoseWithCovarianceStamped": Kind.POSE,
    "nav_msgs/msg/Odometry": Kind.POSE,
    "foxglove.PoseInFrame": Kind.POSE,
    "geometry_msgs/msg/Twist": Kind.COMMAND,
    "geometry_msgs/msg/TwistStamped": Kind.COMMAND,
    "pushlog_msgs/msg/TrialEvent": Kind.EVENT,
    "sensor_msgs/msg/PointCloud2": Kind.CLOUD,
}

SUPPORTED_TYPES = tuple(sorted(_KINDS))


def normalize_msgtype(name: str) -> str:
    """Return the ``pkg/msg/Type`` spelling of ROS type names (``pkg/Type`` from ROS 1 tools)."""
    parts = name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


def kind_of(msgtype: str) -> Kind | None:
    """Return what pushlog reads from ``msgtype``, or ``None`` if it cannot use it."""
    return _KINDS.get(normalize_msgtype(msgtype))


# ----------------------------------------------------------------------------------------
# Objects from rosbags, mcap_ros2, protobuf or JSON dicts


def _f(obj: Any, name: str) -> Any:  # noqa: ANN401 - any decoded message
    if isinstance(obj, dict):
        return obj[name]
    return getattr(obj, name)


def _has(obj: Any, name: str) -> bool:  # noqa: ANN401
    if isinstance(obj, dict):
        return name in obj
    return hasattr(obj, name)


def _stamp_ns(t: Any) -> int:  # noqa: ANN401
    """Read ROS ``(sec, nanosec)``, protobuf ``(seconds, nanos)`` or JSON ``(sec, nsec)``."""
    for s_name, n_name in (("sec", "nanosec"), ("seconds", "nanos"), ("sec", "nsec")):
        if _has(t, s_name) and _has(t, n_name):
            return int(_f(t, s_name)) * 1_000_000_000 + int(_f(t, n_name))
    raise ValueError(f"cannot read a timestamp from {t!r}")


def _num(v: Any, name: str) -> float:  # noqa: ANN401
    return float(_f(v, name)) if _has(v, name) else 0.0  # protobuf/JSON omit zero fields


def _xyz(v: Any) -> tuple[float, float, float]:  # noqa: ANN401
    return (_num(v, "x"), _num(v, "y"), _num(v, "z"))


def _xyzw(v: Any) -> tuple[float, float, float, float]:  # noqa: ANN401
    return (_num(v, "x"), _num(v, "y"), _num(v, "z"), _num(v, "w"))


def _planar_cov(cov36: Any) -> tuple[float, ...]:  # noqa: ANN401
    c = [float(x) for x in cov36]
    idx = (0, 1, 5)
    return tuple(c[6 * i + j] for i in idx for j in idx)


Pose7 = tuple[float, float, float, float, float, float, float]


def _frame(
    t_ns: int, parent: str, child: str, v: Pose7, cov: tuple[float, ...] = ()
) -> FrameSample:
    return FrameSample(t_ns, parent, child, v[0], v[1], v[2], v[3], v[4], v[5], v[6], cov)


def _pose(pose: Any) -> Pose7:  # noqa: ANN401
    return (*_xyz(_f(pose, "position")), *_xyzw(_f(pose, "orientation")))


def _transform_stamped(obj: Any) -> FrameSample:  # noqa: ANN401
    hdr = _f(obj, "header")
    tr = _f(obj, "transform")
    return _frame(
        _stamp_ns(_f(hdr, "stamp")),
        str(_f(hdr, "frame_id")),
        str(_f(obj, "child_frame_id")),
        (*_xyz(_f(tr, "translation")), *_xyzw(_f(tr, "rotation"))),
    )


def _foxglove_transform(obj: Any) -> FrameSample:  # noqa: ANN401
    return _frame(
        _stamp_ns(_f(obj, "timestamp")),
        str(_f(obj, "parent_frame_id")),
        str(_f(obj, "child_frame_id")),
        (*_xyz(_f(obj, "translation")), *_xyzw(_f(obj, "rotation"))),
    )


def _header(obj: Any) -> tuple[int, str]:  # noqa: ANN401
    hdr = _f(obj, "header")
    return _stamp_ns(_f(hdr, "stamp")), str(_f(hdr, "frame_id"))


def _command(t_ns: int, twist: Any) -> CommandSample:  # noqa: ANN401
    lin, ang = _xyz(_f(twist, "linear")), _xyz(_f(twist, "angular"))
    return CommandSample(t_ns, lin[0], lin[1], ang[2])


ALVAR_FRAME_PREFIX = "ar_marker_"


def _alvar_marker(marker: Any) -> FrameSample:  # noqa: ANN401
    """Return an AlvarMarker as the transform ar_track_alvar broadcasts: camera -> ar_marker_ID."""
    pose = _f(marker, "pose")
    t_ns, frame = _header(pose)
    if not frame:
        t_ns, frame = _header(marker)
    return _frame(
        t_ns, frame, f"{ALVAR_FRAME_PREFIX}{int(_f(marker, 'id'))}", _pose(_f(pose, "pose"))
    )


# PointField datatypes (sensor_msgs/msg/PointField) as numpy type codes
_POINTFIELD_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _point_cloud2(obj: Any) -> CloudSample:  # noqa: ANN401
    """Read x, y, z of every point whatever the cloud's layout; drop non-finite points.

    Written here (a structured numpy dtype over the data bytes) because the ROS helper,
    sensor_msgs_py.point_cloud2, ships only with ROS, not on PyPI.
    """
    t_ns, frame = _header(obj)
    order = ">" if bool(_f(obj, "is_bigendian")) else "<"
    fields = {str(_f(f, "name")): f for f in _f(obj, "fields")}
    missing = [c for c in "xyz" if c not in fields]
    if missing:
        raise ValueError(f"PointCloud2 has no field {missing[0]!r} (fields {sorted(fields)})")
    names, formats, offsets = [], [], []
    for c in "xyz":
        f = fields[c]
        code = _POINTFIELD_TYPES.get(int(_f(f, "datatype")))
        if code is None:
            raise ValueError(f"PointCloud2 field {c!r} has datatype {int(_f(f, 'datatype'))}")
        names.append(c)
        formats.append(order + code)
        offsets.append(int(_f(f, "offset")))
    step = int(_f(obj, "point_step"))
    n = int(_f(obj, "width")) * int(_f(obj, "height"))
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step})
    raw = _f(obj, "data")
    buf = raw.tobytes() if hasattr(raw, "tobytes") else bytes(raw)
    row_step = int(_f(obj, "row_step"))
    height = int(_f(obj, "height"))
    if height > 1 and row_step != step * int(_f(obj, "width")):  # padded rows
        width = int(_f(obj, "width"))
        buf = b"".join(buf[r * row_step : r * row_step + step * width] for r in range(height))
    if len(buf) < n * step:
        raise ValueError(f"PointCloud2 data holds {len(buf)} bytes, {n} points need {n * step}")
    pts = np.frombuffer(buf, dtype=dtype, count=n)
    xyz = np.column_stack([pts["x"], pts["y"], pts["z"]]).astype(np.float64)
    return CloudSample(t_ns, frame.lstrip("/"), xyz[np.isfinite(xyz).all(axis=1)])


def _pose_samples(name: str, obj: Any, topic: str) -> list[Sample]:  # noqa: ANN401
    if name == "geometry_msgs/msg/PoseStamped":
        return [_frame(*_header(obj), topic, _pose(_f(obj, "pose")))]
    if name == "geometry_msgs/msg/PoseWithCovarianceStamped":
        pwc = _f(obj, "pose")
        cov = _planar_cov(_f(pwc, "covariance"))
        return [_frame(*_header(obj), topic, _pose(_f(pwc, "pose")), cov)]
    if name == "nav_msgs/msg/Odometry":
        pwc = _f(obj, "pose")
        child = str(_f(obj, "child_frame_id")) or topic
        cov = _planar_cov(_f(pwc, "covariance"))
        return [_frame(*_header(obj), child, _pose(_f(pwc, "pose")), cov)]
    if name == "foxglove.PoseInFrame":
        t = _stamp_ns(_f(obj, "timestamp"))
        return [_frame(t, str(_f(obj, "frame_id")), topic, _pose(_f(obj, "pose")))]
    return []


def samples_from_object(msgtype: str, obj: Any, log_time_ns: int, topic: str) -> list[Sample]:  # noqa: ANN401
    """Return the samples of a decoded message (any of the supported types).

    Pose messages without a child frame (PoseStamped, PoseInFrame …) take the topic name as
    their child, so that a pose topic and a tf frame are addressed the same way.
    """
    name = normalize_msgtype(msgtype)
    kind = _KINDS.get(name)
    if kind is Kind.POSE:
        return _pose_samples(name, obj, topic)
    if name in {"tf2_msgs/msg/TFMessage", "tf/msg/tfMessage"}:
        return [_transform_stamped(x) for x in _f(obj, "transforms")]
    if name == "geometry_msgs/msg/TransformStamped":
        return [_transform_stamped(obj)]
    if name == "ar_track_alvar_msgs/msg/AlvarMarkers":
        return [_alvar_marker(x) for x in _f(obj, "markers")]
    if name == "foxglove.FrameTransform":
        return [_foxglove_transform(obj)]
    if name == "foxglove.FrameTransforms":
        return [_foxglove_transform(x) for x in _f(obj, "transforms")]
    if name == "geometry_msgs/msg/Twist":
        return [_command(log_time_ns, obj)]
    if name == "geometry_msgs/msg/TwistStamped":
        return [_command(_header(obj)[0], _f(obj, "twist"))]
    if name == "sensor_msgs/msg/PointCloud2":
        return [_point_cloud2(obj)]
    if name == "pushlog_msgs/msg/TrialEvent":
        return [
            TrialEvent(
                t_ns=_header(obj)[0],
                kind=int(_f(obj, "kind")),
                object_name=str(_f(obj, "object")),
                configuration=int(_f(obj, "configuration")),
                trial=int(_f(obj, "trial")),
                detail=str(_f(obj, "detail")),
            )
        ]
    return []


# ----------------------------------------------------------------------------------------
# Fast paths on raw bytes

_U32 = struct.Struct("<I")
_TIME_CDR = struct.Struct("<iI")
_TIME_ROS1 = struct.Struct("<II")
_D3 = struct.Struct("<3d")
_D6 = struct.Struct("<6d")
_D7 = struct.Struct("<7d")

RawDecoder = Callable[[bytes | memoryview, int, str], list[Sample]]


def _cdr_string(buf: bytes | memoryview, pos: int) -> tuple[str, int]:
    # CDR strings: uint32 length (including the NUL), bytes, aligned to 4 before the length.
    pos += -(pos - 4) % 4
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    return bytes(buf[pos : pos + n - 1]).decode(), pos + n


def _cdr_header(buf: bytes | memoryview, pos: int) -> tuple[int, str, int]:
    pos += -(pos - 4) % 4
    sec, nsec = _TIME_CDR.unpack_from(buf, pos)
    frame, pos = _cdr_string(buf, pos + 8)
    return sec * 1_000_000_000 + nsec, frame, pos


def _align8(pos: int) -> int:
    return pos + (-(pos - 4) % 8)  # CDR alignment is relative to the end of the 4-byte header


def _cdr_tf(buf: bytes | memoryview, _log_time: int, _topic: str) -> list[Sample]:
    (count,) = _U32.unpack_from(buf, 4)
    pos = 8
    out: list[Sample] = []
    for _ in range(count):
        t, parent, pos = _cdr_header(buf, pos)
        child, pos = _cdr_string(buf, pos)
        pos = _align8(pos)
        v = _D7.unpack_from(buf, pos)
        pos += 56
        out.append(FrameSample(t, parent, child, *v))
    return out


def _cdr_pose_stamped(buf: bytes | memoryview, _log_time: int, topic: str) -> list[Sample]:
    t, frame, pos = _cdr_header(buf, 4)
    v = _D7.unpack_from(buf, _align8(pos))
    return [FrameSample(t, frame, topic, *v)]


def _cdr_twist(buf: bytes | memoryview, log_time: int, _topic: str) -> list[Sample]:
    v = _D6.unpack_from(buf, 4)
    return [CommandSample(log_time, v[0], v[1], v[5])]


def _cdr_twist_stamped(buf: bytes | memoryview, _log_time: int, _topic: str) -> list[Sample]:
    t, _frame, pos = _cdr_header(buf, 4)
    v = _D6.unpack_from(buf, _align8(pos))
    return [CommandSample(t, v[0], v[1], v[5])]


def _ros1_string(buf: bytes | memoryview, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    pos += 4
    return bytes(buf[pos : pos + n]).decode(), pos + n


def _ros1_header(buf: bytes | memoryview, pos: int) -> tuple[int, str, int]:
    sec, nsec = _TIME_ROS1.unpack_from(buf, pos + 4)  # skip seq
    frame, pos = _ros1_string(buf, pos + 12)
    return sec * 1_000_000_000 + nsec, frame, pos


def _ros1_tf(buf: bytes | memoryview, _log_time: int, _topic: str) -> list[Sample]:
    (count,) = _U32.unpack_from(buf, 0)
    pos = 4
    out: list[Sample] = []
    for _ in range(count):
        t, parent, pos = _ros1_header(buf, pos)
        child, pos = _ros1_string(buf, pos)
        v = _D7.unpack_from(buf, pos)
        pos += 56
        out.append(FrameSample(t, parent, child, *v))
    return out


def _ros1_pose_stamped(buf: bytes | memoryview, _log_time: int, topic: str) -> list[Sample]:
    t, frame, pos = _ros1_header(buf, 0)
    return [FrameSample(t, frame, topic, *_D7.unpack_from(buf, pos))]


def _ros1_twist(buf: bytes | memoryview, log_time: int, _topic: str) -> list[Sample]:
    v = _D6.unpack_from(buf, 0)
    return [CommandSample(log_time, v[0], v[1], v[5])]


def _ros1_twist_stamped(buf: bytes | memoryview, _log_time: int, _topic: str) -> list[Sample]:
    t, _frame, pos = _ros1_header(buf, 0)
    v = _D6.unpack_from(buf, pos)
    return [CommandSample(t, v[0], v[1], v[5])]


_CDR_FAST: dict[str, RawDecoder] = {
    "tf2_msgs/msg/TFMessage": _cdr_tf,
    "geometry_msgs/msg/PoseStamped": _cdr_pose_stamped,
    "geometry_msgs/msg/Twist": _cdr_twist,
    "geometry_msgs/msg/TwistStamped": _cdr_twist_stamped,
}
_ROS1_FAST: dict[str, RawDecoder] = {
    "tf2_msgs/msg/TFMessage": _ros1_tf,
    "tf/msg/tfMessage": _ros1_tf,
    "geometry_msgs/msg/PoseStamped": _ros1_pose_stamped,
    "geometry_msgs/msg/Twist": _ros1_twist,
    "geometry_msgs/msg/TwistStamped": _ros1_twist_stamped,
}


def fast_decoder(msgtype: str, encoding: str, msgdef_matches: bool) -> RawDecoder | None:
    """Return the struct-based decoder for a hot type, if its layout is the standard one.

    ``msgdef_matches`` must say that the log's definition of the type equals the standard
    one; a log with a locally modified ``PoseStamped`` takes the generic path.
    """
    if not msgdef_matches:
        return None
    name = normalize_msgtype(msgtype)
    if encoding == "cdr":
        fast = _CDR_FAST.get(name)
        if fast is None:
            return None

        def checked(buf: bytes | memoryview, log_time: int, topic: str) -> list[Sample]:
            if buf[1] not in (1, 3):  # CDR_LE / PL_CDR_LE; others take the generic path
                raise ValueError("not little-endian CDR")
            return fast(buf, log_time, topic)

        return checked
    if encoding == "ros1":
        return _ROS1_FAST.get(name)
    return None
