"""Simulated sensing: noisy localization and fiducial detections from the robot's camera.

``--sensing ideal`` logs the true poses (map → base_link, map → OBJECT), as before.
``--sensing tags`` and ``--sensing depth`` log what a real robot has instead, computed from
the true trajectories of a recorded trial (pure functions of the poses and a seeded
generator, so a resumed recording writes the same bytes):

- localization: ``map → odom`` (10 Hz, the localizer's correction) and ``odom → base_link``
  (30 Hz, drifting odometry), composing to an estimate whose error is a slowly varying
  AR(1) process (about 1 cm and 0.5°, correlated over 2 s); the same estimate on
  ``/amcl_pose`` (PoseWithCovarianceStamped);
- a camera on the robot's mast (``base_link → camera_link → camera_optical``, static):
  each of the object's tags (models.py) is detected at 15 Hz when its centre is in the
  field of view and range and it faces the camera (within 70°), with noise growing with
  range and random drop-outs. ROS 2 logs carry ``apriltag_msgs/AprilTagDetectionArray``
  with the poses on ``/tf`` (``camera_optical → tag36h11:ID``, as apriltag_ros does); ROS 1
  logs ``ar_track_alvar_msgs/AlvarMarkers`` on ``/ar_pose_marker``;
- (``depth``) instead of tags, the camera's depth image as a ``sensor_msgs/PointCloud2`` in
  the optical frame on ``/camera/depth/points`` at 3 Hz, rendered by pybullet's CPU renderer
  (TinyRenderer) from the recorded poses, with range-dependent noise along each ray and
  pixel drop-outs; the floor and other bodies are in it, the robot's own body is not (as
  after a real robot's self filter: from this mast it would fill the lower image);
- ground truth on ``/ground_truth/robot_pose`` and ``/ground_truth/OBJECT_pose``, so that
  every estimate can be scored.

Tags are not occluded by other bodies (there are none in the recorder's room, and the
basket sits below the camera's view of the tags); depth images are rendered, so they are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from pushlog.geometry import se2
from pushlog.models import ObjectModel, RobotModel, Tag
from pushlog.modes import Sensing, choices
from pushlog.sim._pybullet import pb

if TYPE_CHECKING:
    from pushlog.sim.world import World
    from pushlog.stages.registration import Registrar

FloatArray = npt.NDArray[np.float64]

SENSING_MODES = choices(Sensing)
CAMERA_LINK = "camera_link"
CAMERA_OPTICAL = "camera_optical"
ODOM_FRAME = "odom"
TAG_FAMILY = "tag36h11"
AMCL_POSE = "/amcl_pose"
ALVAR_TOPIC = "/ar_pose_marker"
APRILTAG_TOPIC = "/apriltag/detections"
GROUND_TRUTH_ROBOT = "/ground_truth/robot_pose"
DEPTH_TOPIC = "/camera/depth/points"


def ground_truth_topic(object_name: str) -> str:
    """Return the topic of an object's true pose in a sensed log."""
    return f"/ground_truth/{object_name}_pose"


