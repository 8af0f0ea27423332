"""Object poses from depth point clouds: register the object's model cloud with open3d.

One cloud (already in the map frame, with the camera's position) gives one planar pose
measurement, or none when no fit passes the checks:

1. segment: drop the floor (points below ``min_z``) and the robot's own body (points inside
   its footprint), keep a disc of ``crop_radius`` around the prior when there is one;
2. initialise: from the prior (the tracker's last pose) when there is one; otherwise
   globally, with open3d's FPFH features + RANSAC, plus ICP starts at the segment's centroid
   every 30° of heading (FPFH on the few hundred points of a partly seen chair is often
   wrong; the starts make the global step reliable, deterministically);
3. refine: point-to-plane ICP (coarse then fine correspondence distance), against only the
   model points that face the camera at the current estimate (back-face culling: otherwise
   a seen backrest's rear face matches the model's front face, 6 cm off), projected to
   SE(2) between rounds (the object stands on the floor);
4. check: fitness (share of the segment within ``fit_distance`` of the model) and inlier
   RMSE, and free space: the model must not stand in front of what the camera saw through
   (the share of its visible points that would occlude an observed point by more than
   ``free_space_margin``). The candidate with the best fitness − violations wins; below
   ``min_fitness`` or above ``max_rmse`` / ``max_violation`` the cloud gives no pose.

The free-space test is written here because open3d scores a fit only by the source's
correspondences, which cannot see a model standing where the camera saw empty space (a
chair turned 180° fits the visible backrest as well as the right one does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from pushlog.errors import ConfigError
from pushlog.models import OBJECTS
from pushlog.types.log import CloudFrames

if TYPE_CHECKING:
    from pushlog.models import ObjectModel

FloatArray = npt.NDArray[np.float64]


KEEP_STARTS = 3  # global step: the starts refined after the coarse rounds


@dataclass(frozen=True, slots=True)
class RegistrationParams:
    """Segmentation, registration and acceptance settings (defaults: a D455 at 1–3 m)."""

    min_z: float = 0.12  # m: points below are floor (and casters, which swivel)
    crop_radius: float = 0.8  # m around the prior's position
    voxel: float = 0.02  # m: the segment and the model are downsampled to this
    fpfh_voxel: float = 0.03  # m: resolution of the global step's features
    coarse_distance: float = 0.08  # m: ICP correspondence distance, first round
    fit_distance: float = 0.025  # m: fine rounds and the fitness test
    min_points: int = 40  # a segment with fewer points gives no pose
    min_fitness: float = 0.9
    max_rmse: float = 0.02  # m
    free_space_margin: float = 0.05  # m
    max_violation: float = 0.25
    seed: int = 0  # RANSAC's random stream (open3d's global seed, set before each call)


@dataclass(frozen=True, slots=True)
class Fit:
    """One registration: the object pose (x, y, θ) in the map frame and its checks."""

    pose: FloatArray
    fitness: float
    rmse: float
    violation: float
    points: int
    ok: bool
    method: str  # "prior" or "global"
    reason: str = ""


def _o3d() -> Any:  # noqa: ANN401 - the open3d module (its stubs are partial)
    try:
        import open3d  # noqa: PLC0415 - heavy (0.8 s); only depth pipelines need it
    except ImportError as err:  # pragma: no cover - open3d is a dependency of `make test`
        raise ConfigError(
            "object.cloud",
            f"open3d is not importable ({err})",
            "pip install 'pushlog[depth]' (open3d-cpu; on Debian it needs libusb-1.0-0)",
        ) from err
    open3d.utility.set_verbosity_level(open3d.utility.VerbosityLevel.Error)
    # one thread: open3d's parallel RANSAC and ICP reductions differ from run to run (even
    # seeded), and a closed loop amplifies the last bit into another execution
    open3d.utility.set_max_threads(1)
    return open3d


def _pose_matrix(p: npt.ArrayLike) -> FloatArray:
    x, y, th = (float(v) for v in np.asarray(p, dtype=np.float64)[:3])
    m = np.eye(4)
    c, s = math.cos(th), math.sin(th)
    m[:2, :2] = [[c, -s], [s, c]]
    m[0, 3], m[1, 3] = x, y
    return m


def _inverse(m: FloatArray) -> FloatArray:
    out: FloatArray = np.linalg.inv(m).astype(np.float64)
    return out


def _planar(m: FloatArray) -> FloatArray:
    return np.array([m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])])


def model_mesh_of(model: ObjectModel) -> Any:  # noqa: ANN401 - open3d TriangleMesh
    """Return the object's rigid parts (boxes) as one open3d triangle mesh."""
    o3d = _o3d()
    mesh = o3d.geometry.TriangleMesh()
    for b in model.parts:
        part = o3d.geometry.TriangleMesh.create_box(*b.size)
        part.translate(-np.asarray(b.size) / 2)
        part.rotate(o3d.geometry.get_rotation_matrix_from_xyz((0.0, 0.0, b.yaw)), center=(0, 0, 0))
        part.translate(b.center)
        mesh += part
    return mesh


