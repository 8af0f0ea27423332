"""``pushlog record``: push experiments with a passive object, logged as a real robot would.

The flow of one trial (docs/method.md, "Learning"):

1. the robot is placed 0.4 m behind the configuration's initiation pose, taken relative to
   the object's *current* rest pose, with noise on the start pose (σ ≈ 1 cm / 1°). Placing
   is a shortcut: a real robot would drive around the object; in the log the robot pose
   jumps between trials while no command is sent;
2. it drives up at 0.3 m/s to the initiation pose and stops for 0.5 s (the approach);
3. it plays the configuration's commands at 30 Hz (the first trial of a configuration
   generates them; later trials replay them exactly);
4. with the command back at zero it waits until the object is at rest (speed < 5 mm/s and
   yaw rate < 0.6 °/s held for 0.5 s; at most 15 s, else the trial is aborted);
5. it backs off 0.3 m.

The object stays where the push left it, casters as they are, on an unbounded floor.
Every trial starts from a snapshot of the world (object pose, caster joint angles, robot
pose) restored into a freshly built pybullet world, which makes a resumed recording
bit-identical to an uninterrupted one.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt
import shapely
from shapely.affinity import affine_transform

import pushlog
from pushlog.errors import ConfigError, PushlogError
from pushlog.geometry import se2
from pushlog.io import topics
from pushlog.io.atomic import atomic_path, check_target
from pushlog.io.messages import (
    MarkerSpec,
    alvar_markers,
    apriltag_detections,
    point_cloud2,
    pose_with_covariance_stamped,
)
from pushlog.io.typestores import ALVAR_MARKERS_MSGTYPE, APRILTAG_ARRAY_MSGTYPE
from pushlog.io.writer import LogFormat, TrialLogWriter
from pushlog.models import APPROACH_DISTANCE, FLOORS, OBJECTS, ROBOT, ObjectModel
from pushlog.parallel import Executor, Task
from pushlog.sim import sensing
from pushlog.sim._pybullet import pb
from pushlog.sim.sensing import SensingParams
from pushlog.sim.ticks import (
    LOG_RATE_HZ,
    REST_TIMEOUT_S,
    T0_NS,
    Ticker,
    ticks_with_events,
    write_ticks,
)
from pushlog.sim.world import World, WorldParams
from pushlog.stages.schedule import hash_probe_schedule, is_prime, next_prime
from pushlog.types import EventKind, TrialEvent

FloatArray = npt.NDArray[np.float64]

APPROACH_SPEED: Final = 0.3
BACKOFF_DISTANCE: Final = 0.3
FORMAT_VERSION: Final = 1


@dataclass(frozen=True, slots=True)
class PushConfiguration:
    """A push configuration ς: where the robot starts relative to the object and what it does.

    ``commands`` (N, 3) body-frame (vx, vy, ω) at 30 Hz, generated on the first trial.
    """

    config_id: int
    robot_in_object: tuple[float, float, float]
    duration_s: float
    speed: float
    demonstration: bool = False
    commands: tuple[tuple[float, float, float], ...] = ()

    def command_profile(self) -> FloatArray:
        """Return the commands (N, 3): given ones, else a straight push with 0.2 s ramps."""
        if self.commands:
            return np.array(self.commands, dtype=np.float64)
        n = max(1, round(self.duration_s * LOG_RATE_HZ))
        ramp = max(1, round(0.2 * LOG_RATE_HZ))
        k = np.arange(n)
        scale = np.minimum(1.0, np.minimum((k + 1) / ramp, (n - k) / ramp))
        out = np.zeros((n, 3))
        out[:, 0] = self.speed * scale
        return out


@dataclass(frozen=True, slots=True)
class RecordParams:
    """Parameters of a recording; stored in the log's metadata."""

    object_name: str = "chair"
    configs: int = 7
    trials: int = 5
    seed: int = 0
    floor: str = "hard"
    duration_range: tuple[float, float] = (1.0, 3.0)
    speed: float = 0.3
    noise_xy: float = 0.01
    noise_yaw_deg: float = 1.0
    gap_range: tuple[float, float] = (0.03, 0.08)
    session: int = 0  # of `record --sessions N`: same configurations, own noise
    sensing: str = "ideal"  # ideal: true poses; tags: localization + fiducials (sensing.py)

    def validate(self) -> None:
        """Check the parameters; raise a one-line error with the fix."""
        if self.object_name not in OBJECTS:
            raise ConfigError(
                "--object", f"unknown object {self.object_name!r}", f"use one of {sorted(OBJECTS)}"
            )
        if self.floor not in FLOORS:
            raise ConfigError(
                "--floor", f"unknown floor {self.floor!r}", f"use one of {sorted(FLOORS)}"
            )
        lo, hi = self.duration_range
        if not (0 < lo <= hi):
            raise ConfigError(
                "--duration-range", f"bad range {lo}..{hi} s", "give 0 < MIN <= MAX, e.g. 1 3"
            )
        if self.trials < 1:
            raise ConfigError("--trials", f"must be >= 1, got {self.trials}", "pass --trials 5")
        if self.noise_xy < 0 or self.noise_yaw_deg < 0:
            raise ConfigError("--noise", "noise must be >= 0", "pass e.g. --noise 0.01 1.0")
        SensingParams(self.sensing).validate()


