"""Track an object's planar pose through noisy, gappy detections (Kalman filter + smoother).

State (x, y, θ, vx, vy, ω) in the map frame with a constant-velocity model (white
acceleration noise); measurements are object poses (x, y, θ) composed from fiducial
detections through tf. Headings are handled by wrapping every innovation and keeping θ
continuous. A measurement whose Mahalanobis distance to the prediction exceeds the χ²
gate (3 degrees of freedom, ``gate_p``) is rejected as an outlier. A Rauch–Tung–Striebel
pass then smooths the whole log (ingest is offline, so every estimate may use later
detections too). The output is on the resampling grid, with each frame's covariance and
whether it is *estimated* (no accepted detection within ``observed_within_s``); frames in
a gap longer than ``max_gap_s`` are not valid at all, and pushes through them are dropped.

The model is linear (a constant-velocity model in the map frame, direct pose
measurements), so the EKF's Jacobians are constant and it reduces to a Kalman filter with
wrapped innovations; written out here (a few lines of numpy) because filterpy and
similar packages are unmaintained and neither wraps angles.

Given the robot's track and both outlines (``Contact``), the acceleration noise follows
what moves a passive object on casters: nothing but the robot. Untouched, it rests or
coasts (``untouched_scale`` × the noise); when the robot's outline comes within
``touch_margin`` of it, moving towards it, it may be shoved (``touched_scale`` ×). The
forward filter decides at each step from its own state, causally: in a gap the object
waits where it was last seen until the robot reaches it, and since the filter has no push
input, the robot then drives into that estimate; past ``touch_depth`` of overlap the
shove is over (a pushed object moves on with the robot at its speed) and the noise drops
again. So the smoother, bridging a gap, puts the push's acceleration where the robot met
the object instead of spreading it over the gap: a cubic through a 1 s gap that starts at
rest and ends at 0.3 m/s misses that corner by up to 3.75 cm. A detection of an untouched
object less likely than ``moved_p`` re-predicts the interval since the last detection with
the touched noise (a person, or the robot's side, may have moved it), so the quieter
model never makes the gate throw away a real motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely
from scipy.stats import chi2

from pushlog.geometry import se2
from pushlog.geometry.se2 import wrap
from pushlog.types import IntArray, PoseTrack

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class TrackerParams:
    """Noise model, gate and gap limits of the tracker."""

    meas_sigma_xy: float = 0.015  # m, one detection's object position (tag + localization)
    meas_sigma_yaw_deg: float = 2.0
    accel_sigma: float = 0.5  # m/s², white acceleration of the constant-velocity model
    alpha_sigma: float = 2.0  # rad/s²
    gate_p: float = 0.001  # a measurement this unlikely under the prediction is rejected
    max_gap_s: float = 1.0  # longer gaps are not bridged: frames in them are invalid
    observed_within_s: float = 0.1  # a frame this close to an accepted detection is observed
    # with the robot's track and outlines (Contact), the noise is scaled: an object the robot
    # does not touch only coasts; one within touch_margin of the robot, and overlapping it
    # by at most touch_depth, may be shoved; moved_p: an untouched object's detection this
    # unlikely was moved by something else (predicted again with the touched noise)
    untouched_scale: float = 0.5
    touched_scale: float = 2.0
    touch_margin: float = 0.04  # m
    touch_depth: float = 0.1  # m
    moved_p: float = 0.05


@dataclass(frozen=True, slots=True)
class Contact:
    """What the tracker needs to know where the robot can touch the object.

    ``robot_outline`` (R, 2) in base_link and ``object_outline`` (K, 2) in the object's frame,
    at the heights where they meet (``ObjectModel.outline_between``); ``robot`` is the
    robot's track in the tracker's frame (the localization estimate).
    """

    robot_outline: FloatArray
    object_outline: FloatArray
    robot: PoseTrack


def _densify(outline: FloatArray, step: float) -> FloatArray:
    """Return points along a closed outline, at most ``step`` apart."""
    out: list[FloatArray] = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / step))
        out.append(a + (b - a) * (np.arange(n)[:, None] / n))
    return np.vstack(out)


REACQUIRE_AFTER = 3  # rejections in a row after which the object is taken to have been shoved
SHOVE_SIGMA = (0.5, 0.5, 1.0)  # m/s, m/s, rad/s: how much a shove may change its velocity
APPROACH_TOLERANCE = 0.05  # m/s: a robot standing at the object (localization jitter) touches it
VELOCITY_HALF_WINDOW_NS = 50_000_000  # the robot's velocity: its track's slope over ±50 ms


class _Touch:
    """Whether the robot can be shoving the object at a timeline step (``Contact``)."""

    def __init__(self, c: Contact, times: IntArray, p: TrackerParams) -> None:
        h = VELOCITY_HALF_WINDOW_NS
        self.robot = se2.interpolate_in_time(times, c.robot.t_ns, c.robot.poses)
        before = se2.interpolate_in_time(times - h, c.robot.t_ns, c.robot.poses)
        after = se2.interpolate_in_time(times + h, c.robot.t_ns, c.robot.poses)
        d = se2.relative(before, after)  # in base_link at the earlier pose
        self.velocity = d / (2 * h * 1e-9)
        self.poly = shapely.Polygon(np.asarray(c.robot_outline, dtype=np.float64))
        shapely.prepare(self.poly)
        self.edge = self.poly.exterior
        self.outline = _densify(np.asarray(c.object_outline, dtype=np.float64), 0.02)
        self.margin, self.depth = p.touch_margin, p.touch_depth
        robot_r = float(np.hypot(*np.asarray(c.robot_outline).T).max())
        self.reach = robot_r + float(np.hypot(*self.outline.T).max()) + p.touch_margin

    def __call__(self, k: int, obj: FloatArray) -> bool:
        """Return whether the robot at step ``k`` touches the object at state ``obj``."""
        r = self.robot[k]
        if math.hypot(obj[0] - r[0], obj[1] - r[1]) > self.reach:
            return False
        rel = se2.relative(r, obj[:3])
        c, s = math.cos(rel[2]), math.sin(rel[2])
        pts = self.outline @ np.array([[c, s], [-s, c]]) + rel[:2]  # in base_link
        (ax, ay), (bx, by) = shapely.shortest_line(self.poly, shapely.Polygon(pts)).coords
        if math.hypot(bx - ax, by - ay) > self.margin:
            return False
        inside = shapely.contains_xy(self.poly, pts[:, 0], pts[:, 1])
        if inside.any():
            overlap = float(shapely.distance(self.edge, shapely.points(pts[inside])).max())
            if overlap > self.depth:
                return False  # the shove is over: the estimate stayed behind a pushed object
            nx, ny = ax, ay  # overlapping: outwards from the robot's centre
        else:
            nx, ny = bx - ax, by - ay
        # a robot moving away from the object cannot push it: the nearest point's velocity
        vx, vy, w = self.velocity[k]
        px, py = vx - w * ay, vy + w * ax
        norm = math.hypot(nx, ny)
        return norm == 0.0 or (px * nx + py * ny) / norm >= -APPROACH_TOLERANCE


@dataclass(frozen=True, slots=True)
class Track:
    """The tracker's output on the grid, with what it accepted and rejected."""

    poses: FloatArray  # (M, 3)
    cov: FloatArray  # (M, 3, 3)
    estimated: BoolArray  # (M,) no accepted detection nearby: the pose is a prediction
    valid: BoolArray  # (M,) false inside gaps longer than max_gap_s (and before the first)
    accepted: int
    rejected: int
    rejected_t_ns: IntArray
    longest_gap_s: float
    touched: BoolArray | None = None  # (M,) with a Contact: the robot may be shoving it


