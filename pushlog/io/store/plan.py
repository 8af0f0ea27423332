"""Plans as MCAP (ROS 2 profile), reviewable in Foxglove and readable back by ``execute``.

Topics:

* ``/pushlog/plan`` — ``pushlog_msgs/msg/PlanStep`` per step: sequence id, start pose,
  expected final pose and covariance, the robot's start pose and approach path, the push's
  commands and keyframes — everything needed to execute the plan from the file alone;
* ``/map`` — ``nav_msgs/msg/OccupancyGrid`` of the planning raster (latched at the start);
* ``/pushlog/plan/markers`` — ``visualization_msgs/msg/MarkerArray``: obstacles, start and
  goal, per step the object ghosts at keyframes and the 3σ ellipse of the expected pose;
* ``/pushlog/plan/approach`` — ``nav_msgs/msg/Path``, the robot's path to each push;
* ``/cmd_vel`` — ``geometry_msgs/msg/Twist``, the pushes' commands, timed for replay;
* ``/tf`` — ``map → base_link`` and ``map → <object>`` along the expected motion;
* ``/pushlog/plan/tree`` (with ``--tree``) — the search tree as line markers.

The MCAP metadata record ``pushlog.plan`` holds the status, start, goal, seed, parameters,
the library and map with their sha256, and the pushlog version.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.errors import LogFormatError, PushlogError
from pushlog.geometry import se2
from pushlog.io import messages as m
from pushlog.io import topics
from pushlog.io.store import MANIFEST, content_hash
from pushlog.io.typestores import PLAN_STEP_MSGTYPE, ros2_flat_plan_typestore, ros2_typestore
from pushlog.io.writer import TrialLogWriter
from pushlog.planning.world import World
from pushlog.shipped import resolve
from pushlog.types import Sequence
from pushlog.types.library import Library
from pushlog.types.plan import Plan, PlanStep, Status

FloatArray = npt.NDArray[np.float64]
PLAN_TOPIC = "/pushlog/plan"
PLAN_MARKERS = "/pushlog/plan/markers"
PLAN_APPROACH = "/pushlog/plan/approach"
PLAN_TREE = "/pushlog/plan/tree"
T0_NS = 1_700_000_000_000_000_000
APPROACH_SPEED = 0.3  # m/s, to lay the approach out in time for replay


@dataclass(frozen=True, slots=True)
class StoredStep:
    """A plan step as read back from a plan file."""

    index: int
    sequence_id: int
    start: FloatArray
    expected: FloatArray
    covariance: FloatArray
    robot_start: FloatArray
    approach: FloatArray
    command_rate_hz: float
    commands: FloatArray
    object_keyframes: FloatArray
    robot_keyframes: FloatArray


@dataclass(frozen=True, slots=True)
class StoredPlan:
    """A plan file: its metadata and steps."""

    metadata: dict[str, Any]
    steps: tuple[StoredStep, ...]

    def to_plan(self, seed: int = 0) -> Plan:
        """Return the plan as the planner made it (EXACT; steps, start, goal, search counts)."""
        meta = self.metadata
        steps = tuple(
            PlanStep(
                st.index,
                st.sequence_id,
                st.start,
                st.expected,
                st.covariance,
                st.robot_start,
                st.approach,
            )
            for st in self.steps
        )
        return Plan(
            Status.EXACT,
            steps,
            np.array(meta["start"], dtype=float),
            np.array(meta["goal"], dtype=float),
            int(meta.get("nodes", 0)),
            int(meta.get("iterations", 0)),
            float(meta.get("planning_time_s", 0.0)),
            int(meta.get("seed", seed)),
        )


def provenance(
    library: Path,
    world: Path,
    object_name: str,
    params: dict[str, Any],
    *,
    library_sha256: str | None = None,
) -> dict[str, Any]:
    """Return what a plan file records of its inputs: paths and content identities.

    ``library_sha256`` is :func:`~pushlog.io.store.content_hash` of the library's whole
    directory (every table and the manifest), so that a plan names exactly the library it
    was made with; pass the hash of what was read (:func:`load_library_snapshot
    <pushlog.io.store.library.load_library_snapshot>`) where the library may change meanwhile.
    """
    return {
        "library": str(library),
        "library_sha256": library_sha256 or content_hash(library),
        "map": str(world),
        "map_sha256": content_hash(resolve(world)),
        "object": object_name,
        "params": params,
    }


def _matches(path: Path, sha256: str | None) -> bool:
    """Return whether ``path`` has the recorded content.

    Plans written before the whole-directory identity recorded the manifest's sha256 only.
    """
    if sha256 is None:
        return True
    if content_hash(path) == sha256:
        return True
    return path.is_dir() and (path / MANIFEST).is_file() and content_hash(path / MANIFEST) == sha256


def _located(recorded: str, plan_path: Path, sha256: str | None) -> Path | None:
    """Return the first of the recorded path, it next to the plan file, or its shipped copy.

    Only a candidate with the recorded content is returned, so trying more is safe: an
    absolute recorded path is looked for by its name next to the plan too (a plan and its
    library moved together to another machine).
    """
    p = Path(recorded)
    relative = [] if p.is_absolute() else [plan_path.parent / p]
    candidates = [p, *relative, plan_path.parent / p.name, resolve(p)]
    for c in candidates:
        if c.exists() and _matches(c, sha256):
            return c
    return None


def plan_inputs(
    plan_path: Path, stored: StoredPlan, library: Path | None, world: Path | None
) -> tuple[Path, Path]:
    """Find and verify the library and map a plan was made with.

    A path given (``library``, ``world``) must have the recorded content; else the recorded
    path is tried as it is, then relative to the plan file's directory.

    Raises:
        PushlogError: naming the input that is missing or differs, its recorded identity,
            and what to pass.
    """
    meta = stored.metadata
    found = []
    for what, given, key, option in (
        ("library", library, "library", "--library"),
        ("map", world, "map", "--map"),
    ):
        recorded, sha = str(meta.get(key, "")), meta.get(f"{key}_sha256")
        sha = str(sha) if sha else None
        if given is not None:
            given = resolve(given)  # noqa: PLW2901 - a shipped map by its checkout name
            if not given.exists():
                raise PushlogError(f"{given}: the {what} does not exist; pass {option}")
            if not _matches(given, sha):
                raise PushlogError(
                    f"{given}: not the {what} {plan_path} was planned with (recorded "
                    f"{recorded!r}, sha256 {str(sha)[:12]}…); pass that {what}, or plan again "
                    f"with this one"
                )
            found.append(given)
            continue
        hit = _located(recorded, plan_path, sha) if recorded else None
        if hit is None:
            ident = f", sha256 {sha[:12]}…" if sha else ""
            raise PushlogError(
                f"{plan_path}: the {what} it was planned with ({recorded!r}{ident}) is not "
                f"there, nor next to the plan; pass it with {option}"
            )
        found.append(hit)
    return found[0], found[1]


def _points(xy: FloatArray) -> tuple[tuple[float, float], ...]:
    return tuple((float(x), float(y)) for x, y in xy)


def _placed(outline: FloatArray, pose: FloatArray) -> tuple[tuple[float, float], ...]:
    pts = se2.compose(pose, np.column_stack([outline, np.zeros(len(outline))]))
    return tuple((float(x), float(y)) for x, y, _ in pts)


def write_occupancy_grid(log: TrialLogWriter, world: World, t_ns: int) -> None:
    """Write the world's planning raster on ``/map`` (``nav_msgs/msg/OccupancyGrid``, latched)."""
    store = log.store
    g = world.grid
    h, w = g.occupied.shape
    data = np.where(g.occupied, 100, 0).astype(np.int8).reshape(-1)
    info = m.default_message(
        store,
        "nav_msgs/msg/MapMetaData",
        map_load_time=m.stamp(store, t_ns),
        resolution=float(g.resolution),
        width=w,
        height=h,
        origin=m.pose3(store, (g.origin[0], g.origin[1], 0.0)),
    )
    msg = store.types["nav_msgs/msg/OccupancyGrid"](
        header=m.header(store, t_ns, topics.MAP_FRAME), info=info, data=data
    )
    log.write_message(topics.MAP, "nav_msgs/msg/OccupancyGrid", t_ns, msg)


