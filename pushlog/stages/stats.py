"""Outcome statistics of a sequence's final object pose ℘O: Welford, merge, outliers, filter.

docs/method.md, "Learning": later trials of a configuration only update the
statistics of its final pose, incrementally, so individual outcomes need not be kept:

    μₙ = μₙ₋₁ + (xₙ − μₙ₋₁) / n
    Σₙ = ((n − 2) Σₙ₋₁ + (xₙ − μₙ)(xₙ − μₙ₋₁)ᵀ) / (n − 1)          (n ≥ 2)

pushlog keeps ``(n, μ, M2)`` with ``Σ = M2 / (n − 1)`` (the same recursion without the
division), which two independent batches merge exactly (Chan et al.'s parallel form), so
new trials join a library without the old ones. Headings are unwrapped about the running
mean before every update: the statistics are angle-safe near ±π.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.geometry.se2 import wrap
from pushlog.stages.params import ReliabilityParams
from pushlog.types import OutcomeStats

FloatArray = npt.NDArray[np.float64]

EMPTY = OutcomeStats(0, np.zeros(3), np.zeros((3, 3)))


def _delta(x: FloatArray, mean: FloatArray) -> FloatArray:
    d = np.asarray(x, dtype=np.float64) - mean
    d[2] = float(wrap(d[2]))
    return d


def welford_update(stats: OutcomeStats, x: npt.ArrayLike) -> OutcomeStats:
    """Add one final pose (x, y, θ) to the statistics."""
    xv = np.asarray(x, dtype=np.float64).reshape(3)
    n = stats.n + 1
    if n == 1:
        mean = xv.copy()
        mean[2] = float(wrap(mean[2]))
        return OutcomeStats(1, mean, np.zeros((3, 3)))
    d_before = _delta(xv, stats.mean)
    mean = stats.mean + d_before / n
    d_after = d_before - d_before / n  # x − μₙ, with x unwrapped about μₙ₋₁
    m2 = stats.m2 + np.outer(d_after, d_before)
    mean[2] = float(wrap(mean[2]))
    return OutcomeStats(n, mean, 0.5 * (m2 + m2.T))


def welford(xs: npt.ArrayLike) -> OutcomeStats:
    """Return the statistics of final poses ``xs`` (K, 3), added one by one."""
    stats = EMPTY
    for x in np.asarray(xs, dtype=np.float64).reshape(-1, 3):
        stats = welford_update(stats, x)
    return stats


def merge(a: OutcomeStats, b: OutcomeStats) -> OutcomeStats:
    """Merge the statistics of two disjoint sets of trials (parallel Welford)."""
    if a.n == 0:
        return b
    if b.n == 0:
        return a
    n = a.n + b.n
    d = _delta(b.mean, a.mean)
    mean = a.mean + d * (b.n / n)
    mean[2] = float(wrap(mean[2]))
    m2 = a.m2 + b.m2 + np.outer(d, d) * (a.n * b.n / n)
    return OutcomeStats(n, mean, 0.5 * (m2 + m2.T))


@dataclass(frozen=True, slots=True)
class OutlierParams:
    """Robust outlier rejection of trials before they update a configuration's statistics.

    Within a batch of ≥ ``min_batch`` trials: robust z = |x − median| / (1.4826 · MAD) per
    coordinate, with the scale floored at ``min_scale_xy`` / ``min_scale_theta``; a trial is
    out if any z > ``z_max``. The floors (5 cm, 5°) keep the MAD of a handful of trials,
    which can be tiny by chance, from ejecting ordinary spread: with them a trial must lie
    more than 17.5 cm or 17.5° from the median to be an outlier — a botched push (the robot
    slipped, the object hit something), not the casters' usual scatter. Against stored
    statistics with n ≥ ``min_n_mahalanobis``: Mahalanobis d² > ``chi2_max`` (χ²₃ at
    p = 0.001 by default).
    """

    z_max: float = 3.5
    min_batch: int = 5
    min_scale_xy: float = 0.05
    min_scale_theta: float = math.radians(5.0)
    min_n_mahalanobis: int = 4
    chi2_max: float = 16.27


def mad_outliers(xs: npt.ArrayLike, params: OutlierParams) -> npt.NDArray[np.bool_]:
    """Return a mask (K,) of the trials whose final pose is a robust outlier in its batch."""
    x = np.asarray(xs, dtype=np.float64).reshape(-1, 3)
    if x.shape[0] < params.min_batch:
        return np.zeros(x.shape[0], dtype=bool)
    ref = x[0, 2]
    th = ref + wrap(x[:, 2] - ref)
    th = float(np.median(th)) + wrap(th - float(np.median(th)))
    v = np.column_stack([x[:, 0], x[:, 1], th])
    med = np.median(v, axis=0)
    mad = 1.4826 * np.median(np.abs(v - med), axis=0)
    scale = np.maximum(mad, [params.min_scale_xy, params.min_scale_xy, params.min_scale_theta])
    z = np.abs(v - med) / scale
    out: npt.NDArray[np.bool_] = np.any(z > params.z_max, axis=1)
    return out


def pose_mahalanobis2(x: npt.ArrayLike, mean: npt.ArrayLike, cov: npt.ArrayLike) -> float:
    """Return d² of a pose (3,) against a mean (3,) and covariance (3, 3), heading wrapped.

    inf if the covariance is singular.
    """
    d = _delta(np.asarray(x, dtype=np.float64).reshape(3), np.asarray(mean, dtype=np.float64))
    try:
        return float(d @ np.linalg.solve(np.asarray(cov, dtype=np.float64), d))
    except np.linalg.LinAlgError:
        return math.inf


def mahalanobis2(stats: OutcomeStats, x: npt.ArrayLike) -> float:
    """Return d² of a final pose against the statistics (inf if Σ is singular)."""
    return pose_mahalanobis2(x, stats.mean, stats.covariance)


def reliability(stats: OutcomeStats, params: ReliabilityParams) -> tuple[bool, str]:
    """Return (kept, reason) for a sequence's statistics."""
    if stats.n < params.min_trials:
        return False, f"only {stats.n} trial(s); its spread is unknown (needs {params.min_trials})"
    sx, sy, st = (float(v) for v in stats.std)
    if sx > params.max_std_xy or sy > params.max_std_xy:
        return False, f"position std {max(sx, sy):.3f} m > {params.max_std_xy:.3f} m"
    if st > params.max_std_theta:
        return (
            False,
            f"heading std {math.degrees(st):.1f}° > {math.degrees(params.max_std_theta):.1f}°",
        )
    moved = math.hypot(float(stats.mean[0]), float(stats.mean[1]))
    turned = abs(float(stats.mean[2]))
    if moved < params.min_motion_xy and turned < params.min_motion_theta:
        return (
            False,
            (
                f"moves the object {moved:.3f} m and turns it {math.degrees(turned):.1f}°: "
                f"no move (under {params.min_motion_xy:.2f} m and "
                f"{math.degrees(params.min_motion_theta):.0f}°)"
            ),
        )
    return True, "reliable"