# camera_link (x forward, y left, z up) -> optical frame (z forward, x right, y down)
OPTICAL_IN_LINK = Rotation.from_matrix([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


@dataclass(frozen=True, slots=True)
class SensingParams:
    """The simulated sensors (defaults: a tuned AMCL and a 720p tag detector)."""

    mode: str = Sensing.IDEAL
    loc_sigma_xy: float = 0.01  # m, stationary error of the localization estimate
    loc_sigma_yaw_deg: float = 0.5
    loc_tau_s: float = 2.0  # correlation time of that error
    odom_drift_xy: float = 0.02  # m/√s random walk of the odom frame
    odom_drift_yaw_deg: float = 1.0  # °/√s
    loc_rate_hz: float = 10.0
    tag_rate_hz: float = 15.0
    tag_sigma_base: float = 0.004  # m, position noise at 0 m ...
    tag_sigma_per_m: float = 0.004  # ... plus this per metre of range
    tag_sigma_rot_deg: float = 1.5
    tag_dropout: float = 0.05
    max_view_angle_deg: float = 70.0
    depth_rate_hz: float = 3.0  # point clouds: a low rate, as a CPU-bound pipeline logs them
    depth_size: tuple[int, int] = (96, 56)  # pixels (a D455 at 1/8 decimation, 87° × 58°)
    depth_sigma_per_m2: float = 0.0025  # m: depth noise σ = this × range² (1 cm at 2 m)
    depth_dropout: float = 0.02  # share of pixels without a depth

    def validate(self) -> None:
        """Check the mode."""
        if self.mode not in SENSING_MODES:
            from pushlog.errors import ConfigError  # noqa: PLC0415

            raise ConfigError(
                "--sensing", f"unknown sensing {self.mode!r}", f"use one of {SENSING_MODES}"
            )


@dataclass(frozen=True, slots=True)
class Pose3:
    """A rigid transform: translation (3,) and rotation."""

    t: FloatArray
    r: Rotation

    def __matmul__(self, other: Pose3) -> Pose3:
        """Compose: ``self ∘ other``."""
        return Pose3(self.t + self.r.apply(other.t), self.r * other.r)

    def inv(self) -> Pose3:
        """Return the inverse transform."""
        ri = self.r.inv()
        return Pose3(-ri.apply(self.t), ri)

    def quat(self) -> tuple[float, float, float, float]:
        """Return the rotation as (x, y, z, w)."""
        q = self.r.as_quat()
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def planar3(p: npt.ArrayLike) -> Pose3:
    """Lift a planar pose (x, y, θ) to 3D at z = 0."""
    x, y, th = (float(v) for v in np.asarray(p, dtype=np.float64)[:3])
    return Pose3(np.array([x, y, 0.0]), Rotation.from_euler("z", th))


def tag_in_object(tag: Tag) -> Pose3:
    """Return the tag frame in the object frame (z out of the tag, y up)."""
    return Pose3(np.array([tag.x, tag.y, tag.z]), Rotation.from_matrix(np.array(tag.axes())))


def camera_link_in_base(robot: RobotModel) -> Pose3:
    """Return camera_link in base_link (on the mast, pitched down)."""
    return Pose3(
        np.asarray(robot.camera_xyz, dtype=np.float64),
        Rotation.from_euler("y", robot.camera_pitch_deg, degrees=True),
    )


def optical_in_link() -> Pose3:
    """Return the optical frame in camera_link."""
    return Pose3(np.zeros(3), OPTICAL_IN_LINK)


def camera_in_base(robot: RobotModel) -> Pose3:
    """Return the optical frame in base_link."""
    return camera_link_in_base(robot) @ optical_in_link()


@dataclass
class Localization:
    """What the localizer publishes over a trial."""

    estimate: FloatArray  # (N, 3) map → base_link as estimated, at every tick
    odom_base: FloatArray  # (N, 3) odom → base_link, at every tick
    map_odom: FloatArray  # (N, 3) map → odom, at every tick (logged at loc_rate_hz)
    sigma: tuple[float, float, float]  # the covariance's standard deviations


def localization(
    t_ns: npt.ArrayLike, robot: npt.ArrayLike, p: SensingParams, rng: np.random.Generator
) -> Localization:
    """Simulate odometry drift and a localizer's estimate along a true trajectory."""
    t = np.asarray(t_ns, dtype=np.int64)
    true = np.asarray(robot, dtype=np.float64)
    n = len(t)
    dt = np.diff(t, prepend=t[0]) * 1e-9
    sig = np.array([p.loc_sigma_xy, p.loc_sigma_xy, math.radians(p.loc_sigma_yaw_deg)])
    drift = np.array([p.odom_drift_xy, p.odom_drift_xy, math.radians(p.odom_drift_yaw_deg)])
    err = np.zeros((n, 3))
    walk = np.zeros((n, 3))
    err[0] = rng.normal(0.0, sig)
    for k in range(1, n):
        a = math.exp(-dt[k] / p.loc_tau_s)
        err[k] = a * err[k - 1] + math.sqrt(1 - a * a) * rng.normal(0.0, sig)
        walk[k] = walk[k - 1] + math.sqrt(dt[k]) * rng.normal(0.0, drift)
    estimate = se2.compose(true, err)
    odom_base = se2.compose(walk, true)  # the odom frame wanders off the map frame
    map_odom = se2.compose(estimate, se2.inverse(odom_base))
    return Localization(
        estimate, odom_base, map_odom, (float(sig[0]), float(sig[1]), float(sig[2]))
    )


@dataclass(frozen=True, slots=True)
class Detection:
    """One tag seen by the camera: its pose in the optical frame, and the truth."""

    t_ns: int
    tag: int
    pose: Pose3  # noisy, in camera_optical
    true_pose: Pose3


def detect_tags(
    t_ns: int,
    robot: npt.ArrayLike,
    obj: npt.ArrayLike,
    model: ObjectModel,
    robot_model: RobotModel,
    p: SensingParams,
    rng: np.random.Generator,
) -> list[Detection]:
    """Return the tags the camera sees at the true poses ``robot`` and ``obj``."""
    cam = planar3(robot) @ camera_in_base(robot_model)
    cam_inv = cam.inv()
    o = planar3(obj)
    hfov, vfov = (math.radians(a) / 2 for a in robot_model.camera_fov_deg)
    lo, hi = robot_model.camera_range
    cos_max = math.cos(math.radians(p.max_view_angle_deg))
    out: list[Detection] = []
    for tag in model.tags:
        in_cam = cam_inv @ (o @ tag_in_object(tag))
        x, y, z = in_cam.t
        rng_m = float(np.linalg.norm(in_cam.t))
        normal = in_cam.r.apply([0.0, 0.0, 1.0])
        facing = float(-normal @ in_cam.t) / max(rng_m, 1e-9)
        visible = (
            z > 0
            and lo <= rng_m <= hi
            and abs(math.atan2(x, z)) <= hfov
            and abs(math.atan2(y, z)) <= vfov
            and facing >= cos_max
        )
        # draw the noise whether or not it is seen, so that visibility changes elsewhere
        # do not shift the random stream of later detections
        dt = rng.normal(0.0, p.tag_sigma_base + p.tag_sigma_per_m * rng_m, 3)
        dr = rng.normal(0.0, math.radians(p.tag_sigma_rot_deg), 3)
        dropped = rng.uniform() < p.tag_dropout
        if not visible or dropped:
            continue
        noisy = Pose3(in_cam.t + dt, Rotation.from_rotvec(dr) * in_cam.r)
        out.append(Detection(t_ns, tag.id, noisy, in_cam))
    return out


PARKED = np.array([100.0, 100.0, 0.0])  # where a render world keeps its robot: out of view


class DepthCamera:
    """The mast camera's depth image, rendered by pybullet's CPU renderer (TinyRenderer).

    ``points`` returns the valid pixels back-projected into the optical frame (x right,
    y down, z forward), each moved along its ray by noise of σ = k·range² and 2 % of the
    pixels dropped, as a D455's decimated depth stream looks.
    """

    def __init__(self, cid: int, robot_model: RobotModel, params: SensingParams) -> None:
        """Render in pybullet client ``cid`` (a render World: its object and obstacles)."""
        self.cid = cid
        self.params = params
        self.cam = camera_in_base(robot_model)
        self.near, self.far = robot_model.camera_range
        self.vfov = robot_model.camera_fov_deg[1]
        w, h = params.depth_size
        f = (h / 2) / math.tan(math.radians(self.vfov) / 2)  # square pixels
        # TinyRenderer samples pixel (u, v) at image coordinates (u, v + 1) from the top
        # left (its rows are flipped from OpenGL's, sampled at pixel corners): measured
        # against a floor plane seen at 30° pitch, which this reconstructs to within 3 µm
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64) + 1)
        self.rays = np.stack([(u - w / 2) / f, (v - h / 2) / f, np.ones_like(u)], -1).reshape(-1, 3)
        self.projection = pb.computeProjectionMatrixFOV(
            self.vfov, w / h, 0.05, self.far + 0.5, physicsClientId=cid
        )

    def points(self, true_robot: npt.ArrayLike, rng: np.random.Generator) -> FloatArray:
        """Return the noisy depth points (N, 3) in the optical frame, seen from ``true_robot``."""
        cam = planar3(true_robot) @ self.cam
        r = cam.r.as_matrix()
        eye = cam.t
        view = pb.computeViewMatrix(
            eye.tolist(), (eye + r[:, 2]).tolist(), (-r[:, 1]).tolist(), physicsClientId=self.cid
        )
        w, h = self.params.depth_size
        img = pb.getCameraImage(
            w,
            h,
            view,
            self.projection,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.cid,
        )
        near, far = 0.05, self.far + 0.5
        d = np.asarray(img[3], dtype=np.float64).reshape(-1)
        z = far * near / (far - (far - near) * d)  # the z-buffer's depth along the axis
        # one draw per pixel whatever is visible, so the stream does not depend on the scene
        noise = rng.normal(0.0, 1.0, z.size) * self.params.depth_sigma_per_m2 * z * z
        dropped = rng.uniform(size=z.size) < self.params.depth_dropout
        rng_m = z * np.linalg.norm(self.rays, axis=1)
        keep = (rng_m >= self.near) & (rng_m <= self.far) & ~dropped
        zn = z + noise
        out: FloatArray = self.rays[keep] * zn[keep, None]
        return out