def scene_markers(
    world: World, outline: FloatArray, start: FloatArray, goal: FloatArray
) -> list[m.MarkerSpec]:
    """Return the obstacles (grey), the object at the start (blue) and at the goal (green)."""
    specs = [
        m.MarkerSpec(
            "obstacles",
            k,
            topics.MAP_FRAME,
            tuple((float(x), float(y)) for x, y in np.asarray(o.exterior.coords)[:-1]),
            (0.5, 0.5, 0.5, 1.0),
        )
        for k, o in enumerate(world.obstacles)
    ]
    specs.append(
        m.MarkerSpec(
            "start", 0, topics.MAP_FRAME, _placed(outline, start), (0.2, 0.4, 1.0, 1.0), 0.03
        )
    )
    specs.append(
        m.MarkerSpec(
            "goal", 0, topics.MAP_FRAME, _placed(outline, goal), (0.1, 0.9, 0.2, 1.0), 0.04
        )
    )
    return specs


def _plan_markers(plan: Plan, lib: Library, world: World) -> list[m.MarkerSpec]:
    """Return obstacles, start, goal, and per step the ghosts, 3σ ellipse and id."""
    by_id = {s.sequence_id: s for s in lib.sequences}
    fp = lib.object_footprint
    specs = scene_markers(world, fp, plan.start, plan.goal)
    for step in plan.steps:
        seq = by_id[step.sequence_id].sequence
        for j, kf in enumerate(seq.keyframes):
            ghost = se2.compose(step.start, seq.object_in_start[kf])
            specs.append(
                m.MarkerSpec(
                    f"ghosts/{step.index}",
                    j,
                    topics.MAP_FRAME,
                    _placed(fp, ghost),
                    (0.3, 0.5, 1.0, 0.35),
                    0.01,
                )
            )
        ellipse = _points(se2.covariance_ellipse(step.expected, step.covariance))
        specs.append(
            m.MarkerSpec(
                "ellipses", step.index, topics.MAP_FRAME, ellipse, (1.0, 0.1, 0.1, 1.0), 0.02
            )
        )
        specs.append(
            m.MarkerSpec(
                "ids",
                step.index,
                topics.MAP_FRAME,
                ((float(step.expected[0]), float(step.expected[1])),),
                (1.0, 1.0, 1.0, 1.0),
                text=str(step.sequence_id),
                z=0.5,
            )
        )
    return specs


