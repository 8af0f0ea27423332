"""Worlds for planning, from pushlog scene documents and ROS ``map_server`` maps.

Both become a :class:`World` (the files are read by :func:`pushlog.io.maps.load_world`):
the map's size, its obstacles as exact polygons (scene files)
and a conservative occupancy raster with a distance field, from which collision checks are
answered in bulk (:mod:`pushlog.planning.collision`).

Scene YAML (the map frame's origin is the lower-left corner; walls around the border are
implied)::

    size: [15.0, 15.0]
    obstacles:
      - box: {center: [4.0, 3.0], size: [2.0, 0.8], yaw: 0.3}
      - circle: {center: [7.5, 7.5], radius: 0.5}
      - polygon: {points: [[1, 1], [2, 1], [2, 3]]}
    objects:                       # other passive objects: obstacles to the planner
      - {type: chair, pose: [10.0, 2.0, 1.57]}

A ROS map becomes a world of its raster only (no exact polygons).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import edt
import numpy as np
import numpy.typing as npt
import shapely
from shapely.affinity import affine_transform

from pushlog.errors import ConfigError
from pushlog.limits import MAP_CELLS, OBSTACLES

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]

DEFAULT_RESOLUTION = 0.02


def polygon_at(points: npt.ArrayLike, pose: npt.ArrayLike) -> shapely.Polygon:
    """Return a footprint polygon (K, 2) placed at a planar pose (x, y, θ)."""
    p = np.asarray(pose, dtype=np.float64)
    c, s = math.cos(p[2]), math.sin(p[2])
    poly = shapely.Polygon(np.asarray(points, dtype=np.float64))
    return affine_transform(poly, [c, -s, s, c, float(p[0]), float(p[1])])


@dataclass(frozen=True, slots=True)
class Grid:
    """A conservative occupancy raster and the distance field of its free cells.

    ``occupied[i, j]`` covers the cell whose lower-left corner is ``origin + (j, i) · res``;
    a cell is occupied if any obstacle touches it. ``dist[i, j]`` is the distance (m) from
    the cell's centre to the nearest occupied cell's centre. Outside the raster is occupied.
    """

    origin: tuple[float, float]
    resolution: float
    occupied: BoolArray
    dist: FloatArray

    @staticmethod
    def from_occupied(origin: tuple[float, float], resolution: float, occupied: BoolArray) -> Grid:
        """Build the distance field of an occupancy raster, with a wall around its border."""
        occ = occupied.copy()
        occ[0, :] = occ[-1, :] = True
        occ[:, 0] = occ[:, -1] = True
        # edt (seung-lab) instead of scipy.ndimage.distance_transform_edt: importing
        # scipy.ndimage costs 0.43 s, a third of a `pushlog plan` command. Its squared
        # distances are integers, exact in float32 up to 2²⁴ (4096 cells), so the field is
        # bit-identical to scipy's on every map that size (tests/test_planning.py checks).
        squared = edt.edtsq(~occ, black_border=False)
        dist = np.sqrt(np.asarray(squared, dtype=np.float64)) * resolution
        return Grid(origin, resolution, occ, dist)

    def cells(self, xy: FloatArray) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], BoolArray]:
        """Return row and column indices of points (..., 2) and whether they lie inside."""
        j = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.intp)
        i = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.intp)
        h, w = self.occupied.shape
        inside = (i >= 0) & (i < h) & (j >= 0) & (j < w)
        return np.clip(i, 0, h - 1), np.clip(j, 0, w - 1), inside

    def clearance(self, xy: FloatArray) -> FloatArray:
        """Return a lower bound of the distance (m) from points (..., 2) to any obstacle.

        The field holds centre-to-centre distances; a point and an obstacle each lie within
        half a cell diagonal of their cells' centres, so ``res·√2`` is subtracted. Points
        outside the raster get −1.
        """
        return self.field(xy) - self.resolution * math.sqrt(2.0)

    def field(self, xy: FloatArray) -> FloatArray:
        """Return the distance field at the cells of points (..., 2); 0 outside the raster.

        A point outside is clipped onto the border, whose cells are occupied (the walls),
        so it reads 0 without a separate inside test — the fast path of every check.
        """
        h, w = self.dist.shape
        j = ((xy[..., 0] - self.origin[0]) * (1.0 / self.resolution)).astype(np.intp)
        i = ((xy[..., 1] - self.origin[1]) * (1.0 / self.resolution)).astype(np.intp)
        np.clip(j, 0, w - 1, out=j)
        np.clip(i, 0, h - 1, out=i)
        out: FloatArray = self.dist.ravel()[i * w + j]
        return out


@dataclass(frozen=True, slots=True)
class World:
    """A planning world: size, exact obstacle polygons (if known) and the raster."""

    width: float
    height: float
    grid: Grid
    obstacles: tuple[shapely.Polygon, ...] = ()
    source: str = ""
    objects: tuple[dict[str, Any], ...] = field(default=())

    @property
    def dmax(self) -> float:
        """Return the largest distance possible in the map: its diagonal."""
        return math.hypot(self.width, self.height)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Return (xmin, ymin, xmax, ymax) of the map."""
        x0, y0 = self.grid.origin
        return (x0, y0, x0 + self.width, y0 + self.height)

    def clearance_of(self, outline: npt.ArrayLike, poses: npt.ArrayLike) -> float:
        """Return the smallest distance (m) from an outline at any of ``poses`` to an obstacle.

        Exact (shapely) for scene worlds, walls included; a raster world's lower bound from
        its distance field at the outline's vertices and edge points 2 cm apart. Negative
        or 0: the outline touches an obstacle at one of the poses.
        """
        ring = np.asarray(outline, dtype=np.float64)
        ps = np.atleast_2d(np.asarray(poses, dtype=np.float64))
        if self.obstacles:
            x0, y0, x1, y1 = self.bounds
            walls = shapely.box(x0, y0, x1, y1).exterior
            polys = [polygon_at(ring, p) for p in ps]
            hits = [min(walls.distance(q), *(q.distance(o) for o in self.obstacles)) for q in polys]
            return float(min(hits))
        closed = np.vstack([ring, ring[:1]])
        steps = np.hypot(*np.diff(closed, axis=0).T)
        pts = np.vstack(
            [
                a + (b - a) * t
                for a, b, d in zip(closed[:-1], closed[1:], steps, strict=True)
                for t in np.linspace(0.0, 1.0, max(2, math.ceil(d / 0.02)), endpoint=False)
            ]
        )
        c, s = np.cos(ps[:, 2]), np.sin(ps[:, 2])
        xs = ps[:, None, 0] + c[:, None] * pts[None, :, 0] - s[:, None] * pts[None, :, 1]
        ys = ps[:, None, 1] + s[:, None] * pts[None, :, 0] + c[:, None] * pts[None, :, 1]
        return float(self.grid.clearance(np.stack([xs, ys], axis=-1)).min())

    def exact_free(self, polygon: shapely.Polygon) -> bool:
        """Return whether a polygon is inside the map and clear of every obstacle (exact).

        Only for scene worlds (exact polygons); a raster world answers from its cells.
        """
        x0, y0, x1, y1 = self.bounds
        if not shapely.box(x0, y0, x1, y1).contains(polygon):
            return False
        return not any(polygon.intersects(o) for o in self.obstacles)