# ----------------------------------------------------------------------------------------
# Push configurations: pure functions of a seeded generator


def _polygon(points: Sequence[tuple[float, float]], pose: npt.ArrayLike) -> shapely.Polygon:
    p = np.asarray(pose, dtype=np.float64)
    c, s = math.cos(p[2]), math.sin(p[2])
    return affine_transform(shapely.Polygon(points), [c, -s, s, c, float(p[0]), float(p[1])])


def initiation_pose(
    model: ObjectModel, direction: float, heading_offset: float, lateral: float, gap: float
) -> FloatArray:
    """Return a robot pose facing the object from ``direction`` with ``gap`` metres clearance.

    The robot heads at ``direction + π + heading_offset``, its line of travel passes
    ``lateral`` metres beside the object's centre, and it stands where its footprint is
    ``gap`` metres from the object's footprint (bisection on the exact polygon distance).
    """
    heading = float(se2.wrap(direction + math.pi + heading_offset))
    fwd = np.array([math.cos(heading), math.sin(heading)])
    side = np.array([-fwd[1], fwd[0]])
    obj = shapely.Polygon(model.footprint)
    lo, hi = 0.0, 5.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        xy = -fwd * mid + side * lateral
        dist = _polygon(ROBOT.footprint, (xy[0], xy[1], heading)).distance(obj)
        if dist < gap:
            lo = mid
        else:
            hi = mid
    xy = -fwd * hi + side * lateral
    return np.array([xy[0], xy[1], heading])


def random_configurations(
    params: RecordParams, rng: np.random.Generator, count: int, first_id: int = 0
) -> list[PushConfiguration]:
    """Draw ``count`` random push configurations around the object."""
    model = OBJECTS[params.object_name]
    out = []
    for k in range(count):
        direction = float(rng.uniform(-math.pi, math.pi))
        heading_offset = float(rng.uniform(-math.radians(20), math.radians(20)))
        lateral = float(rng.uniform(-0.12, 0.12))
        gap = float(rng.uniform(*params.gap_range))
        duration = float(rng.uniform(*params.duration_range))
        pose = initiation_pose(model, direction, heading_offset, lateral, gap)
        out.append(
            PushConfiguration(
                first_id + k,
                (round(float(pose[0]), 6), round(float(pose[1]), 6), round(float(pose[2]), 6)),
                round(duration, 3),
                params.speed,
            )
        )
    return out