def _write_tree(log: TrialLogWriter, plan: Plan, t: int) -> None:
    """Write the search tree as one LINE_LIST marker."""
    store = log.store
    pts = [
        m.default_message(store, "geometry_msgs/msg/Point", x=float(p[0]), y=float(p[1]), z=0.0)
        for k, c in enumerate(plan.tree_parent)
        if c >= 0
        for p in (plan.tree_poses[c], plan.tree_poses[k])
    ]
    marker = m.default_message(
        store,
        "visualization_msgs/msg/Marker",
        header=m.header(store, t, topics.MAP_FRAME),
        ns="tree",
        id=0,
        type=5,
        pose=m.pose3(store, (0.0, 0.0, 0.0)),
        scale=store.types["geometry_msgs/msg/Vector3"](x=0.01, y=0.0, z=0.0),
        color=store.types["std_msgs/msg/ColorRGBA"](r=0.6, g=0.6, b=0.6, a=0.6),
        points=pts,
    )
    log.write_message(
        PLAN_TREE,
        topics.MARKERS_MSGTYPE,
        t,
        store.types["visualization_msgs/msg/MarkerArray"](markers=[marker]),
    )


def command_rate(seq: Sequence) -> float:
    """Return the rate (Hz) a sequence's commands were recorded at.

    The median step of its stamps; the recorder's 30 Hz for a sequence of one sample.
    """
    return 1e9 / float(np.median(np.diff(seq.t_ns))) if len(seq) > 1 else 30.0


