"""Footprint sampling, judged by exact geometry (shapely) and a brute-force cover radius.

The collision check rests on three numbers of a footprint: its circumradius (the one-lookup
test in open space), its sample points (inside the outline, the outline's own points first)
and their cover radius (how far a point of the footprint can be from its nearest sample).
Each is computed here without the code under test.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from pushlog.planning.collision import Checker, Footprint, inflated
from pushlog.planning.world import World, polygon_at, scene_world

OUTLINES: dict[str, list[list[float]]] = {
    "rectangle": [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]],
    # a sharp tip between two outline samples: the farthest point is a vertex no sample hits
    "kite": [[0.0, -0.2], [0.5, -0.013], [0.0, 0.2], [-0.2, 0.0]],
    "concave L": [[0, 0], [0.5, 0], [0.5, 0.15], [0.15, 0.15], [0.15, 0.45], [0, 0.45]],
    "triangle": [[-0.25, -0.2], [0.31, 0.02], [-0.2, 0.27]],
    "hexagon": [
        [0.28 * math.cos(a + 0.2), 0.28 * math.sin(a + 0.2)]
        for a in np.linspace(0, 2 * math.pi, 6, endpoint=False)
    ],
}


def _dense(poly: shapely.Polygon, step: float = 0.002) -> np.ndarray:
    """Points of the footprint, 2 mm apart inside and along the outline (the oracle's)."""
    x0, y0, x1, y1 = poly.bounds
    g = np.mgrid[x0:x1:step, y0:y1:step].reshape(2, -1).T
    inside = g[shapely.contains_xy(poly, g[:, 0], g[:, 1])]
    ring = poly.exterior
    edge = [ring.interpolate(d).coords[0] for d in np.arange(0, ring.length, step / 2)]
    vertices = np.asarray(ring.coords)
    return np.vstack([inside, np.asarray(edge), vertices])


@pytest.mark.parametrize("name", list(OUTLINES))
def test_the_circumradius_reaches_every_point_of_the_outline(name: str) -> None:
    outline = np.asarray(OUTLINES[name], dtype=float)
    fp = Footprint.sample(outline)
    farthest = float(np.hypot(outline[:, 0], outline[:, 1]).max())  # a polygon's: a vertex
    assert fp.radius == pytest.approx(farthest, abs=1e-12)


@pytest.mark.parametrize("name", list(OUTLINES))
@pytest.mark.parametrize("spacing", [0.04, 0.025])
def test_the_sample_points_lie_on_and_in_the_outline_spaced_as_asked(
    name: str, spacing: float
) -> None:
    outline = np.asarray(OUTLINES[name], dtype=float)
    poly = shapely.Polygon(outline)
    fp = Footprint.sample(outline, spacing)
    ring = poly.exterior
    boundary, interior = fp.points[: fp.n_boundary], fp.points[fp.n_boundary :]
    # the outline's points first: on the outline, evenly spaced along it, starting at a vertex
    assert fp.n_boundary == max(4, math.ceil(ring.length / spacing))
    on = np.array([ring.distance(shapely.Point(p)) for p in boundary])
    assert on.max() < 1e-9
    along = np.array([ring.project(shapely.Point(p)) for p in boundary])
    assert along[0] == pytest.approx(0.0, abs=1e-12)
    assert np.diff(along) == pytest.approx(ring.length / fp.n_boundary, rel=1e-6)
    # then a grid of interior points, ``spacing`` apart, all strictly inside
    assert interior.size > 0
    assert shapely.contains_xy(poly, interior[:, 0], interior[:, 1]).all()
    x0, y0 = poly.bounds[:2]
    steps = (interior - [x0, y0]) / spacing
    assert np.abs(steps - np.round(steps)).max() < 1e-6  # on the grid anchored at the bounds
    # and every grid point inside the outline is there (none left out at the far edges)
    gx, gy = np.meshgrid(
        np.arange(x0, poly.bounds[2] + spacing, spacing),
        np.arange(y0, poly.bounds[3] + spacing, spacing),
    )
    assert len(interior) == int(shapely.contains_xy(poly, gx, gy).sum())


@pytest.mark.parametrize("name", list(OUTLINES))
def test_the_cover_radius_bounds_the_distance_to_the_nearest_sample_and_is_tight(
    name: str,
) -> None:
    outline = np.asarray(OUTLINES[name], dtype=float)
    poly = shapely.Polygon(outline)
    fp = Footprint.sample(outline)
    dense = _dense(poly)
    d2 = ((dense[:, None, :] - fp.points[None, :, :]) ** 2).sum(axis=2)
    true_cover = float(np.sqrt(d2.min(axis=1).max()))
    assert fp.cover >= true_cover  # conservative: no footprint point is farther
    assert fp.cover <= true_cover + 0.008  # and not padded beyond the fine grid's step


def test_an_invalid_outline_is_refused() -> None:
    with pytest.raises(ValueError, match="not a valid polygon"):
        Footprint.sample([[0, 0], [1, 1], [1, 0], [0, 1]])  # a bow tie
    with pytest.raises(ValueError, match="not a valid polygon"):
        Footprint.sample([[0, 0], [1, 0], [2, 0]])  # no area


def test_a_cached_footprint_is_the_sampled_one() -> None:
    outline = OUTLINES["kite"]
    a, b = Footprint.of(outline), Footprint.sample(outline)
    assert a.radius == b.radius and a.cover == b.cover and a.n_boundary == b.n_boundary
    assert np.array_equal(a.points, b.points)
    assert Footprint.of(outline) is a  # the cache
    assert Footprint.of(outline, 0.03).n_boundary != a.n_boundary  # keyed by spacing too
    ints = [[0, 0], [1, 0], [1, 1], [0, 1]]  # integers: cached by their float64 bytes
    assert Footprint.of(ints).radius == pytest.approx(math.sqrt(2.0))
    assert np.array_equal(Footprint.of(ints).points, Footprint.sample(ints).points)


def test_inflated_grows_by_the_distance_with_square_corners() -> None:
    grown = shapely.Polygon(inflated(OUTLINES["rectangle"], 0.1))
    assert grown.symmetric_difference(shapely.box(-0.4, -0.3, 0.4, 0.3)).area < 1e-12


def _world_with_box() -> World:
    doc = {"size": [10.0, 10.0], "obstacles": [{"box": {"center": [5.0, 5.0], "size": [1, 1]}}]}
    return scene_world(doc, Path("test-scene"))


def test_a_sharp_tip_touching_an_obstacle_is_refused_on_both_paths() -> None:
    """The kite's tip swept towards a wall, in 1 mm steps: every pose whose footprint touches
    the box (shapely) is refused — the circumradius test must not wave the tip through."""
    world = _world_with_box()
    outline = np.asarray(OUTLINES["kite"], dtype=float)
    fp = Footprint.sample(outline)
    box = world.obstacles[0]
    tip = math.atan2(outline[1, 1], outline[1, 0])
    gap = np.arange(-0.01, 0.3, 0.001)
    rng = np.random.default_rng(4)
    rows = []
    for y in rng.uniform(4.6, 5.4, 40):
        # the tip points at the box's left face (x = 4.5) from the left
        x = 4.5 - float(np.hypot(*outline[1])) - gap
        rows.append(np.column_stack([x, np.full(gap.size, y), np.full(gap.size, -tip)]))
    poses = np.vstack(rows)
    exact = np.array([polygon_at(outline, p).distance(box) for p in poses])
    checker = Checker(world.grid)
    for free in (checker.free(fp, poses), checker.free_numpy(fp, poses)):
        assert not free[exact <= 0].any(), "a pose whose tip touches the box was reported free"
        assert free[exact > 0.2].all()


def test_a_self_crossing_outline_with_area_is_refused() -> None:
    crossing = [[0, 0], [4, 0], [4, 4], [2, -2], [0, 4]]  # an edge crosses another
    assert shapely.Polygon(crossing).area > 0 and not shapely.Polygon(crossing).is_valid
    with pytest.raises(ValueError, match=r"not a valid polygon: \[\[0, 0\], \[4, 0\]"):
        Footprint.sample(crossing)


def test_a_tiny_outline_still_has_four_outline_points_and_keeps_its_outline() -> None:
    tiny = [[0, 0], [1, 0], [1, 1], [0, 1]]  # integers, 1 m: the outline is kept as floats
    fp = Footprint.sample([[x * 0.02, y * 0.02] for x, y in tiny])
    assert fp.n_boundary == 4  # ceil(0.08 / 0.04) = 2, and never fewer than 4
    big = Footprint.sample(tiny)
    assert big.outline.dtype == np.float64
    assert np.array_equal(big.outline, np.array(tiny, dtype=float))


def test_the_farthest_point_is_the_directed_hausdorff_distance_of_scipy() -> None:
    """The cover radius's kernel against scipy's k-d tree (nearest sample of each dense
    point, the largest of those): the farthest point anywhere among the dense ones, first,
    last or between, and random clouds where the kernel's early stop is taken often."""
    from scipy.spatial import cKDTree

    from pushlog.planning.kernels import farthest_from

    points = np.zeros((1, 2))
    for far in (0, 2047, 4999):
        dense = np.full((5000, 2), 0.1)
        dense[far] = [3.0, 4.0]
        assert farthest_from(dense, points) == pytest.approx(5.0), far
    rng = np.random.default_rng(3)
    for n, m in ((3000, 40), (20000, 300), (500, 500)):
        dense, pts = rng.uniform(-1, 1, (n, 2)), rng.uniform(-1, 1, (m, 2))
        expected = float(cKDTree(pts).query(dense)[0].max())
        assert farthest_from(dense, pts) == pytest.approx(expected, rel=1e-12)


def test_the_check_keeps_the_shape_of_the_poses_and_the_map_origin(tmp_path: Path) -> None:
    """Poses (2, 40, 3) give answers (2, 40), equal on both paths and to exact geometry, on a
    ROS map whose origin is (1.5, -2.0): x and y of the origin must not be swapped."""
    from PIL import Image

    from pushlog.io.maps import load_world

    img = np.full((120, 100), 254, dtype=np.uint8)  # 5 m × 6 m at 5 cm, free
    img[40:60, 30:50] = 0  # an occupied block
    Image.fromarray(img).save(tmp_path / "m.pgm")
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [1.5, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    world = load_world(tmp_path / "m.yaml")
    outline = np.asarray(OUTLINES["rectangle"], dtype=float)
    fp = Footprint.sample(outline)
    rng = np.random.default_rng(2)
    poses = np.stack(
        [rng.uniform(2.2, 4.8, (2, 40)), rng.uniform(0.2, 2.8, (2, 40)),
         rng.uniform(-np.pi, np.pi, (2, 40))], axis=-1,
    )  # fmt: skip
    checker = Checker(world.grid)
    fast, slow = checker.free(fp, poses), checker.free_numpy(fp, poses)
    assert fast.shape == slow.shape == (2, 40)
    assert np.array_equal(fast, slow)
    # the block in the world: columns 30-49 from x0 = 1.5, image rows 40-59 from the top
    block = shapely.box(1.5 + 30 * 0.05, -2.0 + 60 * 0.05, 1.5 + 50 * 0.05, -2.0 + 80 * 0.05)
    exact = np.array([[polygon_at(outline, p).distance(block) > 0 for p in row] for row in poses])
    assert not (fast & ~exact).any()  # never free where it collides
    assert (fast & exact).sum() >= 0.6 * exact.sum() and (~exact).sum() > 5