def load_demonstration(path: Path, config_id: int) -> PushConfiguration:
    """Read a demonstration (joystick command profile) as a push configuration.

    YAML/JSON: ``{robot_in_object: [x, y, θ], commands: [[vx, vy, ω], ...]}`` at 30 Hz, or
    CSV with a header ``vx,vy,omega`` (the robot then starts straight behind the object).
    """
    import yaml  # noqa: PLC0415 - only for demonstrations

    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(
            path, f"cannot read the demonstration ({err.strerror})", "check the path"
        ) from err
    try:
        if path.suffix == ".csv":
            rows = [line.split(",") for line in text.strip().splitlines()]
            header = [h.strip() for h in rows[0]]
            idx = [header.index(h) for h in ("vx", "vy", "omega")]
            commands = [tuple(float(r[i]) for i in idx) for r in rows[1:]]
            start = tuple(initiation_pose(OBJECTS["chair"], math.pi, 0.0, 0.0, 0.03))
        else:
            doc = yaml.safe_load(text)
            commands = [tuple(float(v) for v in c) for c in doc["commands"]]
            start = tuple(float(v) for v in doc["robot_in_object"])
    except (ValueError, KeyError, IndexError, TypeError, yaml.YAMLError) as err:
        raise ConfigError(
            path,
            f"not a demonstration ({type(err).__name__}: {err})",
            "write {robot_in_object: [x, y, theta], commands: [[vx, vy, omega], ...]} "
            "or a CSV with columns vx,vy,omega",
        ) from err
    if (
        not commands
        or any(len(c) != 3 or not all(math.isfinite(v) for v in c) for c in commands)
        or len(start) != 3
    ):
        raise ConfigError(
            path, "needs a start pose of 3 numbers and finite (vx, vy, omega) rows", "fix the file"
        )
    return PushConfiguration(
        config_id,
        (start[0], start[1], start[2]),
        len(commands) / LOG_RATE_HZ,
        0.0,
        demonstration=True,
        commands=tuple((c[0], c[1], c[2]) for c in commands),
    )


# ----------------------------------------------------------------------------------------
# One trial


@dataclass
class TrialRecord:
    """What one trial logged: ticks at 30 Hz and events. Saved per trial for --resume."""

    trial: int
    configuration: int
    t_ns: list[int] = field(default_factory=list)
    robot: list[list[float]] = field(default_factory=list)
    obj: list[list[float]] = field(default_factory=list)
    command: list[list[float]] = field(default_factory=list)
    events: list[TrialEvent] = field(default_factory=list)
    aborted: str = ""

    def to_json(self) -> dict[str, Any]:
        """Return the record as JSON-ready data."""
        d = asdict(self)
        d["events"] = [asdict(e) for e in self.events]
        return d

    @staticmethod
    def from_json(d: dict[str, Any]) -> TrialRecord:
        """Rebuild a record saved by :meth:`to_json`."""
        rec = TrialRecord(int(d["trial"]), int(d["configuration"]))
        rec.t_ns, rec.robot, rec.obj, rec.command = d["t_ns"], d["robot"], d["obj"], d["command"]
        rec.events = [TrialEvent(**e) for e in d["events"]]
        rec.aborted = d.get("aborted", "")
        return rec


@dataclass
class Snapshot:
    """The world at rest between trials: exactly what the next trial starts from."""

    t_ns: int
    object_position: list[float]
    object_orientation: list[float]
    joint_positions: list[float]
    robot: list[float]

    @staticmethod
    def take(world: World, t_ns: int) -> Snapshot:
        """Read the world's state."""
        c = world.cid
        pos, orn = pb.getBasePositionAndOrientation(world.object_id, physicsClientId=c)
        n = pb.getNumJoints(world.object_id, physicsClientId=c)
        joints = [pb.getJointState(world.object_id, j, physicsClientId=c)[0] for j in range(n)]
        return Snapshot(t_ns, list(pos), list(orn), joints, world.robot_pose().tolist())

    def restore(self, world: World) -> None:
        """Put the world into this state, at rest."""
        c = world.cid
        pb.resetBasePositionAndOrientation(
            world.object_id, self.object_position, self.object_orientation, physicsClientId=c
        )
        pb.resetBaseVelocity(world.object_id, (0, 0, 0), (0, 0, 0), physicsClientId=c)
        for j, q in enumerate(self.joint_positions):
            pb.resetJointState(world.object_id, j, q, 0.0, physicsClientId=c)
        world.place_robot(self.robot)