def load_model_mesh(path: Path) -> Any:  # noqa: ANN401 - open3d TriangleMesh
    """Read a model mesh (PLY, OBJ, STL …; metres, in the object frame, z up from the floor).

    Raises:
        ConfigError: the file is missing or holds no triangles.
    """
    o3d = _o3d()
    if not path.is_file():
        raise ConfigError(path, "model mesh not found", "give object.cloud.model: a PLY/OBJ/STL")
    mesh = o3d.io.read_triangle_mesh(str(path))
    if len(mesh.triangles) == 0:
        raise ConfigError(
            path,
            "the model file holds no triangles",
            "export the object's mesh (not a bare point cloud) in metres, object frame",
        )
    return mesh


@dataclass(frozen=True, slots=True)
class ModelCloud:
    """The model's surface samples above ``min_z``: points and outward normals (object frame)."""

    points: FloatArray
    normals: FloatArray
    radius: float  # the largest horizontal distance of a point from the object's origin

    @staticmethod
    def of_mesh(mesh: Any, params: RegistrationParams, n: int = 8000) -> ModelCloud:  # noqa: ANN401
        """Sample a mesh uniformly (seeded) and downsample it to the registration's voxel."""
        o3d = _o3d()
        mesh.compute_triangle_normals()
        o3d.utility.random.seed(params.seed)
        pc = mesh.sample_points_uniformly(n, use_triangle_normal=True)
        pts = np.asarray(pc.points)
        pc = pc.select_by_index(np.flatnonzero(pts[:, 2] >= params.min_z).tolist())
        pc = pc.voxel_down_sample(params.voxel / 2)
        p = np.asarray(pc.points, dtype=np.float64)
        if len(p) == 0:
            raise ConfigError(
                "object.cloud.model",
                f"no part of the model is above min_z = {params.min_z} m",
                "lower object.cloud.min_z or check the mesh's units and up axis",
            )
        nrm = np.asarray(pc.normals, dtype=np.float64)
        nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
        return ModelCloud(p, nrm, float(np.hypot(p[:, 0], p[:, 1]).max()))


