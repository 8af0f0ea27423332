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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.stats import chi2

from pushlog.geometry.se2 import wrap
from pushlog.types import IntArray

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


def _forward(
    times: IntArray, kinds: npt.NDArray[np.int8], z_at: FloatArray, p: TrackerParams
) -> _Pass:
    """Kalman filter over the timeline; measurements beyond the χ² gate are rejected."""
    r = np.diag([p.meas_sigma_xy**2, p.meas_sigma_xy**2, math.radians(p.meas_sigma_yaw_deg) ** 2])
    gate = float(chi2.ppf(1.0 - p.gate_p, 3))
    n = times.size
    out = _Pass(
        np.zeros((n, 6)),
        np.zeros((n, 6, 6)),
        np.zeros((n, 6)),
        np.zeros((n, 6, 6)),
        np.zeros((n, 6, 6)),
        [],
        [],
    )
    first = int(np.flatnonzero(kinds == 1)[0])
    x = np.zeros(6)
    x[:3] = z_at[first]
    cov = np.diag([r[0, 0], r[1, 1], r[2, 2], 1.0, 1.0, 1.0])
    t_prev = int(times[0])
    for k in range(n):
        t = int(times[k])
        f = _transition((t - t_prev) * 1e-9)
        x = f @ x
        cov = f @ cov @ f.T + _process((t - t_prev) * 1e-9, p)
        out.x_pred[k], out.p_pred[k], out.f[k] = x, cov, f
        if kinds[k] == 1:
            innov = z_at[k] - H @ x
            innov[2] = float(wrap(innov[2]))
            s = H @ cov @ H.T + r
            if float(innov @ np.linalg.solve(s, innov)) <= gate or not out.accepted:
                gain = cov @ H.T @ np.linalg.inv(s)
                x = x + gain @ innov
                cov = (np.eye(6) - gain @ H) @ cov
                out.accepted.append(t)
            else:
                out.rejected.append(t)
        out.x[k], out.p[k] = x, cov
        t_prev = t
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
) -> Track:
    """Filter and smooth measurements (K, 3) at ``t_meas`` onto ``grid`` (M,) stamps (ns).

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
    fw = _forward(times[ev], kinds[ev], z_at, p)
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
    )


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