class _TrialRun:
    """Run one trial in a world, logging at 30 Hz."""

    def __init__(self, world: World, rec: TrialRecord, t_ns: int, object_name: str) -> None:
        self.world = world
        self.rec = rec
        self.name = object_name
        self.ticker = Ticker(world, rec, t_ns)
        self.tick = self.ticker.tick

    def event(self, kind: int, detail: str = "") -> None:
        self.rec.events.append(
            TrialEvent(
                self.ticker.t_ns, kind, self.name, self.rec.configuration, self.rec.trial, detail
            )
        )

    def drive(self, speed: float, distance: float) -> None:
        """Drive straight ``distance`` metres, slowing down over the last 5 cm to stop on it."""
        start = self.world.robot_pose()
        budget = round(abs(distance) / abs(speed) * LOG_RATE_HZ) + 3 * LOG_RATE_HZ
        for _ in range(budget):
            travelled = float(np.hypot(*(self.world.robot_pose()[:2] - start[:2])))
            remaining = abs(distance) - travelled
            if remaining <= 0.002:
                break
            v = math.copysign(min(abs(speed), max(0.03, 6.0 * remaining)), speed)
            self.tick((v, 0.0, 0.0))
        self.tick((0.0, 0.0, 0.0))

    def wait_at_rest(self) -> bool:
        return self.ticker.wait_at_rest()


def run_trial(
    world: World,
    config: PushConfiguration,
    commands: FloatArray,
    trial: int,
    t_ns: int,
    rng: np.random.Generator,
    params: RecordParams,
) -> TrialRecord:
    """Run one trial from the world's current state and return what it logged."""
    rec = TrialRecord(trial, config.config_id)
    run = _TrialRun(world, rec, t_ns, params.object_name)
    noise = np.array(
        [
            rng.normal(0.0, params.noise_xy),
            rng.normal(0.0, params.noise_xy),
            rng.normal(0.0, math.radians(params.noise_yaw_deg)),
        ]
    )
    start = se2.compose(se2.compose(world.object_pose(), np.array(config.robot_in_object)), noise)
    world.place_robot(se2.compose(start, np.array([-APPROACH_DISTANCE, 0.0, 0.0])))
    run.event(EventKind.TRIAL_START)
    run.tick((0.0, 0.0, 0.0))
    run.drive(APPROACH_SPEED, APPROACH_DISTANCE)
    for _ in range(round(0.5 * LOG_RATE_HZ)):
        run.tick((0.0, 0.0, 0.0))
    run.event(EventKind.PUSH_START)
    for cmd in commands:
        run.tick(cmd)
    run.tick((0.0, 0.0, 0.0))
    run.event(EventKind.PUSH_END)
    if not run.wait_at_rest():
        rec.aborted = f"object never came to rest within {REST_TIMEOUT_S:.0f} s"
        run.event(EventKind.TRIAL_ABORTED, rec.aborted)
        return rec
    run.event(EventKind.AT_REST)
    run.drive(-APPROACH_SPEED, BACKOFF_DISTANCE)
    run.event(EventKind.TRIAL_END)
    return rec


# ----------------------------------------------------------------------------------------
# A session: configurations × schedule, resumable


def _atomic_json(path: Path, data: Any) -> None:  # noqa: ANN401
    with atomic_path(path, overwrite=True) as tmp:
        tmp.write_text(json.dumps(data, sort_keys=True))


@dataclass
class Session:
    """State of a recording between trials (saved after every trial in ``OUT.partial/``)."""

    params: RecordParams
    configurations: list[PushConfiguration]
    order: list[int]
    snapshot: Snapshot
    rng_state: dict[str, Any]
    done: int = 0

    def to_json(self) -> dict[str, Any]:
        """Return the session as JSON-ready data."""
        return {
            "format_version": FORMAT_VERSION,
            "pushlog_version": pushlog.__version__,
            "params": asdict(self.params),
            "configurations": [asdict(c) for c in self.configurations],
            "order": self.order,
            "snapshot": asdict(self.snapshot),
            "rng_state": self.rng_state,
            "done": self.done,
        }

    @staticmethod
    def from_json(d: dict[str, Any]) -> Session:
        """Rebuild a session saved by :meth:`to_json`."""
        p = dict(d["params"])
        p["duration_range"] = tuple(p["duration_range"])
        p["gap_range"] = tuple(p["gap_range"])
        configs = []
        for raw in d["configurations"]:
            c = dict(raw)
            c["robot_in_object"] = tuple(c["robot_in_object"])
            c["commands"] = tuple(tuple(x) for x in c["commands"])
            configs.append(PushConfiguration(**c))
        return Session(
            RecordParams(**p),
            configs,
            list(d["order"]),
            Snapshot(**d["snapshot"]),
            d["rng_state"],
            int(d["done"]),
        )