def plan_step_message(log: TrialLogWriter, step: PlanStep, seq: Sequence, t: int) -> Any:  # noqa: ANN401 - a rosbags message
    """Return the ``pushlog_msgs/msg/PlanStep`` of one step, stamped ``t``."""
    store = log.store
    kf = seq.keyframes
    rate = command_rate(seq)
    robot_kf = se2.compose(seq.object_in_start[kf], seq.robot_in_object[kf])
    pose2d, twist, vec = (
        store.types["geometry_msgs/msg/Pose2D"],
        store.types["geometry_msgs/msg/Twist"],
        store.types["geometry_msgs/msg/Vector3"],
    )

    def p2(pose: npt.ArrayLike) -> Any:  # noqa: ANN401 - a rosbags message
        x, y, th = (float(v) for v in np.asarray(pose, dtype=np.float64).reshape(3))
        return pose2d(x=x, y=y, theta=th)

    return store.types[PLAN_STEP_MSGTYPE](
        header=m.header(store, t, topics.MAP_FRAME),
        index=step.index,
        sequence_id=step.sequence_id,
        start=p2(step.start),
        expected=p2(step.expected),
        covariance=np.asarray(step.covariance, dtype=np.float64).reshape(9),
        sigma=np.sqrt(np.clip(np.diag(np.asarray(step.covariance, dtype=np.float64)), 0.0, None)),
        robot_start=p2(step.robot_start),
        approach=[p2(p) for p in np.asarray(step.approach, dtype=np.float64).reshape(-1, 3)],
        command_rate_hz=float(rate),
        commands=[
            twist(
                linear=vec(x=float(c[0]), y=float(c[1]), z=0.0),
                angular=vec(x=0.0, y=0.0, z=float(c[2])),
            )
            for c in np.asarray(seq.command, dtype=np.float64)
        ],
        keyframe_times=np.asarray(seq.t_ns[kf], dtype=np.float64) * 1e-9,
        object_keyframes=[p2(p) for p in seq.object_in_start[kf]],
        robot_keyframes=[p2(p) for p in robot_kf],
    )


def write_plan_steps(
    log: TrialLogWriter, plan: Plan, lib: Library, t: int, topic: str, path_topic: str
) -> None:
    """Write a plan's steps (``PlanStep``) on ``topic`` and its object route on ``path_topic``.

    The route (``nav_msgs/msg/Path``: each step's start and the last expected pose) is what
    Foxglove's 3D panel draws; a newer plan's route replaces the older one there.
    """
    store = log.store
    by_id = {s.sequence_id: s.sequence for s in lib.sequences}
    for step in plan.steps:
        log.write_message(
            topic, PLAN_STEP_MSGTYPE, t, plan_step_message(log, step, by_id[step.sequence_id], t)
        )
    route = [np.asarray(st.start, dtype=np.float64) for st in plan.steps]
    if plan.steps:
        route.append(np.asarray(plan.steps[-1].expected, dtype=np.float64))
    poses = [m.pose_stamped(store, t, topics.MAP_FRAME, p) for p in route]
    log.write_message(
        path_topic,
        "nav_msgs/msg/Path",
        t,
        store.types["nav_msgs/msg/Path"](header=m.header(store, t, topics.MAP_FRAME), poses=poses),
    )


def _write_step(log: TrialLogWriter, step: PlanStep, seq: Sequence, name: str, t: int) -> int:
    """Write one step (its PlanStep, approach path, and motion timed for replay) from ``t``.

    Returns the stamp after the step.
    """
    store = log.store
    kf = seq.keyframes
    rate = command_rate(seq)
    log.write_message(PLAN_TOPIC, PLAN_STEP_MSGTYPE, t, plan_step_message(log, step, seq, t))
    poses = [m.pose_stamped(store, t, topics.MAP_FRAME, p) for p in step.approach]
    log.write_message(
        PLAN_APPROACH,
        "nav_msgs/msg/Path",
        t,
        store.types["nav_msgs/msg/Path"](header=m.header(store, t, topics.MAP_FRAME), poses=poses),
    )
    # lay the approach out in time, then the push at its own rate
    for a, b in zip(step.approach[:-1], step.approach[1:], strict=True):
        dt = max(float(np.hypot(*(b[:2] - a[:2]))) / APPROACH_SPEED, 0.05)
        t += int(dt * 1e9)
        log.write_tf(
            t, [(topics.MAP_FRAME, topics.BASE_FRAME, b), (topics.MAP_FRAME, name, step.start)]
        )
    tick = int(1e9 / rate)
    for i, cmd in enumerate(seq.command):
        log.write_command(t + i * tick, cmd)
    for kfi in kf:
        obj = se2.compose(step.start, seq.object_in_start[kfi])
        rob = se2.compose(obj, seq.robot_in_object[kfi])
        log.write_tf(
            t + int(seq.t_ns[kfi]),
            [(topics.MAP_FRAME, topics.BASE_FRAME, rob), (topics.MAP_FRAME, name, obj)],
        )
    return t + int(seq.t_ns[-1]) + tick