def _rasterize(polys: list[shapely.Polygon], width: float, height: float, res: float) -> BoolArray:
    w, h = math.ceil(width / res), math.ceil(height / res)
    occ = np.zeros((h, w), dtype=bool)
    half_diag = res * math.sqrt(2.0) / 2.0
    for poly in polys:
        # a cell touches the polygon if its centre is within half a diagonal of it; only the
        # cells under the polygon's bounds are tested (a window, not the whole grid)
        grown = poly.buffer(half_diag * 1.0001)
        x0, y0, x1, y1 = grown.bounds
        i0, i1 = max(0, math.floor(y0 / res - 0.5)), min(h, math.ceil(y1 / res + 0.5))
        j0, j1 = max(0, math.floor(x0 / res - 0.5)), min(w, math.ceil(x1 / res + 0.5))
        if i0 >= i1 or j0 >= j1:
            continue
        gx, gy = np.meshgrid((np.arange(j0, j1) + 0.5) * res, (np.arange(i0, i1) + 0.5) * res)
        occ[i0:i1, j0:j1] |= shapely.contains_xy(grown, gx, gy)
    return occ


def _num(path: Path, where: str, value: Any, n: int | None = None) -> list[float]:  # noqa: ANN401
    vals = value if isinstance(value, list) else [value]
    if any(isinstance(v, bool) for v in vals):  # YAML's true/false are not numbers here
        raise ConfigError(
            path, f"{where}: expected numbers, got {_short(value)}", "fix the scene file"
        )
    try:
        out = [float(v) for v in vals]
    except (TypeError, ValueError, OverflowError) as err:
        raise ConfigError(
            path, f"{where}: expected numbers, got {_short(value)}", "fix the scene file"
        ) from err
    if n is not None and len(out) != n:
        raise ConfigError(
            path, f"{where}: expected {n} numbers, got {_short(value)}", "fix the scene file"
        )
    if not all(math.isfinite(v) for v in out):
        raise ConfigError(
            path, f"{where}: non-finite value in {_short(value)}", "fix the scene file"
        )
    if not all(abs(v) <= MAX_COORDINATE_M for v in out):
        raise ConfigError(
            path,
            f"{where}: {_short(value)} is beyond ±{MAX_COORDINATE_M:g} m",
            "give metres in the scene's frame",
        )
    return out