def partial_dir(out: Path) -> Path:
    """Return the work directory of an interrupted recording of ``out``."""
    return out.with_name(out.name + ".partial")


def check_record_args(
    params: RecordParams, out: Path, n_demos: int, *, resume: bool, overwrite: bool
) -> None:
    """Fail early, before any simulation, on bad arguments or an existing output.

    Raises:
        PushlogError: with the fix in the message.
    """
    params.validate()
    total = params.configs + n_demos
    if not is_prime(total):
        raise PushlogError(
            f"number of push configurations m={total} ({params.configs} random + "
            f"{n_demos} demonstrated) is not prime; the hash-probing schedule needs a "
            f"prime m: pass --configs {next_prime(total) - n_demos}"
        )
    check_target(out, overwrite=overwrite)
    work = partial_dir(out)
    if resume and not work.is_dir():
        raise PushlogError(f"{work}: no interrupted recording to resume; run without --resume")
    if not resume and work.exists():
        raise PushlogError(
            f"{work}: an interrupted recording of {out} exists; pass --resume to continue "
            "it, or remove the directory to start over"
        )


def new_session(params: RecordParams, demonstrations: Sequence[Path] = ()) -> Session:
    """Draw the configurations and the schedule; build the world once to take its rest state."""
    total = params.configs + len(demonstrations)
    rng = np.random.default_rng(params.seed)
    configs = random_configurations(params, rng, params.configs)
    configs += [load_demonstration(p, params.configs + k) for k, p in enumerate(demonstrations)]
    if params.session:
        # Another session of the same configurations: its own noise, derived from the
        # run's seed and the session's number only (session 0 keeps the stream above).
        rng = np.random.default_rng([params.seed, params.session])
    order = hash_probe_schedule(total, params.trials)
    world = World(WorldParams(object_name=params.object_name, floor=params.floor))
    try:
        world.settle(1.0)
        snap = Snapshot.take(world, T0_NS)
    finally:
        world.close()
    return Session(params, configs, order, snap, dict(rng.bit_generator.state))


ProgressFn = Callable[[int, int], None]


def record_session(
    session: Session,
    work: Path,
    *,
    progress: ProgressFn | None = None,
    stop_after: int | None = None,
) -> Session:
    """Run the remaining trials of ``session``, saving each trial and the state atomically.

    ``stop_after`` ends the run after that many trials in this call (to test resuming).
    """
    work.mkdir(parents=True, exist_ok=True)
    params = session.params
    rng = np.random.default_rng()
    rng.bit_generator.state = session.rng_state
    commands = {c.config_id: c.command_profile() for c in session.configurations}
    ran = 0
    while session.done < len(session.order):
        if stop_after is not None and ran >= stop_after:
            break
        k = session.done
        config = session.configurations[session.order[k]]
        world = World(WorldParams(object_name=params.object_name, floor=params.floor))
        try:
            session.snapshot.restore(world)
            rec = run_trial(
                world, config, commands[config.config_id], k, session.snapshot.t_ns, rng, params
            )
            t_end = rec.t_ns[-1] + 1_000_000_000  # one second between trials
            snap = Snapshot.take(world, t_end)
        finally:
            world.close()
        _atomic_json(work / f"trial_{k:05d}.json", rec.to_json())
        session.snapshot = snap
        session.rng_state = dict(rng.bit_generator.state)
        session.done = k + 1
        _atomic_json(work / "session.json", session.to_json())
        ran += 1
        if progress is not None:
            progress(session.done, len(session.order))
    return session