def write_plan(
    path: Path,
    plan: Plan,
    lib: Library,
    world: World,
    metadata: dict[str, Any],
    *,
    tree: bool = False,
    overwrite: bool = False,
) -> None:
    """Write a plan file (atomic; refuses an existing one unless ``overwrite``)."""
    by_id = {s.sequence_id: s for s in lib.sequences}
    with TrialLogWriter(path, overwrite=overwrite) as log:
        meta = {**metadata, **plan.to_json(), "pushlog_version": pushlog.__version__}
        log.set_metadata(
            "pushlog.plan", {k: v if isinstance(v, str) else json.dumps(v) for k, v in meta.items()}
        )
        t = T0_NS
        write_occupancy_grid(log, world, t)
        log.write_markers(t, _plan_markers(plan, lib, world), topic=PLAN_MARKERS)
        if tree and plan.tree_poses.size:
            _write_tree(log, plan, t)
        for step in plan.steps:
            t = _write_step(log, step, by_id[step.sequence_id].sequence, lib.object_name, t)


def _not_a_plan(path: Path) -> None:
    raise PushlogError(
        f"{path}: no {PLAN_TOPIC} topic: not a pushlog plan; pass the output of `pushlog plan`"
    )


MAX_PLAN_BYTES = 1 << 30  # a plan of thousands of pushes is a few MB
_MCAP_MAGIC = b"\x89MCAP0\r\n"  # an MCAP file's first and last 8 bytes


def _plan_records(path: Path) -> tuple[list[Any], dict[str, str]]:
    """Return a plan file's PlanStep messages and its ``pushlog.plan`` metadata, CRC-checked.

    One pass of mcap's stream reader over the data section with every chunk's CRC and the
    data section's CRC verified, and the values taken from that pass (not through the summary
    section, which the CRC does not cover), so a flipped bit anywhere they come from is an
    error. A plan without a data section CRC (pushlog < 0.2 wrote none) is refused too.
    """
    from mcap.records import Channel, DataEnd, Message, Metadata, Schema  # noqa: PLC0415
    from mcap.stream_reader import StreamReader  # noqa: PLC0415

    schemas: dict[int, tuple[str, bool]] = {}  # name, whether written with flat arrays
    channels: dict[int, tuple[str, int]] = {}
    raw: list[tuple[int, bytes]] = []
    meta: dict[str, str] = {}
    crc = 0
    with path.open("rb") as f:
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, Schema):
                schemas[record.id] = (record.name, b"geometry_msgs/Pose2D" not in record.data)
            elif isinstance(record, Channel):
                channels[record.id] = (record.topic, record.schema_id)
            elif isinstance(record, Message):
                topic, _ = channels.get(record.channel_id, ("", 0))
                if topic == PLAN_TOPIC:
                    raw.append((record.channel_id, record.data))
            elif isinstance(record, Metadata) and record.name == "pushlog.plan":
                meta = dict(record.metadata)
            elif isinstance(record, DataEnd):
                crc = record.data_section_crc
                break  # the summary section repeats schemas and channels, unchecked
    if not raw and not meta and PLAN_TOPIC not in {t for t, _ in channels.values()}:
        _not_a_plan(path)  # (a plan of no push, its start inside the goal, has its metadata)
    if crc == 0:
        raise LogFormatError(
            path,
            "the plan has no data checksum (written by an older pushlog)",
            "re-run `pushlog plan`",
        )
    steps = []
    for cid, data in raw:
        name, flat = schemas[channels[cid][1]]
        store = ros2_flat_plan_typestore() if flat else ros2_typestore()
        steps.append(store.deserialize_cdr(data, name))
    return steps, meta