def cloud_in_map(points: FloatArray, robot: npt.ArrayLike, robot_model: RobotModel) -> FloatArray:
    """Return optical-frame points in the map frame, seen from ``robot`` (believed or true)."""
    cam = planar3(robot) @ camera_in_base(robot_model)
    return np.asarray(cam.t + cam.r.apply(points), dtype=np.float64)


def tag_frame(tag_id: int) -> str:
    """Return the tf frame of a tag, as apriltag_ros names it."""
    return f"{TAG_FAMILY}:{tag_id}"


class Observer:
    """What the executing robot knows: its localization estimate and the object's pose.

    ``ideal`` reads the simulator. ``tags`` keeps a localization error (the same AR(1)
    process as in logs) and, to observe the object at rest, averages 0.5 s of tag
    detections composed through the *estimated* robot pose. The robot drives in its
    estimated frame: a pose it believes it reaches is, in truth, ``true_of(pose)``.
    """

    def __init__(
        self,
        mode: str,
        model: ObjectModel,
        robot_model: RobotModel,
        rng: np.random.Generator,
        params: SensingParams | None = None,
    ) -> None:
        """Start with a localization error drawn from its stationary distribution."""
        self.params = params or SensingParams(mode)
        self.params.validate()
        self.ideal = mode == Sensing.IDEAL
        self.model = model
        self.robot_model = robot_model
        self.rng = rng
        self.sig = np.array(
            [
                self.params.loc_sigma_xy,
                self.params.loc_sigma_xy,
                math.radians(self.params.loc_sigma_yaw_deg),
            ]
        )
        self.err = np.zeros(3) if self.ideal else rng.normal(0.0, self.sig)
        self.cam = camera_in_base(robot_model)
        self.mode = mode
        self.depth: DepthCamera | None = None
        self.scene: World | None = None
        self.registrar: Registrar | None = None
        self.prior: FloatArray | None = None  # depth: where registration starts (last fix)

    def attach(self, scene: World) -> None:
        """Render depth images in ``scene``: a copy of the executing world without the robot.

        The object is put at its true pose in it before each image; the robot stays parked
        out of view (its own body is not in the clouds, as after a real robot's self
        filter).
        """
        if self.mode != Sensing.DEPTH:
            return
        self.scene = scene
        scene.place_robot(PARKED)
        from pushlog.stages.registration import (  # noqa: PLC0415 - open3d only for depth
            ModelCloud,
            Registrar,
            RegistrationParams,
            model_mesh_of,
        )

        rp = RegistrationParams()
        self.depth = DepthCamera(scene.cid, self.robot_model, self.params)
        self.registrar = Registrar(ModelCloud.of_mesh(model_mesh_of(self.model), rp), rp)

    def advance(self, dt: float) -> None:
        """Let the localization error evolve for ``dt`` seconds."""
        if self.ideal or dt <= 0:
            return
        a = math.exp(-dt / self.params.loc_tau_s)
        self.err = a * self.err + math.sqrt(1 - a * a) * self.rng.normal(0.0, self.sig)

    def robot(self, true_robot: FloatArray) -> FloatArray:
        """Return the robot's estimate of its pose."""
        return true_robot if self.ideal else se2.compose(true_robot, self.err)

    def test_noise(self) -> FloatArray:
        """Return the covariance the χ² test adds for observing both ends of a push."""
        return np.zeros((3, 3)) if self.ideal else observation_cov(self.params)

    def goal_margin(self) -> tuple[float, float]:
        """Return how far inside the goal region (m, rad) an estimate must be to stop.

        Two standard deviations of one at-rest observation: a robot whose estimate is just
        inside the tolerance is, in truth, as likely just outside.
        """
        if self.ideal:
            return (0.0, 0.0)
        one = np.sqrt(np.diag(observation_cov(self.params)) / 2)
        return (2.0 * float(one[0]), 2.0 * float(one[2]))

    def true_of(self, believed: FloatArray) -> FloatArray:
        """Return where the robot truly is when it believes it is at ``believed``."""
        return believed if self.ideal else se2.compose(believed, se2.inverse(self.err))

    def object(self, t_ns: int, true_robot: FloatArray, true_obj: FloatArray) -> FloatArray | None:
        """Return one frame's object estimate from the tags in view (None if none)."""
        if self.ideal:
            return true_obj
        if self.mode == Sensing.DEPTH:
            return self._object_from_depth(true_robot, true_obj)
        seen = detect_tags(
            t_ns, true_robot, true_obj, self.model, self.robot_model, self.params, self.rng
        )
        if not seen:
            return None
        est_cam = planar3(self.robot(true_robot)) @ self.cam
        by_id = {t.id: t for t in self.model.tags}
        poses = []
        for d in seen:
            obj = est_cam @ d.pose @ tag_in_object(by_id[d.tag]).inv()
            yaw = float(obj.r.as_euler("ZYX")[0])
            poses.append([obj.t[0], obj.t[1], yaw])
        return mean_pose(np.array(poses))

    def _object_from_depth(self, true_robot: FloatArray, true_obj: FloatArray) -> FloatArray | None:
        if self.depth is None or self.registrar is None or self.scene is None:
            raise RuntimeError("Observer.attach(scene) must come before a depth observation")
        self.scene.place_object(true_obj)
        believed = self.robot(true_robot)
        cloud = cloud_in_map(self.depth.points(true_robot, self.rng), believed, self.robot_model)
        cam = cloud_in_map(np.zeros((1, 3)), believed, self.robot_model)[0]
        outline = np.asarray(self.robot_model.footprint, dtype=np.float64)
        fit = self.registrar.locate(cloud, cam, self.prior, believed, outline)
        if not fit.ok:
            return None
        self.prior = fit.pose
        return fit.pose


