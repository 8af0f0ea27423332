"""SE(2) on arrays of planar poses ``(..., 3)`` = ``(x, y, theta)``.

Every function is vectorised over leading axes and broadcasts like numpy. Angles are
radians, wrapped to ``[-pi, pi)``. ``compose(a, b)`` is ``a ⊕ b`` (``b`` expressed in ``a``'s
frame, then taken to ``a``'s parent frame), ``inverse(a)`` is ``⊖a``, and
``relative(a, b) = ⊖a ⊕ b`` is ``b`` seen from ``a``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

TWO_PI = 2.0 * np.pi


def as_poses(poses: npt.ArrayLike) -> FloatArray:
    """Return ``poses`` as a float64 array whose last axis has length 3.

    Raises:
        ValueError: if the last axis is not of length 3.
    """
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"poses must have shape (..., 3), got {arr.shape}")
    return arr


def wrap(theta: npt.ArrayLike) -> FloatArray:
    """Wrap angles to ``[-pi, pi)``."""
    t = np.asarray(theta, dtype=np.float64)
    out: FloatArray = np.mod(t + np.pi, TWO_PI) - np.pi
    # np.mod can return TWO_PI - eps rounding to exactly TWO_PI, i.e. +pi; fold it back.
    return np.where(out >= np.pi, out - TWO_PI, out)


def unwrap_about(theta: npt.ArrayLike, reference: npt.ArrayLike) -> FloatArray:
    """Shift each angle by a multiple of 2π so that it lies within π of ``reference``.

    Used before averaging angles: the mean of unwrapped angles is meaningful, the mean of
    raw wrapped angles near ±π is not.
    """
    t = np.asarray(theta, dtype=np.float64)
    ref = np.asarray(reference, dtype=np.float64)
    return ref + wrap(t - ref)


def compose(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Compose poses: ``a ⊕ b`` for pose arrays of broadcastable shapes ``(..., 3)``."""
    pa, pb = as_poses(a), as_poses(b)
    c, s = np.cos(pa[..., 2]), np.sin(pa[..., 2])
    x = pa[..., 0] + c * pb[..., 0] - s * pb[..., 1]
    y = pa[..., 1] + s * pb[..., 0] + c * pb[..., 1]
    th = wrap(pa[..., 2] + pb[..., 2])
    return np.stack(np.broadcast_arrays(x, y, th), axis=-1)


def inverse(a: npt.ArrayLike) -> FloatArray:
    """Invert poses: ``⊖a``, so that composing a pose with its inverse gives the identity."""
    pa = as_poses(a)
    c, s = np.cos(pa[..., 2]), np.sin(pa[..., 2])
    x = -c * pa[..., 0] - s * pa[..., 1]
    y = s * pa[..., 0] - c * pa[..., 1]
    return np.stack([x, y, wrap(-pa[..., 2])], axis=-1)