def load_session(work: Path) -> Session:
    """Load an interrupted recording's state.

    Raises:
        PushlogError: if the state is missing, damaged or of another format version.
    """
    path = work / "session.json"
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise PushlogError(
            f"{path}: cannot read the interrupted recording ({err}); remove {work} and record again"
        ) from err
    if doc.get("format_version") != FORMAT_VERSION:
        raise PushlogError(
            f"{path}: recording state of format {doc.get('format_version')}, this pushlog "
            f"reads {FORMAT_VERSION}; remove {work} and record again"
        )
    session = Session.from_json(doc)
    for k in range(session.done):
        if not (work / f"trial_{k:05d}.json").is_file():
            raise PushlogError(
                f"{work}: trial {k} is missing although the state says {session.done} are "
                f"done; remove {work} and record again"
            )
    return session


def _marker_specs(object_name: str, model: ObjectModel) -> list[MarkerSpec]:
    return [
        MarkerSpec("footprint", 0, object_name, model.footprint, (1.0, 0.55, 0.1, 1.0)),
        MarkerSpec("footprint", 1, topics.BASE_FRAME, ROBOT.footprint, (0.2, 0.6, 1.0, 1.0)),
        MarkerSpec(
            "label", 2, object_name, ((0.0, 0.0),), (1.0, 1.0, 1.0, 1.0), text=object_name, z=1.0
        ),
    ]


def write_log(session: Session, work: Path, out: Path, fmt: LogFormat, *, overwrite: bool) -> int:
    """Write every saved trial of ``work`` into the final log; return the message count."""
    params = session.params
    model = OBJECTS[params.object_name]
    name = params.object_name
    specs = _marker_specs(name, model)
    with TrialLogWriter(out, fmt, overwrite=overwrite) as log:
        log.set_metadata(
            "pushlog.record",
            {
                "pushlog_version": pushlog.__version__,
                "params": json.dumps(asdict(params), sort_keys=True),
                "world": json.dumps(
                    WorldParams(object_name=name, floor=params.floor).as_dict(), sort_keys=True
                ),
                "configurations": json.dumps([asdict(c) for c in session.configurations]),
                "schedule": json.dumps(session.order),
                "object_footprint": json.dumps(model.footprint),
                "robot_footprint": json.dumps(ROBOT.footprint),
                "keyframe_every": str(model.keyframe_every),
            },
        )
        if params.sensing != "ideal":
            _write_sensed(log, session, work, SensingParams(params.sensing))
            return log.message_count
        for k in range(session.done):
            rec = TrialRecord.from_json(json.loads((work / f"trial_{k:05d}.json").read_text()))
            write_ticks(log, name, rec, rec.events, specs)
        return log.message_count


def _write_sensed(log: TrialLogWriter, session: Session, work: Path, sp: SensingParams) -> None:
    """Write the trials as a real robot logs them (sensing.py): no true pose on tf."""
    params = session.params
    name = params.object_name
    rng = np.random.default_rng([params.seed, params.session, 7919])  # the sensors' own stream
    # depth images are rendered in a world of their own, the object put at its recorded
    # poses; the robot is parked out of view (its own body is not in the clouds, as after a
    # real robot's self filter)
    scene = World(WorldParams(object_name=name, floor=params.floor)) if sp.mode == "depth" else None
    if scene is not None:
        scene.place_robot(sensing.PARKED)
    camera = sensing.DepthCamera(scene.cid, ROBOT, sp) if scene is not None else None
    try:
        _write_sensed_trials(log, session, work, sp, rng, scene, camera)
    finally:
        if scene is not None:
            scene.close()