class Registrar:
    """Registers depth clouds against one object model (keeps open3d objects between calls)."""

    def __init__(self, model: ModelCloud, params: RegistrationParams | None = None) -> None:
        """Prepare the model's features for the global step."""
        self.o3d = _o3d()
        self.model = model
        self.params = params or RegistrationParams()
        self._target = self._cloud(model.points, model.normals)
        p = self.params
        self._target_down = self._target.voxel_down_sample(p.fpfh_voxel)
        self._target_fpfh = self._fpfh(self._target_down)

    def _cloud(self, points: FloatArray, normals: FloatArray | None = None) -> Any:  # noqa: ANN401
        o3d = self.o3d
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        if normals is not None:
            pc.normals = o3d.utility.Vector3dVector(normals)
        return pc

    def _fpfh(self, pc: Any) -> Any:  # noqa: ANN401
        o3d = self.o3d
        v = self.params.fpfh_voxel
        if not pc.has_normals():
            pc.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=2.5 * v, max_nn=30))
        return o3d.pipelines.registration.compute_fpfh_feature(
            pc, o3d.geometry.KDTreeSearchParamHybrid(radius=5 * v, max_nn=100)
        )

    def segment(
        self,
        points: FloatArray,
        prior: FloatArray | None,
        robot: FloatArray | None = None,
        robot_outline: FloatArray | None = None,
    ) -> FloatArray:
        """Return the cloud's points that may belong to the object (map frame)."""
        p = self.params
        pts = np.asarray(points, dtype=np.float64)
        keep = np.isfinite(pts).all(axis=1) & (pts[:, 2] >= p.min_z)
        if prior is not None:
            keep &= np.hypot(pts[:, 0] - prior[0], pts[:, 1] - prior[1]) <= p.crop_radius
        pts = pts[keep]
        if robot is not None and robot_outline is not None and len(pts):
            import shapely  # noqa: PLC0415

            c, s = math.cos(robot[2]), math.sin(robot[2])
            local = (pts[:, :2] - robot[:2]) @ np.array([[c, -s], [s, c]])
            body = shapely.Polygon(robot_outline).buffer(0.03)
            inside = shapely.contains_xy(body, local[:, 0], local[:, 1])
            pts = pts[~inside]
        return pts

    def register(
        self,
        points: FloatArray,
        camera: FloatArray,
        prior: FloatArray | None = None,
        robot: FloatArray | None = None,
        robot_outline: FloatArray | None = None,
    ) -> Fit:
        """Return the object's pose from one cloud (map frame); ``camera`` is its position."""
        p = self.params
        seg = self.segment(points, prior, robot, robot_outline)
        method = "prior" if prior is not None else "global"
        if len(seg) < p.min_points:
            return Fit(np.zeros(3), 0.0, 0.0, 0.0, len(seg), False, method, "too few points")
        src = self._cloud(seg).voxel_down_sample(p.voxel)
        if len(src.points) < p.min_points // 2:
            return Fit(np.zeros(3), 0.0, 0.0, 0.0, len(seg), False, method, "too few points")
        cam = np.asarray(camera, dtype=np.float64)
        starts = [np.asarray(prior, dtype=np.float64)] if prior is not None else []
        if prior is None:
            starts += self._global_starts(src, cam)
        pts = np.asarray(points, dtype=np.float64)
        scene = pts[np.isfinite(pts).all(axis=1)]
        # (correspondence distance, point-to-plane?) per ICP round
        fine = ((p.coarse_distance, True), (p.fit_distance, True), (p.fit_distance, True))
        if prior is not None:
            candidates = [self._icp(src, starts[0], cam, fine)]
        else:
            # a start may be off by the object's radius: wider rounds first, point-to-point
            # (point-to-plane diverges when most correspondences are wrong); only the
            # KEEP_STARTS best of them are refined and checked
            r = max(p.coarse_distance, self.model.radius)
            wide = ((r, False), (r / 2, False))
            coarse = [self._icp(src, st, cam, wide, every=3) for st in starts]
            coarse.sort(key=lambda c: -c[2])
            candidates = [self._icp(src, c[0], cam, fine) for c in coarse[:KEEP_STARTS]]
        best: Fit | None = None
        for pose, full, _ in candidates:
            fit = self._check(src, scene, pose, full, cam, method)
            if best is None or fit.fitness - fit.violation > best.fitness - best.violation:
                best = fit
        assert best is not None
        reason = ""
        if best.fitness < p.min_fitness:
            reason = f"fitness {best.fitness:.2f} < {p.min_fitness}"
        elif best.rmse > p.max_rmse:
            reason = f"rmse {best.rmse:.3f} m > {p.max_rmse}"
        elif best.violation > p.max_violation:
            reason = f"free-space violation {best.violation:.2f} > {p.max_violation}"
        return Fit(
            best.pose,
            best.fitness,
            best.rmse,
            best.violation,
            len(seg),
            not reason,
            method,
            reason,
        )

    def locate(
        self,
        points: FloatArray,
        camera: FloatArray,
        prior: FloatArray | None = None,
        robot: FloatArray | None = None,
        robot_outline: FloatArray | None = None,
    ) -> Fit:
        """Register from ``prior``, and globally when that fails (or there is no prior)."""
        fit = self.register(points, camera, prior, robot, robot_outline)
        if not fit.ok and prior is not None:
            fit = self.register(points, camera, None, robot, robot_outline)
        return fit

    def _global_starts(self, src: Any, cam: FloatArray) -> list[FloatArray]:  # noqa: ANN401
        o3d = self.o3d
        reg = o3d.pipelines.registration
        p = self.params
        v = p.fpfh_voxel
        down = src.voxel_down_sample(v)
        starts: list[FloatArray] = []
        if len(down.points) >= 10:
            o3d.utility.random.seed(p.seed)
            result = reg.registration_ransac_based_on_feature_matching(
                down,
                self._target_down,
                self._fpfh(down),
                self._target_fpfh,
                False,
                1.5 * v,
                reg.TransformationEstimationPointToPoint(False),
                3,
                [
                    reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
                    reg.CorrespondenceCheckerBasedOnDistance(1.5 * v),
                ],
                reg.RANSACConvergenceCriteria(20_000, 0.99),
            )
            starts.append(_planar(np.linalg.inv(np.asarray(result.transformation))))
        # the camera sees the near side: the object's origin lies about half its radius
        # beyond the centroid of what it sees
        centre = np.asarray(src.points).mean(axis=0)[:2]
        away = centre - cam[:2]
        centre = centre + 0.5 * self.model.radius * away / max(float(np.hypot(*away)), 1e-9)
        starts += [np.array([centre[0], centre[1], k * math.pi / 6]) for k in range(12)]
        return starts

    def _visible(self, pose: FloatArray, cam: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Return the model points (and normals) facing the camera, in the object frame."""
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rel = cam - np.array([pose[0], pose[1], 0.0])
        cam_obj = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], rel[2]])
        facing = np.einsum("ij,ij->i", self.model.normals, cam_obj - self.model.points) > 0
        return self.model.points[facing], self.model.normals[facing]

    def _icp(
        self,
        src: Any,  # noqa: ANN401
        start: FloatArray,
        cam: FloatArray,
        rounds: tuple[tuple[float, bool], ...],
        every: int = 1,
    ) -> tuple[FloatArray, FloatArray, float]:
        """Run ICP rounds from ``start``; return the planar pose, the 6-DoF fit, its fitness.

        ``every``: use every k-th model point (the coarse rounds need no fine model).
        """
        reg = self.o3d.pipelines.registration
        pose = start
        full = _inverse(_pose_matrix(pose))
        fitness = 0.0
        for dist, to_plane in rounds:
            pts, nrm = self._visible(pose, cam)
            pts, nrm = pts[::every], nrm[::every]
            result = reg.registration_icp(
                src,
                self._cloud(pts, nrm),
                dist,
                np.linalg.inv(_pose_matrix(pose)),
                reg.TransformationEstimationPointToPlane()
                if to_plane
                else reg.TransformationEstimationPointToPoint(False),
                reg.ICPConvergenceCriteria(max_iteration=30),
            )
            full = np.asarray(result.transformation, dtype=np.float64)
            pose = _planar(_inverse(full))
            fitness = float(result.fitness)
        return pose, full, fitness

    def _check(
        self,
        src: Any,  # noqa: ANN401
        scene: FloatArray,
        pose: FloatArray,
        full: FloatArray,
        cam: FloatArray,
        method: str,
    ) -> Fit:
        """Score a fit: fitness and RMSE, and the free-space violation.

        Fitness and RMSE are of the 6-DoF fit (a pushed chair tilts a few degrees on its
        casters); the measurement is its planar part.
        """
        reg = self.o3d.pipelines.registration
        pts, nrm = self._visible(pose, cam)
        check = reg.evaluate_registration(
            src, self._cloud(pts, nrm), self.params.fit_distance, full
        )
        violation = self._violation(scene, pts, pose, cam)
        return Fit(
            pose,
            float(check.fitness),
            float(check.inlier_rmse),
            violation,
            len(src.points),
            True,
            method,
        )

    def _violation(
        self, scene: FloatArray, model_pts: FloatArray, pose: FloatArray, cam: FloatArray
    ) -> float:
        """Return the share of visible model points standing in front of an observed point.

        Rays are binned by direction (1° bins around the camera); a model point whose range
        is shorter than the nearest observed point in its bin by more than the margin
        would have hidden that point: the camera saw through where the model claims to be.
        """
        if len(model_pts) == 0:
            return 1.0
        c, s = math.cos(pose[2]), math.sin(pose[2])
        world = model_pts[:, :2] @ np.array([[c, s], [-s, c]]) + pose[:2]
        model_map = np.column_stack([world, model_pts[:, 2]])

        def bins(x: FloatArray) -> tuple[npt.NDArray[np.int64], FloatArray]:
            d = x - cam
            r = np.linalg.norm(d, axis=1)
            az = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
            el = np.degrees(np.arcsin(np.clip(d[:, 2] / np.maximum(r, 1e-9), -1.0, 1.0)))
            key = np.round(az).astype(np.int64) * 1000 + np.round(el).astype(np.int64)
            return key, r

        k_obs, r_obs = bins(scene)
        order = np.argsort(k_obs, kind="stable")
        keys, first = np.unique(k_obs[order], return_index=True)
        nearest = np.minimum.reduceat(r_obs[order], first)
        k_mod, r_mod = bins(model_map)
        idx = np.searchsorted(keys, k_mod)
        idx = np.clip(idx, 0, len(keys) - 1)
        seen = keys[idx] == k_mod
        blocked = seen & (r_mod < nearest[idx] - self.params.free_space_margin)
        return float(blocked.sum()) / float(max(int(seen.sum()), 1))


def heading_spikes(
    poses: FloatArray, window: int = 3, max_deg: float = 45.0
) -> npt.NDArray[np.bool_]:
    """Return which of a fit sequence's headings disagree with their neighbours' (spikes).

    A partly seen object can fit its model turned by 90° or 180° (a chair seen side-on, a
    box from one face) with good fitness; tracking from such a fit repeats it for a few
    clouds. A fit whose heading is more than ``max_deg`` from the circular median of the
    ``window`` fits on each side of it is a spike: a robust (Hampel-like) filter, applied
    before the tracker, which would otherwise follow a spike after a gap and then reject
    the good fits that come after it.
    """
    th = np.asarray(poses, dtype=np.float64).reshape(-1, 3)[:, 2]
    n = th.size
    out = np.zeros(n, dtype=bool)
    limit = math.radians(max_deg)
    for k in range(n):
        lo, hi = max(0, k - window), min(n, k + window + 1)
        nb = np.delete(th[lo:hi], k - lo)
        if nb.size < 2:
            continue
        # circular median: the neighbour heading closest to all others
        d = np.abs(np.angle(np.exp(1j * (nb[:, None] - nb[None, :]))))
        med = nb[int(np.argmin(d.sum(axis=1)))]
        out[k] = abs(math.remainder(th[k] - med, 2 * math.pi)) > limit
    return out


def registrar_for(
    model: str | None, object_name: str, params: RegistrationParams, where: str
) -> Registrar:
    """Return a registrar for the object's mesh: ``model`` (a file), else the built-in one.

    Raises:
        ConfigError: if neither is there (``where`` names the log or topic map).
    """
    if model:
        mesh = load_model_mesh(Path(model))
    elif object_name in OBJECTS:
        mesh = model_mesh_of(OBJECTS[object_name])
    else:
        raise ConfigError(
            where,
            f"object.cloud: no model given and no built-in model {object_name!r}",
            "give object.cloud.model: the object's mesh (PLY/OBJ/STL, metres, object frame)",
        )
    return Registrar(ModelCloud.of_mesh(mesh, params), params)


@dataclass(frozen=True, slots=True)
class CloudTrack:
    """The object poses registered from a log's clouds, and what gave none."""

    t_ns: npt.NDArray[np.int64]
    poses: FloatArray  # (N, 3) in the map
    lost: int  # clouds without a transform into the map
    unfit: int  # clouds without a good fit


def register_clouds(
    frames: CloudFrames, registrar: Registrar, prior_max_age_s: float
) -> CloudTrack:
    """Register every cloud with the object's model: one pose measurement per good fit.

    Each cloud is moved into the map frame (the camera's position with it), the robot's own
    points are cut (its footprint at its pose then), and the model is registered from the
    last good fit when it is at most ``prior_max_age_s`` old, globally otherwise or when
    that fails (:meth:`Registrar.locate`). Clouds without a good fit give no measurement;
    the tracker fills their frames.
    """
    from scipy.spatial.transform import Rotation  # noqa: PLC0415

    outline = frames.robot_outline if len(frames.robot_outline) else None
    t_out: list[int] = []
    poses: list[np.ndarray] = []
    lost = rejected = 0
    last: np.ndarray | None = None
    last_t = 0
    age_ns = int(prior_max_age_s * 1e9)
    for i, cloud in enumerate(frames.points):
        if not frames.ok[i]:
            lost += 1
            continue
        t = int(frames.t_ns[i])
        pts = Rotation.from_quat(frames.rotation[i]).apply(cloud) + frames.translation[i]
        cam = frames.translation[i]
        pose_r = frames.robot[i] if frames.robot is not None and outline is not None else None
        prior = last if last is not None and t - last_t <= age_ns else None
        fit = registrar.locate(pts, cam, prior, pose_r, outline)
        if not fit.ok:
            rejected += 1
            continue
        t_out.append(t)
        poses.append(fit.pose)
        last, last_t = fit.pose, t
    return CloudTrack(
        np.array(t_out, dtype=np.int64),
        np.array(poses, dtype=np.float64).reshape(-1, 3),
        lost,
        rejected,
    )