def _transition(dt: float) -> FloatArray:
    f = np.eye(6)
    f[0, 3] = f[1, 4] = f[2, 5] = dt
    return f


def _process(dt: float, p: TrackerParams) -> FloatArray:
    q = np.zeros((6, 6))
    for i, s in ((0, p.accel_sigma), (1, p.accel_sigma), (2, p.alpha_sigma)):
        s2 = s * s
        q[i, i] = s2 * dt**4 / 4
        q[i, i + 3] = q[i + 3, i] = s2 * dt**3 / 2
        q[i + 3, i + 3] = s2 * dt**2
    return q


H = np.hstack([np.eye(3), np.zeros((3, 3))])


@dataclass
class _Pass:
    """The forward filter's states along the timeline (what the smoother needs)."""

    x_pred: FloatArray
    p_pred: FloatArray
    x: FloatArray
    p: FloatArray
    f: FloatArray
    accepted: list[int]
    rejected: list[int]
    touched: BoolArray

    @staticmethod
    def empty(n: int) -> _Pass:
        """Return a pass of ``n`` steps, all zero."""
        z3, z6 = np.zeros((n, 6)), np.zeros((n, 6, 6))
        return _Pass(z3, z6, z3.copy(), z6.copy(), z6.copy(), [], [], np.zeros(n, dtype=bool))