def _write_sensed_trials(
    log: TrialLogWriter,
    session: Session,
    work: Path,
    sp: SensingParams,
    rng: np.random.Generator,
    scene: World | None,
    camera: sensing.DepthCamera | None,
) -> None:
    params = session.params
    name = params.object_name
    model = OBJECTS[name]
    ros1 = log.format is LogFormat.ROS1
    link = sensing.camera_link_in_base(ROBOT)
    optical = sensing.optical_in_link()
    specs = [s for s in _marker_specs(name, model) if s.frame_id == topics.BASE_FRAME]
    loc_every = max(1, round(LOG_RATE_HZ / sp.loc_rate_hz))
    tag_every = max(1, round(LOG_RATE_HZ / sp.tag_rate_hz))
    depth_every = max(1, round(LOG_RATE_HZ / sp.depth_rate_hz))
    first = True
    for k in range(session.done):
        rec = TrialRecord.from_json(json.loads((work / f"trial_{k:05d}.json").read_text()))
        t = np.asarray(rec.t_ns, dtype=np.int64)
        if first:
            log.write_tf3(
                int(t[0]),
                [
                    (topics.BASE_FRAME, sensing.CAMERA_LINK, tuple(link.t), link.quat()),
                    (sensing.CAMERA_LINK, sensing.CAMERA_OPTICAL, (0.0, 0.0, 0.0), optical.quat()),
                ],
                static=True,
            )
            first = False
        loc = sensing.localization(t, rec.robot, sp, rng)
        cov = np.diag(np.square(loc.sigma))
        for j, tj in ticks_with_events(log, rec.t_ns, rec.events):
            tfs = [(sensing.ODOM_FRAME, topics.BASE_FRAME, loc.odom_base[j])]
            if j % loc_every == 0:
                tfs.insert(0, (topics.MAP_FRAME, sensing.ODOM_FRAME, loc.map_odom[j]))
                log.write_message(
                    sensing.AMCL_POSE,
                    "geometry_msgs/msg/PoseWithCovarianceStamped",
                    tj,
                    pose_with_covariance_stamped(
                        log.store, tj, topics.MAP_FRAME, loc.estimate[j], cov
                    ),
                )
            log.write_tf(tj, tfs)
            log.write_command(tj, rec.command[j])
            log.write_pose(sensing.GROUND_TRUTH_ROBOT, tj, rec.robot[j])
            log.write_pose(sensing.ground_truth_topic(name), tj, rec.obj[j])
            if camera is not None and scene is not None:
                if j % depth_every == 0:
                    scene.place_object(rec.obj[j])
                    log.write_message(
                        sensing.DEPTH_TOPIC,
                        "sensor_msgs/msg/PointCloud2",
                        tj,
                        point_cloud2(
                            log.store, tj, sensing.CAMERA_OPTICAL, camera.points(rec.robot[j], rng)
                        ),
                    )
            elif j % tag_every == 0:
                seen = sensing.detect_tags(tj, rec.robot[j], rec.obj[j], model, ROBOT, sp, rng)
                _write_detections(log, tj, seen, ros1=ros1)
            if j % LOG_RATE_HZ == 0:
                log.write_markers(tj, specs)


def _write_detections(
    log: TrialLogWriter, t_ns: int, seen: list[sensing.Detection], *, ros1: bool
) -> None:
    """Write tag detections as ar_track_alvar (ROS 1) or apriltag_ros (ROS 2) publish them."""
    frame = sensing.CAMERA_OPTICAL
    if ros1:
        markers = [(d.tag, (d.pose.t[0], d.pose.t[1], d.pose.t[2]), d.pose.quat()) for d in seen]
        log.write_message(
            sensing.ALVAR_TOPIC,
            ALVAR_MARKERS_MSGTYPE,
            t_ns,
            alvar_markers(log.store, t_ns, frame, markers),
        )
        return
    if seen:
        log.write_tf3(
            t_ns,
            [
                (
                    frame,
                    sensing.tag_frame(d.tag),
                    (d.pose.t[0], d.pose.t[1], d.pose.t[2]),
                    d.pose.quat(),
                )
                for d in seen
            ],
        )
    log.write_message(
        sensing.APRILTAG_TOPIC,
        APRILTAG_ARRAY_MSGTYPE,
        t_ns,
        apriltag_detections(log.store, t_ns, frame, [d.tag for d in seen]),
    )