MAX_COORDINATE_M = 1e6  # a scene is a building, not a continent


def _short(value: Any) -> str:  # noqa: ANN401
    text = repr(value)
    return text if len(text) <= 80 else text[:80] + " …"


def _obstacle(path: Path, k: int, item: Any) -> shapely.Polygon:  # noqa: ANN401
    where = f"obstacles[{k}]"
    if not isinstance(item, dict) or len(item) != 1:
        raise ConfigError(
            path,
            f"{where}: expected one of box/circle/polygon, got {_short(item)}",
            "see the scene format in the README",
        )
    kind, spec = next(iter(item.items()))
    if not isinstance(spec, dict):
        raise ConfigError(
            path, f"{where}.{kind}: expected a mapping, got {_short(spec)}", "fix the scene file"
        )
    if kind == "box":
        cx, cy = _num(path, f"{where}.box.center", spec.get("center"), 2)
        sx, sy = _num(path, f"{where}.box.size", spec.get("size"), 2)
        if sx <= 0 or sy <= 0:
            raise ConfigError(
                path, f"{where}.box.size: must be positive, got {_short(spec.get('size'))}",
                "give the box's width and depth in metres",
            )  # fmt: skip
        yaw = _num(path, f"{where}.box.yaw", spec.get("yaw", 0.0), 1)[0]
        corners = [(sx / 2, sy / 2), (-sx / 2, sy / 2), (-sx / 2, -sy / 2), (sx / 2, -sy / 2)]
        return polygon_at(corners, (cx, cy, yaw))
    if kind == "circle":
        cx, cy = _num(path, f"{where}.circle.center", spec.get("center"), 2)
        (r,) = _num(path, f"{where}.circle.radius", spec.get("radius"), 1)
        if r <= 0:
            raise ConfigError(
                path, f"{where}.circle.radius: must be positive, got {_short(spec.get('radius'))}",
                "give the radius in metres",
            )  # fmt: skip
        return shapely.Point(cx, cy).buffer(r, quad_segs=16)
    if kind == "polygon":
        pts = spec.get("points") if isinstance(spec, dict) else None
        if not isinstance(pts, list) or len(pts) < 3:
            raise ConfigError(
                path,
                f"{where}.polygon.points: need at least 3 points, got {_short(pts)}",
                "fix the scene file",
            )
        poly = shapely.Polygon([_num(path, f"{where}.polygon.points", p, 2) for p in pts])
        if not poly.is_valid:
            raise ConfigError(
                path,
                f"{where}.polygon: self-intersecting polygon {_short(pts)}",
                "list the points in order around it",
            )
        return poly
    raise ConfigError(
        path, f"{where}: unknown obstacle kind {_short(kind)}", "use box, circle or polygon"
    )


def scene_world(doc: Any, path: Path, resolution: float = DEFAULT_RESOLUTION) -> World:  # noqa: ANN401
    """Build a world from a parsed scene document."""
    from pushlog.models import OBJECTS  # noqa: PLC0415 - pure data

    if not isinstance(doc, dict) or "size" not in doc:
        raise ConfigError(
            path, "a scene needs 'size: [width, height]'", "see the scene format in the README"
        )
    width, height = _num(path, "size", doc["size"], 2)
    if width <= 0 or height <= 0:
        raise ConfigError(
            path, f"size must be positive, got {_short(doc['size'])}", "fix the scene file"
        )
    if not (math.isfinite(resolution) and resolution > 0):
        raise ConfigError(path, f"resolution {resolution} m", "use a positive resolution")
    MAP_CELLS.check(path, (width / resolution) * (height / resolution), "the scene's raster")
    items, placed = doc.get("obstacles") or [], doc.get("objects") or []
    for key, value in (("obstacles", items), ("objects", placed)):
        if not isinstance(value, list):
            raise ConfigError(
                path, f"{key}: expected a list, got {_short(value)}", "see the scene format"
            )
    OBSTACLES.check(path, len(items) + len(placed), "the number of obstacles")
    polys = [_obstacle(path, k, o) for k, o in enumerate(items)]
    objects = []
    for k, o in enumerate(placed):
        kind = o.get("type") if isinstance(o, dict) else None
        if not isinstance(kind, str) or kind not in OBJECTS:
            raise ConfigError(
                path, f"objects[{k}]: unknown type {_short(kind)}", f"use one of {sorted(OBJECTS)}"
            )
        pose = _num(path, f"objects[{k}].pose", o.get("pose"), 3)
        polys.append(polygon_at(OBJECTS[kind].footprint, pose))
        objects.append({"type": kind, "pose": pose})
    occ = _rasterize(polys, width, height, resolution)
    grid = Grid.from_occupied((0.0, 0.0), resolution, occ)
    return World(width, height, grid, tuple(polys), str(path), tuple(objects))
