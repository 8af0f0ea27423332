"""Conservative, vectorised collision checks of footprints at many poses.

A pose is checked in two steps against the world's raster (:class:`~pushlog.planning.world.Grid`):

1. the footprint's circumscribed circle: free if the clearance lower bound at its centre
   exceeds the circumradius (one lookup answers most poses in open space);
2. otherwise its sample points — a grid of interior points and points along the outline —
   are looked up: the pose is free only if every point's cell lies farther than
   ``r_cover + res·√2`` from every occupied cell, where ``r_cover`` is the largest distance
   from any point of the footprint to its nearest sample point (measured on a fine grid).

Both are conservative: a footprint that touches an obstacle is never reported free (if it
contains an obstacle point q, some sample point p lies within r_cover of q, and the cells
of p and q are at most r_cover + res·√2 apart; the test is checked against exact shapely
intersection on random poses in the tests). The price is a margin of about 6 cm.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import shapely

from pushlog.planning.kernels import farthest_from, free_poses
from pushlog.planning.world import Grid

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class Footprint:
    """A 2D outline (K, 2) in its body frame, with sample points and their cover radius."""

    outline: FloatArray
    radius: float
    points: FloatArray  # the outline's points first, then the interior grid
    cover: float
    n_boundary: int

    @staticmethod
    def of(outline: npt.ArrayLike, spacing: float = 0.04) -> Footprint:
        """Sample a footprint: interior grid and outline points, ``spacing`` apart.

        Sampling takes about 5 ms a footprint and every plan needs two, so the result is
        cached by the outline's values: the footprint is shared, never modify its arrays
        (they stay writable because the compiled kernels take them as they are).
        """
        a = np.ascontiguousarray(outline, dtype=np.float64)
        return _sampled(a.tobytes(), a.shape, spacing)

    @staticmethod
    def sample(outline: npt.ArrayLike, spacing: float = 0.04) -> Footprint:
        """Sample a footprint without the cache (see :meth:`of`)."""
        poly = shapely.Polygon(np.asarray(outline, dtype=np.float64))
        if not poly.is_valid or poly.area <= 0:
            raise ValueError(f"footprint is not a valid polygon: {np.asarray(outline).tolist()}")
        x0, y0, x1, y1 = poly.bounds
        gx, gy = np.meshgrid(
            np.arange(x0, x1 + spacing, spacing), np.arange(y0, y1 + spacing, spacing)
        )
        inside = shapely.contains_xy(poly, gx, gy)
        interior = np.column_stack([gx[inside], gy[inside]])
        ring = poly.exterior
        n = max(4, math.ceil(ring.length / spacing))
        boundary = np.array(
            [ring.interpolate(d).coords[0] for d in np.linspace(0, ring.length, n, endpoint=False)]
        )
        points = np.vstack([boundary, interior]) if interior.size else boundary
        fine = 0.005
        fx, fy = np.meshgrid(np.arange(x0, x1 + fine, fine), np.arange(y0, y1 + fine, fine))
        fsel = shapely.contains_xy(poly, fx, fy)
        edge = np.linspace(0, ring.length, 8 * n)
        dense = np.vstack(
            [
                np.column_stack([fx[fsel], fy[fsel]]),
                np.array([ring.interpolate(d).coords[0] for d in edge]),
            ]
        )
        cover = farthest_from(np.ascontiguousarray(dense), np.ascontiguousarray(points)) + fine
        # the circumradius from the outline's vertices: the sample points along the outline
        # need not land on a vertex, and a sharp corner between two of them reaches farther
        vertices = np.asarray(ring.coords, dtype=np.float64)
        radius = float(np.hypot(vertices[:, 0], vertices[:, 1]).max())
        return Footprint(np.array(outline, dtype=np.float64), radius, points, cover, len(boundary))


@functools.lru_cache(maxsize=64)
def _sampled(outline: bytes, shape: tuple[int, ...], spacing: float) -> Footprint:
    return Footprint.sample(np.frombuffer(outline, dtype=np.float64).reshape(shape), spacing)


def inflated(outline: npt.ArrayLike, distance: float) -> FloatArray:
    """Return a footprint outline grown by ``distance`` (square corners stay square)."""
    poly = shapely.Polygon(np.asarray(outline, dtype=np.float64)).buffer(
        distance, join_style="mitre"
    )
    return np.asarray(poly.exterior.coords[:-1], dtype=np.float64)


class Checker:
    """Answer "is this footprint free at these poses?" for many poses at once."""

    def __init__(self, grid: Grid) -> None:
        """Check against ``grid`` (occupied cells and their distance field)."""
        self.grid = grid
        self.margin = grid.resolution * math.sqrt(2.0)

    def free(self, fp: Footprint, poses: npt.ArrayLike) -> BoolArray:
        """Return, for poses (..., 3), whether ``fp`` placed there is clear of obstacles."""
        p = np.ascontiguousarray(poses, dtype=np.float64)
        shape = p.shape[:-1]
        g = self.grid
        out = free_poses(
            p.reshape(-1, 3),
            fp.radius,
            fp.points,
            g.dist,
            g.origin[0],
            g.origin[1],
            g.resolution,
            fp.cover + self.margin,
        )
        result: BoolArray = out.reshape(shape)
        return result

    def free_numpy(self, fp: Footprint, poses: npt.ArrayLike) -> BoolArray:
        """Return the same as :meth:`free`, in numpy (the reference for the kernel)."""
        p = np.asarray(poses, dtype=np.float64)
        shape = p.shape[:-1]
        flat = p.reshape(-1, 3)
        out = self.grid.clearance(flat[:, :2]) > fp.radius
        todo = np.flatnonzero(~out)
        if todo.size:
            ok = self._points_ok(flat[todo], fp.points, fp.cover)
            out[todo[ok]] = True
        result: BoolArray = out.reshape(shape)
        return result

    def _points_ok(self, poses: FloatArray, points: FloatArray, cover: float) -> BoolArray:
        """Return whether every sample point at each pose (M, 3) lies in a safe cell."""
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        px, py = points[:, 0], points[:, 1]
        wx = poses[:, 0:1] + c[:, None] * px - s[:, None] * py
        wy = poses[:, 1:2] + s[:, None] * px + c[:, None] * py
        safe = self.grid.field(np.stack([wx, wy], axis=-1)) > cover + self.margin
        ok: BoolArray = np.all(safe, axis=1)
        return ok