def record(
    params: RecordParams,
    out: Path,
    fmt: LogFormat,
    *,
    resume: bool = False,
    overwrite: bool = False,
    demonstrations: Sequence[Path] = (),
    progress: ProgressFn | None = None,
) -> tuple[Session, int, float]:
    """Record a whole session into ``out``; return the session, messages and wall seconds."""
    work = partial_dir(out)
    check_record_args(params, out, len(demonstrations), resume=resume, overwrite=overwrite)
    if resume:
        session = load_session(work)
        if session.params != params:
            raise PushlogError(
                f"{work}: the interrupted recording used other parameters "
                f"({asdict(session.params)}); resume with the same arguments or remove it"
            )
    else:
        session = new_session(params, demonstrations)
        work.mkdir(parents=True)
        _atomic_json(work / "session.json", session.to_json())
    t0 = time.perf_counter()
    session = record_session(session, work, progress=progress)
    n = write_log(session, work, out, fmt, overwrite=overwrite)
    shutil.rmtree(work)
    return session, n, time.perf_counter() - t0


# ----------------------------------------------------------------------------------------
# Several independent sessions of one object, fanned out over an executor


def session_path(out: Path, k: int, fmt: LogFormat) -> Path:
    """Return where session ``k`` of a multi-session recording into ``out`` is written."""
    suffix = {LogFormat.MCAP: ".mcap", LogFormat.ROS1: ".bag", LogFormat.ROS2: ""}[fmt]
    return out / f"session-{k:03d}{suffix}"


def _session_task(
    _ctx: object, params: RecordParams, path: str, fmt: str, demos: tuple[str, ...]
) -> tuple[int, int, float]:
    """Record one session to ``path`` (atomically); (trials, messages, wall s).

    Idempotent: a finished log is left as it is; an unfinished one (its worker died)
    resumes after its last saved trial, which gives the same bytes as an uninterrupted run.
    """
    from pushlog.io.reader import open_log  # noqa: PLC0415

    out = Path(path)
    if out.exists():
        with open_log(out) as reader:
            return (params.trials * (params.configs + len(demos)), reader.message_count, 0.0)
    session, messages, wall = record(
        params,
        out,
        LogFormat(fmt),
        resume=partial_dir(out).is_dir(),
        demonstrations=[Path(d) for d in demos],
    )
    return (session.done, messages, wall)


def record_sessions(
    params: RecordParams,
    sessions: int,
    out: Path,
    fmt: LogFormat,
    executor: Executor,
    *,
    resume: bool = False,
    overwrite: bool = False,
    demonstrations: Sequence[Path] = (),
    progress: ProgressFn | None = None,
) -> list[tuple[Path, int, int, float]]:
    """Record ``sessions`` sessions into the directory ``out``, one task per session.

    Every session records the same configurations and schedule (``--seed``) in its own
    world, with its own noise (the seed and the session's number), so their logs ingest
    into one library. The directory appears complete or not at all: sessions are written
    into ``OUT.partial/`` and it is renamed at the end; ``resume`` continues it.
    """
    check_record_args(params, out, len(demonstrations), resume=resume, overwrite=overwrite)
    if sessions < 1:
        raise ConfigError("--sessions", f"must be >= 1, got {sessions}", "pass --sessions 2")
    work = partial_dir(out)
    work.mkdir(parents=True, exist_ok=True)
    per_session = params.trials * (params.configs + len(demonstrations))
    paths = [session_path(work, k, fmt) for k in range(sessions)]
    tasks = [
        Task(
            f"session{k}",
            (
                replace(params, session=k),
                str(paths[k]),
                fmt.value,
                tuple(str(d) for d in demonstrations),
            ),
        )
        for k in range(sessions)
    ]

    def tick() -> None:
        if progress is None:
            return
        done = 0
        for path in paths:
            if path.exists():
                done += per_session
            elif partial_dir(path).is_dir():
                done += sum(1 for _ in partial_dir(path).glob("trial_*.json"))
        progress(done, per_session * sessions)

    with executor.bind(None) as pool:
        res = pool.map(_session_task, tasks, tick=tick)
    tick()
    if out.exists():
        check_target(out, overwrite=overwrite)
        shutil.rmtree(out) if out.is_dir() else out.unlink()
    work.rename(out)
    return [(session_path(out, k, fmt), *res[t.key]) for k, t in enumerate(tasks)]