def _values(field: Any) -> FloatArray:  # noqa: ANN401 - a deserialized field
    """Return a PlanStep field's numbers: Pose2D → (x, y, θ), Twist → (vx, vy, ω), lists stacked.

    Plans written before the Pose2D fields hold flat arrays, returned as they are.
    """
    if isinstance(field, list):  # flattened; the caller shapes it
        return np.concatenate([_values(f) for f in field]) if field else np.zeros(0)
    if hasattr(field, "theta"):
        return np.array([field.x, field.y, field.theta], dtype=np.float64)
    if hasattr(field, "angular"):
        return np.array([field.linear.x, field.linear.y, field.angular.z], dtype=np.float64)
    return np.asarray(field, dtype=np.float64)


def _step(s: Any) -> StoredStep:  # noqa: ANN401 - a deserialized PlanStep
    """Return one stored step, its arrays shaped and checked finite (covariance PSD)."""

    def arr(name: str, shape: tuple[int, ...]) -> FloatArray:
        a = _values(getattr(s, name))
        if shape[-1] and a.size % shape[-1]:
            raise ValueError(f"{name} has {a.size} values, not a multiple of {shape[-1]}")
        a = a.reshape(shape)
        if not np.isfinite(a).all():
            raise ValueError(f"{name} holds NaN or inf")
        return a

    cov = arr("covariance", (3, 3))
    tol = 1e-9 * max(1.0, float(np.abs(cov).max()))
    if np.abs(cov - cov.T).max() > tol or np.linalg.eigvalsh(cov).min() < -tol:
        raise ValueError(f"step {int(s.index)}: covariance is not positive semi-definite")
    rate = float(s.command_rate_hz)
    if not (np.isfinite(rate) and rate > 0):
        raise ValueError(f"step {int(s.index)}: command rate {rate} Hz")
    return StoredStep(
        int(s.index),
        int(s.sequence_id),
        arr("start", (3,)),
        arr("expected", (3,)),
        cov,
        arr("robot_start", (3,)),
        arr("approach", (-1, 3)),
        rate,
        arr("commands", (-1, 3)),
        arr("object_keyframes", (-1, 3)),
        arr("robot_keyframes", (-1, 3)),
    )


def read_plan(path: Path) -> StoredPlan:
    """Read a plan file written by :func:`write_plan`, its checksums and values verified.

    Raises:
        PushlogError: if the file is not a pushlog plan, is damaged or holds bad values.
    """
    from pushlog.io.reader import detect_format  # noqa: PLC0415

    if detect_format(path) != "mcap":
        raise LogFormatError(path, "a plan is an MCAP file", "pass the output of `pushlog plan`")
    size = path.stat().st_size
    if size > MAX_PLAN_BYTES:
        raise LogFormatError(
            path, f"{size} bytes is more than a plan holds ({MAX_PLAN_BYTES})", "pass a plan file"
        )
    with path.open("rb") as f:  # a whole MCAP ends with its magic: refuse a cut file at once
        f.seek(max(0, size - len(_MCAP_MAGIC)))
        if f.read() != _MCAP_MAGIC:
            raise LogFormatError(
                path,
                "damaged plan: it does not end with MCAP's closing magic (cut short?)",
                "re-run `pushlog plan`",
            )
    try:
        msgs, meta = _plan_records(path)
        steps = [_step(s) for s in msgs]
    except PushlogError:
        raise
    except Exception as err:  # mcap and rosbags raise many types on damaged files
        text = " ".join(str(err).split())[:200]
        raise LogFormatError(
            path, f"damaged plan ({type(err).__name__}: {text})", "re-run `pushlog plan`"
        ) from err
    decoded: dict[str, Any] = {}
    for k, v in meta.items():
        try:
            decoded[k] = json.loads(v)
        except ValueError:
            decoded[k] = v
    return StoredPlan(decoded, tuple(sorted(steps, key=lambda s: s.index)))