def _innovation(
    x: FloatArray, cov: FloatArray, z: FloatArray, r: FloatArray
) -> tuple[FloatArray, FloatArray, float]:
    """Return a measurement's innovation (heading wrapped), its covariance and its NIS."""
    innov = z - H @ x
    innov[2] = float(wrap(innov[2]))
    s = H @ cov @ H.T + r
    return innov, s, float(innov @ np.linalg.solve(s, innov))


def _predict(
    x: FloatArray, cov: FloatArray, dt: float, p: TrackerParams, scale: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Return the state and covariance ``dt`` s on (process noise × ``scale``²) and F."""
    f = _transition(dt)
    q = _process(dt, p) * scale**2
    return f @ x, f @ cov @ f.T + q, f


def _forward(
    times: IntArray,
    kinds: npt.NDArray[np.int8],
    z_at: FloatArray,
    p: TrackerParams,
    touch: _Touch | None = None,
) -> _Pass:
    """Kalman filter over the timeline; measurements beyond the χ² gate are rejected.

    It rewinds in two cases: ``last`` is the state after the last measurement (a detection
    of an untouched object less likely than ``moved_p`` predicts the interval since then
    again with the touched noise); ``kept`` the state after the last accepted one (after
    REACQUIRE_AFTER rejections in a row the object was shoved and its velocity is unknown:
    the filter goes back there with SHOVE_SIGMA added, and re-reads what it rejected).
    """
    r = np.diag([p.meas_sigma_xy**2, p.meas_sigma_xy**2, math.radians(p.meas_sigma_yaw_deg) ** 2])
    gate, moved = (float(chi2.ppf(1.0 - a, 3)) for a in (p.gate_p, p.moved_p))
    n, out = times.size, _Pass.empty(times.size)
    # the first measurement, at rest: its own noise, a unit velocity spread
    x = np.concatenate([z_at[int(np.flatnonzero(kinds == 1)[0])], np.zeros(3)])
    cov, t_prev = np.diag([r[0, 0], r[1, 1], r[2, 2], 1.0, 1.0, 1.0]), int(times[0])
    last = kept = (-1, x, cov, t_prev)
    forced, misses, k = False, 0, 0
    loud = np.zeros(n, dtype=bool)  # steps predicted with the touched noise
    while k < n:
        t = int(times[k])
        scale = 1.0
        if touch is not None:
            out.touched[k] = touch(k, x)
            loud[k] = forced or out.touched[k]
            scale = p.touched_scale if loud[k] else p.untouched_scale
        x, cov, f = _predict(x, cov, (t - t_prev) * 1e-9, p, scale)
        out.x_pred[k], out.p_pred[k], out.f[k] = x, cov, f
        if kinds[k] == 1:
            innov, s, nis = _innovation(x, cov, z_at[k], r)
            quiet = touch is not None and not forced and not loud[last[0] + 1 : k + 1].all()
            if quiet and nis > moved and out.accepted:
                k, x, cov, t_prev = last
                k, forced = k + 1, True
                continue
            if nis <= gate or not out.accepted:
                gain = cov @ H.T @ np.linalg.inv(s)
                x, cov = x + gain @ innov, (np.eye(6) - gain @ H) @ cov
                out.accepted.append(t)
                kept, misses = (k, x, cov, t), 0
            else:
                out.rejected.append(t)
                misses += 1
                if misses == REACQUIRE_AFTER:
                    del out.rejected[-misses:]
                    k, x, cov, t_prev = last = kept
                    cov = cov + np.diag([0.0, 0.0, 0.0, *SHOVE_SIGMA]) ** 2
                    k, forced, misses = k + 1, touch is not None, misses + 1
                    continue
            forced = forced and misses > REACQUIRE_AFTER
            last = (k, x, cov, t)
        out.x[k], out.p[k] = x, cov
        t_prev = t
        k += 1
    return out


def _smooth(fw: _Pass) -> tuple[FloatArray, FloatArray]:
    """Rauch–Tung–Striebel smoother, backwards over the same timeline."""
    sm, sp = fw.x.copy(), fw.p.copy()
    for k in range(len(sm) - 2, -1, -1):
        pp = fw.p_pred[k + 1]
        c = fw.p[k] @ fw.f[k + 1].T @ np.linalg.pinv(pp)
        sm[k] = fw.x[k] + c @ (sm[k + 1] - fw.x_pred[k + 1])
        sp[k] = fw.p[k] + c @ (sp[k + 1] - pp) @ c.T
    return sm, sp


def track(
    t_meas: npt.ArrayLike,
    z_meas: npt.ArrayLike,
    grid: npt.ArrayLike,
    p: TrackerParams,
    contact: Contact | None = None,
) -> Track:
    """Filter and smooth measurements (K, 3) at ``t_meas`` onto ``grid`` (M,) stamps (ns).

    With ``contact`` the acceleration noise depends on whether the robot touches the object.

    Raises:
        ValueError: if there is no measurement.
    """
    tm = np.asarray(t_meas, dtype=np.int64)
    zm = np.asarray(z_meas, dtype=np.float64).reshape(-1, 3)
    tg = np.asarray(grid, dtype=np.int64)
    if tm.size == 0:
        raise ValueError("no measurement to track")
    # one timeline of grid stamps (kind 0) and measurements (kind 1), in time order;
    # a measurement at a grid stamp is applied before that stamp is read
    times = np.concatenate([tg, tm])
    kinds = np.concatenate([np.zeros(tg.size, dtype=np.int8), np.ones(tm.size, dtype=np.int8)])
    index = np.concatenate([np.arange(tg.size), np.arange(tm.size)])
    ev = np.lexsort((-kinds, times))
    z_at = np.zeros((ev.size, 3))
    is_meas = kinds[ev] == 1
    z_at[is_meas] = zm[index[ev][is_meas]]
    touch = None if contact is None else _Touch(contact, times[ev], p)
    fw = _forward(times[ev], kinds[ev], z_at, p, touch)
    sm, sp = _smooth(fw)
    at = np.flatnonzero(~is_meas)
    gi = index[ev][at]
    acc = np.asarray(fw.accepted, dtype=np.int64)
    out_poses = np.zeros((tg.size, 3))
    out_cov = np.zeros((tg.size, 3, 3))
    out_poses[gi] = sm[at, :3]
    out_poses[:, 2] = wrap(out_poses[:, 2])
    out_cov[gi] = sp[at][:, :3, :3]
    gaps = np.diff(acc) * 1e-9 if acc.size > 1 else np.zeros(1)
    return Track(
        out_poses,
        out_cov,
        _nearest_gap(tg, acc) > p.observed_within_s * 1e9,
        _bridged(tg, acc, p.max_gap_s * 1e9),
        len(fw.accepted),
        len(fw.rejected),
        np.asarray(fw.rejected, dtype=np.int64),
        float(gaps.max(initial=0.0)),
        None if touch is None else _on_grid(fw.touched[at], gi, tg.size),
    )


def _on_grid(values: BoolArray, gi: IntArray, m: int) -> BoolArray:
    out = np.zeros(m, dtype=bool)
    out[gi] = values
    return out


def _nearest_gap(t: IntArray, acc: IntArray) -> FloatArray:
    """Return each stamp's distance (ns) to the nearest accepted measurement."""
    hi = np.clip(np.searchsorted(acc, t), 0, acc.size - 1)
    lo = np.clip(hi - 1, 0, acc.size - 1)
    out: FloatArray = np.minimum(np.abs(acc[hi] - t), np.abs(t - acc[lo])).astype(np.float64)
    return out


def _bridged(t: IntArray, acc: IntArray, max_gap_ns: float) -> BoolArray:
    """Return whether each stamp lies between accepted measurements at most a gap apart."""
    hi = np.searchsorted(acc, t, side="left")
    inside = (hi > 0) & (hi < acc.size)
    exact = (hi < acc.size) & (acc[np.clip(hi, 0, acc.size - 1)] == t)
    span = acc[np.clip(hi, 0, acc.size - 1)] - acc[np.clip(hi - 1, 0, acc.size - 1)]
    ok: BoolArray = exact | (inside & (span <= max_gap_ns))
    return ok