def mean_pose(poses: FloatArray) -> FloatArray:
    """Return the mean of planar poses (N, 3), the heading as a circular mean."""
    p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    th = math.atan2(float(np.sin(p[:, 2]).mean()), float(np.cos(p[:, 2]).mean()))
    return np.array([float(p[:, 0].mean()), float(p[:, 1].mean()), th])


def observation_cov(p: SensingParams) -> FloatArray:
    """Return the covariance of the difference of two at-rest observations by the camera.

    Each is an average of 0.5 s of detections whose error is dominated by the
    localization's (correlated over seconds, so it does not average out) plus the tags';
    the difference of two such observations has about twice their variance.
    """
    if p.mode == Sensing.DEPTH:  # registration: about 5 mm and 0.3° at 1–2 m (bench_sensing.py)
        xy, yaw = 0.005, math.radians(0.3)
    else:
        xy, yaw = p.tag_sigma_base, math.radians(p.tag_sigma_rot_deg) / 2
    one = np.array(
        [
            p.loc_sigma_xy**2 + xy**2,
            p.loc_sigma_xy**2 + xy**2,
            math.radians(p.loc_sigma_yaw_deg) ** 2 + yaw**2,
        ]
    )
    return np.diag(2.0 * one)


def execution_std(mode: str) -> tuple[float, float, float]:
    """Return the σ (x, y, θ) by which pushes go off when the robot sees through ``mode``.

    Plans for such a robot add it to every outcome's covariance (``PlanParams.extra_std``),
    so that their sigma points keep the clearance the noisier execution needs.
    """
    if mode == Sensing.IDEAL:
        return (0.0, 0.0, 0.0)
    d = np.sqrt(np.diag(observation_cov(SensingParams(mode))))
    return (float(d[0]), float(d[1]), float(d[2]))
