"""Per-sequence arrays precomputed once per plan: keyframe poses, sigma points, means.

Everything is in the start-rest frame S of the sequence, padded to a common number of
keyframes (repeating the last), so that the poses of every sequence from a node X are
``X ⊕ (these arrays)`` in one vectorised composition.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.types.library import Library, LibrarySequence

FloatArray = npt.NDArray[np.float64]


def sigma_points(mean: npt.ArrayLike, cov: npt.ArrayLike, zeta: float) -> FloatArray:
    """Return the 2L+1 = 7 sigma points (7, 3) of a pose distribution (docs/method.md, "Planning").

    χ₀ = μ, χᵢ = μ + ζ (√Σ)ᵢ, χᵢ₊ₗ = μ − ζ (√Σ)ᵢ, with √Σ the lower Cholesky factor (a
    tiny jitter is added to a singular Σ).
    """
    mu = np.asarray(mean, dtype=np.float64)
    s = np.asarray(cov, dtype=np.float64)
    try:
        root = np.linalg.cholesky(s)
    except np.linalg.LinAlgError:
        root = np.linalg.cholesky(s + np.eye(3) * 1e-10)
    cols = zeta * root.T  # rows are the columns of √Σ
    pts = np.vstack([mu, mu + cols, mu - cols])
    pts[:, 2] = se2.wrap(pts[:, 2])
    return pts


def _sigma_all(means: FloatArray, covs: FloatArray, zeta: float) -> FloatArray:
    """Return :func:`sigma_points` of every sequence (S, 7, 3), one batched Cholesky.

    A stack with a singular Σ falls back to the one-by-one function (its jitter).
    """
    try:
        roots = np.linalg.cholesky(covs)
    except np.linalg.LinAlgError:
        return np.array([sigma_points(m, c, zeta) for m, c in zip(means, covs, strict=True)])
    cols = zeta * np.swapaxes(roots, 1, 2)  # (S, 3, 3): rows are the columns of √Σ
    pts = np.concatenate([means[:, None, :], means[:, None, :] + cols, means[:, None, :] - cols], 1)
    pts[..., 2] = se2.wrap(pts[..., 2])
    return pts


@dataclass(frozen=True, slots=True)
class SequenceIndex:
    """The kept sequences of a library as padded arrays."""

    ids: npt.NDArray[np.int64]
    mean: FloatArray  # (S, 3)
    cov: FloatArray  # (S, 3, 3)
    object_keyframes: FloatArray  # (S, K, 3) ℘O at keyframes
    robot_keyframes: FloatArray  # (S, K, 3) ℘O ⊕ ℘R at keyframes: the robot in S
    sigma: FloatArray  # (S, 7, 3)
    sequences: tuple[LibrarySequence, ...]
    # what the achievability test checks of the object, contiguous for the kernels: its
    # keyframes after the first (℘O₁ = identity: the node itself, already checked, so that
    # a replan can start inside the safety margin) and the sigma points (S, K − 1 + 7, 3)
    object_checks: FloatArray

    def __len__(self) -> int:
        """Return the number of sequences."""
        return int(self.ids.size)


def object_checks(object_keyframes: FloatArray, sigma: FloatArray) -> FloatArray:
    """Return :attr:`SequenceIndex.object_checks`: keyframes after the first, then sigma points."""
    return np.ascontiguousarray(np.concatenate([object_keyframes[:, 1:], sigma], axis=1))


def build_index(
    lib: Library,
    zeta: float,
    batches: int | None = None,
    extra_std: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> SequenceIndex:
    """Index the kept sequences of ``lib`` (only those of the first ``batches`` batches).

    ``extra_std`` (σ of x, y, θ) is added to every outcome covariance for the sigma points.
    """
    seqs = tuple(s for s in lib.kept if batches is None or s.batch < batches)
    extra = np.diag(np.square(np.asarray(extra_std, dtype=np.float64)))
    k_max = max(len(s.sequence.keyframes) for s in seqs)
    obj = np.zeros((len(seqs), k_max, 3))
    rob = np.zeros((len(seqs), k_max, 3))
    for n, s in enumerate(seqs):
        q = s.sequence
        k = np.concatenate([q.keyframes, np.full(k_max - q.keyframes.size, q.keyframes[-1])])
        obj[n] = q.object_in_start[k]
        rob[n] = se2.compose(q.object_in_start[k], q.robot_in_object[k])
    covs = np.array([s.stats.covariance for s in seqs])
    sigma = _sigma_all(np.array([s.stats.mean for s in seqs]), covs + extra, zeta)
    return SequenceIndex(
        ids=np.array([s.sequence_id for s in seqs], dtype=np.int64),
        mean=np.array([s.stats.mean for s in seqs]),
        cov=covs,
        object_keyframes=obj,
        robot_keyframes=rob,
        sigma=sigma,
        sequences=seqs,
        object_checks=object_checks(obj, sigma),
    )


# the last few indexes built, with the library each was built from: a replan, a --tries run
# or a bench task plans with the same library many times (10 ms at 127 sequences each)
_CACHE: list[tuple[Library, tuple[float, int | None, tuple[float, ...]], SequenceIndex]] = []
_CACHE_SIZE = 8


def cached_index(
    lib: Library,
    zeta: float,
    batches: int | None = None,
    extra_std: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> SequenceIndex:
    """Return :func:`build_index` of ``lib``, built once per library object and parameters.

    Libraries are immutable (frozen dataclasses), so an index stays valid for as long as its
    library object lives; the cache holds the last 8.
    """
    key = (float(zeta), batches, tuple(float(v) for v in extra_std))
    for held, k, index in _CACHE:
        if held is lib and k == key:
            return index
    index = build_index(lib, zeta, batches, extra_std)
    _CACHE.append((lib, key, index))
    del _CACHE[:-_CACHE_SIZE]
    return index
