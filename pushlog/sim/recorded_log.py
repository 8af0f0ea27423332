"""The recording's log: ideal (true poses on tf) or as a real robot logs it.

With ``--sensing tags|depth`` the trials are written as localization, tag detections or
depth clouds (:mod:`pushlog.sim.sensing`), with the ground truth on ``/ground_truth/*``.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import numpy.typing as npt

import pushlog
from pushlog.io import topics
from pushlog.io.messages import (
    MarkerSpec,
    alvar_markers,
    apriltag_detections,
    point_cloud2,
    pose_with_covariance_stamped,
)
from pushlog.io.typestores import ALVAR_MARKERS_MSGTYPE, APRILTAG_ARRAY_MSGTYPE
from pushlog.io.writer import LogFormat, TrialLogWriter
from pushlog.models import OBJECTS, ROBOT, ObjectModel
from pushlog.modes import Sensing
from pushlog.sim import sensing
from pushlog.sim.sensing import SensingParams
from pushlog.sim.session import Session
from pushlog.sim.ticks import (
    LOG_RATE_HZ,
    ticks_with_events,
    write_ticks,
)
from pushlog.sim.trial import TrialRecord
from pushlog.sim.world import World, WorldParams

FloatArray = npt.NDArray[np.float64]


def _marker_specs(object_name: str, model: ObjectModel) -> list[MarkerSpec]:
    return [
        MarkerSpec("footprint", 0, object_name, model.footprint, (1.0, 0.55, 0.1, 1.0)),
        MarkerSpec("footprint", 1, topics.BASE_FRAME, ROBOT.footprint, (0.2, 0.6, 1.0, 1.0)),
        MarkerSpec(
            "label", 2, object_name, ((0.0, 0.0),), (1.0, 1.0, 1.0, 1.0), text=object_name, z=1.0
        ),
    ]


def publish_trial(log: TrialLogWriter, object_name: str, rec: TrialRecord) -> None:
    """Write one trial's ticks and events as the canonical topics (the live view's feed)."""
    specs = _marker_specs(object_name, OBJECTS[object_name])
    write_ticks(log, object_name, rec, rec.events, specs)


def write_log(
    session: Session,
    work: Path,
    out: Path,
    fmt: LogFormat,
    *,
    overwrite: bool,
    storage: str = "mcap",
) -> int:
    """Write every saved trial of ``work`` into the final log; return the message count.

    ``storage``: a ROS 2 bag's storage, ``mcap`` or ``sqlite3`` (rosbag2's two plugins).
    """
    params = session.params
    model = OBJECTS[params.object_name]
    name = params.object_name
    specs = _marker_specs(name, model)
    with TrialLogWriter(out, fmt, storage=storage, overwrite=overwrite) as log:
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
        if params.sensing != Sensing.IDEAL:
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
    scene = (
        World(WorldParams(object_name=name, floor=params.floor))
        if sp.mode == Sensing.DEPTH
        else None
    )
    if scene is not None:
        scene.place_robot(sensing.PARKED)
    camera = sensing.DepthCamera(scene.cid, ROBOT, sp) if scene is not None else None
    try:
        _write_sensed_trials(log, session, work, sp, rng, scene, camera)
    finally:
        if scene is not None:
            scene.close()


def _write_camera_tf(log: TrialLogWriter, t_ns: int) -> None:
    """Write the camera's static frames: base_link → camera_link → camera_optical."""
    link = sensing.camera_link_in_base(ROBOT)
    optical = sensing.optical_in_link()
    log.write_tf3(
        t_ns,
        [
            (topics.BASE_FRAME, sensing.CAMERA_LINK, tuple(link.t), link.quat()),
            (sensing.CAMERA_LINK, sensing.CAMERA_OPTICAL, (0.0, 0.0, 0.0), optical.quat()),
        ],
        static=True,
    )


def _write_camera(
    log: TrialLogWriter,
    tick: tuple[int, int],
    rec: TrialRecord,
    sp: SensingParams,
    rng: np.random.Generator,
    scene: World | None,
    camera: sensing.DepthCamera | None,
    model: ObjectModel,
) -> None:
    """Write tick ``j``'s camera output at its rate: a depth cloud, else tag detections."""
    j, tj = tick
    if camera is not None and scene is not None:
        if j % max(1, round(LOG_RATE_HZ / sp.depth_rate_hz)) == 0:
            scene.place_object(rec.obj[j])
            log.write_message(
                sensing.DEPTH_TOPIC,
                "sensor_msgs/msg/PointCloud2",
                tj,
                point_cloud2(
                    log.store, tj, sensing.CAMERA_OPTICAL, camera.points(rec.robot[j], rng)
                ),
            )
    elif j % max(1, round(LOG_RATE_HZ / sp.tag_rate_hz)) == 0:
        seen = sensing.detect_tags(tj, rec.robot[j], rec.obj[j], model, ROBOT, sp, rng)
        _write_detections(log, tj, seen, ros1=log.format is LogFormat.ROS1)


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
    specs = [s for s in _marker_specs(name, model) if s.frame_id == topics.BASE_FRAME]
    loc_every = max(1, round(LOG_RATE_HZ / sp.loc_rate_hz))
    for k in range(session.done):
        rec = TrialRecord.from_json(json.loads((work / f"trial_{k:05d}.json").read_text()))
        t = np.asarray(rec.t_ns, dtype=np.int64)
        if k == 0:
            _write_camera_tf(log, int(t[0]))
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
            _write_camera(log, (j, tj), rec, sp, rng, scene, camera, model)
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
