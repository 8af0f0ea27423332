"""SE(3) rigid transforms as (translation (..., 3), quaternion (..., 4) x-y-z-w) pairs.

Only what a tf buffer needs: compose, invert, interpolate (linear translation, slerp
rotation), projection to planar poses. scipy's ``Rotation`` does the quaternion algebra.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from pushlog.geometry.se2 import FloatArray, yaw_from_quaternion


class Transforms(NamedTuple):
    """A batch of rigid transforms; ``translation`` (N, 3) metres, ``rotation`` (N, 4) xyzw."""

    translation: FloatArray
    rotation: FloatArray

    def __len__(self) -> int:
        """Return the number of transforms."""
        return int(self.translation.shape[0])

    def planar(self) -> FloatArray:
        """Project onto planar poses (N, 3): x, y and the yaw of the rotation."""
        return np.column_stack(
            [self.translation[:, 0], self.translation[:, 1], yaw_from_quaternion(self.rotation)]
        )


def identity(n: int) -> Transforms:
    """Return ``n`` identity transforms."""
    rot = np.zeros((n, 4))
    rot[:, 3] = 1.0
    return Transforms(np.zeros((n, 3)), rot)


def compose(a: Transforms, b: Transforms) -> Transforms:
    """Return ``a · b`` elementwise (``b`` expressed in ``a``'s frame)."""
    ra, rb = Rotation.from_quat(a.rotation), Rotation.from_quat(b.rotation)
    t = a.translation + ra.apply(b.translation)
    return Transforms(t, (ra * rb).as_quat())


def invert(a: Transforms) -> Transforms:
    """Return ``a⁻¹`` elementwise."""
    inv = Rotation.from_quat(a.rotation).inv()
    return Transforms(-inv.apply(a.translation), inv.as_quat())


def interpolate(a: Transforms, b: Transforms, s: npt.ArrayLike) -> Transforms:
    """Interpolate elementwise: translation linearly, rotation by slerp, ``s`` in [0, 1]."""
    f = np.asarray(s, dtype=np.float64)
    t = a.translation + f[:, None] * (b.translation - a.translation)
    qa = a.rotation / np.linalg.norm(a.rotation, axis=1, keepdims=True)
    qb = b.rotation / np.linalg.norm(b.rotation, axis=1, keepdims=True)
    dot = np.sum(qa * qb, axis=1)
    qb = np.where(dot[:, None] < 0.0, -qb, qb)  # take the shorter arc
    dot = np.abs(dot)
    omega = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_o = np.sin(omega)
    small = sin_o < 1e-9
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * omega) / np.where(small, 1.0, sin_o))
    wb = np.where(small, f, np.sin(f * omega) / np.where(small, 1.0, sin_o))
    q = wa[:, None] * qa + wb[:, None] * qb
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return Transforms(t, q)