def relative(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Return ``⊖a ⊕ b``: pose ``b`` expressed in the frame of pose ``a``."""
    pa, pb = as_poses(a), as_poses(b)
    c, s = np.cos(pa[..., 2]), np.sin(pa[..., 2])
    dx = pb[..., 0] - pa[..., 0]
    dy = pb[..., 1] - pa[..., 1]
    x = c * dx + s * dy
    y = -s * dx + c * dy
    th = wrap(pb[..., 2] - pa[..., 2])
    return np.stack(np.broadcast_arrays(x, y, th), axis=-1)


def interpolate(a: npt.ArrayLike, b: npt.ArrayLike, s: npt.ArrayLike) -> FloatArray:
    """Interpolate between poses: positions linearly, headings along the shorter arc.

    ``s`` = 0 gives ``a`` and ``s`` = 1 gives ``b``; ``s`` broadcasts against the leading axes.
    """
    pa, pb = as_poses(a), as_poses(b)
    f = np.asarray(s, dtype=np.float64)
    xy = pa[..., :2] + f[..., None] * (pb[..., :2] - pa[..., :2])
    th = wrap(pa[..., 2] + f * wrap(pb[..., 2] - pa[..., 2]))
    x, y = xy[..., 0], xy[..., 1]
    return np.stack(np.broadcast_arrays(x, y, th), axis=-1)


def interpolate_in_time(
    t_query: npt.ArrayLike, t: npt.ArrayLike, poses: npt.ArrayLike
) -> FloatArray:
    """Sample a pose track ``poses`` (N, 3) stamped ``t`` (N,) at the stamps ``t_query`` (M,).

    ``t`` must be non-decreasing. Queries outside ``[t[0], t[-1]]`` are clamped to the end
    poses; callers that must not extrapolate check the span first.
    """
    tt = np.asarray(t, dtype=np.float64)
    tq = np.asarray(t_query, dtype=np.float64)
    p = as_poses(poses)
    if tt.size == 1:
        return np.repeat(p[:1], tq.size, axis=0)
    hi = np.clip(np.searchsorted(tt, tq, side="right"), 1, tt.size - 1)
    lo = hi - 1
    span = tt[hi] - tt[lo]
    f = np.where(span > 0, (tq - tt[lo]) / np.where(span > 0, span, 1.0), 0.0)
    return interpolate(p[lo], p[hi], np.clip(f, 0.0, 1.0))


def rotation_jacobian(theta: npt.ArrayLike) -> FloatArray:
    """Return ``J = blockdiag(R(theta), 1)``, shape ``(..., 3, 3)``."""
    th = np.asarray(theta, dtype=np.float64)
    c, s = np.cos(th), np.sin(th)
    J = np.zeros((*th.shape, 3, 3))
    J[..., 0, 0] = c
    J[..., 0, 1] = -s
    J[..., 1, 0] = s
    J[..., 1, 1] = c
    J[..., 2, 2] = 1.0
    return J


def rotate_covariance(cov: npt.ArrayLike, theta: npt.ArrayLike) -> FloatArray:
    """Rotate pose covariances ``(..., 3, 3)`` into a frame turned by ``theta``: ``J Σ Jᵀ``."""
    S = np.asarray(cov, dtype=np.float64)
    if S.shape[-2:] != (3, 3):
        raise ValueError(f"covariance must have shape (..., 3, 3), got {S.shape}")
    J = rotation_jacobian(theta)
    out: FloatArray = J @ S @ np.swapaxes(J, -1, -2)
    return out


def yaw_from_quaternion(q: npt.ArrayLike) -> FloatArray:
    """Return the heading (rotation about z) of quaternions ``(..., 4)`` in (x, y, z, w) order.

    The quaternions need not be normalised. For a rotation that is not about z alone this is
    the yaw of the ZYX Euler decomposition, as tf's ``getYaw``.
    """
    qq = np.asarray(q, dtype=np.float64)
    x, y, z, w = qq[..., 0], qq[..., 1], qq[..., 2], qq[..., 3]
    return wrap(np.arctan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z))


def quaternion_from_yaw(theta: npt.ArrayLike) -> FloatArray:
    """Return unit quaternions ``(..., 4)`` (x, y, z, w) for rotations by ``theta`` about z."""
    half = 0.5 * np.asarray(theta, dtype=np.float64)
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=-1)


def to_matrix(poses: npt.ArrayLike) -> FloatArray:
    """Return 4×4 homogeneous transforms ``(..., 4, 4)`` of planar poses (z = 0)."""
    p = as_poses(poses)
    c, s = np.cos(p[..., 2]), np.sin(p[..., 2])
    T = np.zeros((*p.shape[:-1], 4, 4))
    T[..., 0, 0] = c
    T[..., 0, 1] = -s
    T[..., 1, 0] = s
    T[..., 1, 1] = c
    T[..., 2, 2] = 1.0
    T[..., 3, 3] = 1.0
    T[..., 0, 3] = p[..., 0]
    T[..., 1, 3] = p[..., 1]
    return T


def from_matrix(T: npt.ArrayLike) -> FloatArray:
    """Project 4×4 (or 3×3 planar) homogeneous transforms onto planar poses ``(..., 3)``."""
    M = np.asarray(T, dtype=np.float64)
    if M.shape[-2:] not in {(4, 4), (3, 3)}:
        raise ValueError(f"transforms must have shape (..., 4, 4) or (..., 3, 3), got {M.shape}")
    tcol = M.shape[-1] - 1
    th = np.arctan2(M[..., 1, 0], M[..., 0, 0])
    return np.stack([M[..., 0, tcol], M[..., 1, tcol], wrap(th)], axis=-1)


def covariance_ellipse(
    mean: npt.ArrayLike, cov: npt.ArrayLike, k: float = 3.0, n: int = 37
) -> FloatArray:
    """Return ``n`` points (n, 2) of the k-σ ellipse of the (x, y) block of a pose covariance."""
    m = np.asarray(mean, dtype=np.float64)
    vals, vecs = np.linalg.eigh(np.asarray(cov, dtype=np.float64)[:2, :2])
    t = np.linspace(0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    pts: FloatArray = (vecs @ (np.sqrt(np.maximum(vals, 0.0))[:, None] * k * circle)).T + m[:2]
    return pts


def motion_segments(
    t_ns: npt.NDArray[np.int64],
    poses: npt.NDArray[np.float64],
    *,
    max_gap_s: float = 0.5,
    max_speed: float = 3.0,
    max_turn_rate: float = 6.0,
) -> list[slice]:
    """Split a trajectory where it was not motion: a time gap or a jump no body makes.

    The recorder resets the robot and the object between trials (a teleport, after a
    second's gap); drawn or exported as one path, that reads as a dash across the room at
    metres per second. A new segment starts after a gap over ``max_gap_s`` or a step faster
    than ``max_speed`` (m/s) or ``max_turn_rate`` (rad/s): faster than any robot or object
    pushlog deals with moves.
    """
    if len(t_ns) < 2:
        return [slice(0, len(t_ns))]
    dt = np.diff(t_ns) / 1e9
    step = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(poses[:, 2]))))
    with np.errstate(divide="ignore", invalid="ignore"):
        cut = (dt > max_gap_s) | (step > max_speed * np.maximum(dt, 1e-9))
        cut |= turn > max_turn_rate * np.maximum(dt, 1e-9)
    starts = [0, *(np.flatnonzero(cut) + 1).tolist()]
    ends = [*starts[1:], len(t_ns)]
    return [slice(a, b) for a, b in zip(starts, ends, strict=True)]


def within(pose: npt.ArrayLike, goal: npt.ArrayLike, delta: float, omega: float) -> bool:
    """Return whether one ``pose`` is within ``delta`` m and ``omega`` rad of ``goal``.

    The goal test of the planner and of the execution, boundaries included.
    """
    p, g = np.asarray(pose, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    return math.hypot(*(p[:2] - g[:2])) <= delta and abs(float(wrap(p[2] - g[2]))) <= omega
