"""Generated scenes: seeded families of rooms that nobody tuned the planner on.

A :class:`SceneSpec` (family, seed, size, density, parked objects) becomes a scene document
in the same form as a scene YAML file (``size``, ``obstacles``, ``objects``), so a generated
scene is planned in, simulated and written out exactly like a hand-made one. Families:

``office``
    rotated desks, round tables, pillars and shelves along the walls, parked chairs.
``ward``
    beds head-on to two walls with bedside cabinets, a nurses' station, a parked trolley.
``doorways``
    two parallel walls, each with one doorway 1.5–2.0 m wide, furniture in the rooms.
``corridor``
    a ring corridor 2.5–3.2 m wide around a central block, benches along its walls.

Free-standing furniture keeps at least :data:`MIN_GAP` from everything else, so that the
robot can push an object between any two pieces; the layout is drawn by rejection sampling
(shapely distances), identical for the same spec on any machine.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from scipy import ndimage

from pushlog.errors import ConfigError
from pushlog.planning.world import World, scene_world

FAMILIES = ("office", "ward", "doorways", "corridor")
MIN_GAP = 1.5  # metres between free-standing pieces: robot and object pass side by side
MAX_SIZE = 40.0  # metres: a generated scene's largest side (its raster stays below 16 MB)


@dataclass(frozen=True, slots=True)
class SceneSpec:
    """What to generate: a family, a seed, the room's size, how full, how many parked."""

    family: str
    seed: int = 0
    size: tuple[float, float] = (15.0, 15.0)
    density: float = 1.0
    parked: int = 2

    @property
    def name(self) -> str:
        """Return the scene's name, e.g. ``office-3``."""
        return f"{self.family}-{self.seed}"

    def check(self) -> SceneSpec:
        """Return the spec after checking its values.

        Raises:
            ConfigError: on an unknown family or a value out of range.
        """
        where = f"generated scene {self.name}"
        if self.family not in FAMILIES:
            raise ConfigError(
                where, f"unknown family {self.family!r}", f"use one of {', '.join(FAMILIES)}"
            )
        w, h = self.size
        if not (8.0 <= w <= MAX_SIZE and 8.0 <= h <= MAX_SIZE):
            raise ConfigError(
                where, f"size {list(self.size)} is out of range", f"give 8–{MAX_SIZE:.0f} m a side"
            )
        if not 0.0 <= self.density <= 3.0:
            raise ConfigError(where, f"density {self.density} is out of range", "give 0–3")
        if not 0 <= self.parked <= 10:
            raise ConfigError(where, f"parked {self.parked} is out of range", "give 0–10")
        if self.seed < 0:
            raise ConfigError(where, f"seed {self.seed} is negative", "give a seed ≥ 0")
        return self


def spec_from(doc: Any, where: str) -> SceneSpec:  # noqa: ANN401 - a parsed YAML mapping
    """Return the spec of a suite entry ``{generate: office, seed: 3, density: 1.0, …}``.

    Raises:
        ConfigError: on a malformed entry.
    """
    if not isinstance(doc, dict) or not isinstance(doc.get("generate"), str):
        raise ConfigError(
            where,
            f"a generated scene needs 'generate: FAMILY', got {doc!r:.80}",
            f"e.g. {{generate: office, seed: 3}} with a family of {', '.join(FAMILIES)}",
        )
    unknown = set(doc) - {"generate", "seed", "size", "density", "parked"}
    if unknown:
        raise ConfigError(
            where, f"unknown keys {sorted(unknown)}", "use generate, seed, size, density, parked"
        )
    try:
        size = doc.get("size", [15.0, 15.0])
        spec = SceneSpec(
            family=doc["generate"],
            seed=int(doc.get("seed", 0)),
            size=(float(size[0]), float(size[1])),
            density=float(doc.get("density", 1.0)),
            parked=int(doc.get("parked", 2)),
        )
    except (TypeError, ValueError, IndexError, KeyError, OverflowError) as err:
        raise ConfigError(where, f"malformed generated scene {doc!r:.80} ({err})", "") from err
    return spec.check()


def _box(cx: float, cy: float, sx: float, sy: float, yaw: float = 0.0) -> dict[str, Any]:
    return {
        "box": {
            "center": [round(cx, 3), round(cy, 3)],
            "size": [round(sx, 3), round(sy, 3)],
            "yaw": yaw,
        }
    }


def _circle(cx: float, cy: float, r: float) -> dict[str, Any]:
    return {"circle": {"center": [round(cx, 3), round(cy, 3)], "radius": r}}


def _shape(item: dict[str, Any]) -> shapely.Polygon:
    if "circle" in item:
        c = item["circle"]
        disc: shapely.Polygon = shapely.Point(c["center"]).buffer(c["radius"], quad_segs=8)
        return disc
    b = item["box"]
    (cx, cy), (sx, sy), yaw = b["center"], b["size"], b["yaw"]
    corners = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    return shapely.Polygon(corners @ rot.T + [cx, cy])


class _Layout:
    """Obstacles placed so far, and rejection sampling of the next free-standing piece."""

    def __init__(self, spec: SceneSpec) -> None:
        self.spec = spec
        self.rng = np.random.default_rng([spec.seed, FAMILIES.index(spec.family), 7919])
        self.items: list[dict[str, Any]] = []
        self.shapes: list[shapely.Polygon] = []
        self.objects: list[dict[str, Any]] = []
        w, h = spec.size
        self.room = shapely.box(0.0, 0.0, w, h)

    def fixed(self, item: dict[str, Any]) -> None:
        """Add a piece where it is (walls, pieces against a wall)."""
        self.items.append(item)
        self.shapes.append(_shape(item))

    def clear(self, shape: shapely.Polygon, gap: float, from_walls: float) -> bool:
        inner = self.room.buffer(-from_walls)
        if not inner.contains(shape):
            return False
        return all(shape.distance(s) >= gap for s in self.shapes)

    def place(self, draw: Callable[[], dict[str, Any]], n: int, gap: float = MIN_GAP) -> None:
        """Add up to ``n`` pieces drawn by ``draw``, each ``gap`` from the others."""
        for _ in range(n):
            for _ in range(200):
                item = draw()
                shape = _shape(item)
                if self.clear(shape, gap, gap):
                    self.fixed(item)
                    break

    def park(self, kind: str, n: int) -> None:
        """Park ``n`` objects of ``kind`` (obstacles to the planner) 1 m from everything."""
        from pushlog.models import OBJECTS  # noqa: PLC0415 - pure data

        fp = np.asarray(OBJECTS[kind].footprint, dtype=np.float64)
        w, h = self.spec.size
        for _ in range(n):
            for _ in range(200):
                pose = [
                    float(self.rng.uniform(1.0, w - 1.0)),
                    float(self.rng.uniform(1.0, h - 1.0)),
                    float(self.rng.uniform(-math.pi, math.pi)),
                ]
                c, s = math.cos(pose[2]), math.sin(pose[2])
                shape = shapely.Polygon(fp @ np.array([[c, s], [-s, c]]) + pose[:2])
                if self.clear(shape, 1.0, 0.5):
                    self.shapes.append(shape)
                    self.objects.append({"type": kind, "pose": [round(v, 3) for v in pose]})
                    break

    def count(self, base: float) -> int:
        return round(base * self.spec.density)

    def doc(self) -> dict[str, Any]:
        return {
            "size": list(self.spec.size),
            "obstacles": self.items,
            "objects": self.objects,
            "generated": {
                "family": self.spec.family,
                "seed": self.spec.seed,
                "density": self.spec.density,
                "parked": self.spec.parked,
            },
        }


def _against(
    side: int, along: float, length: float, depth: float, size: tuple[float, float]
) -> dict[str, Any]:
    """Return a box flush against outer wall ``side`` (0 bottom, 1 top, 2 left, 3 right)."""
    w, h = size
    return (
        _box(along, depth / 2, length, depth),
        _box(along, h - depth / 2, length, depth),
        _box(depth / 2, along, depth, length),
        _box(w - depth / 2, along, depth, length),
    )[side]


def _rotated_box(
    rng: np.random.Generator,
    size: tuple[float, float],
    sides: tuple[tuple[float, float], tuple[float, float]],
    yaw: float,
) -> dict[str, Any]:
    """Return a box drawn uniformly 1 m inside the room, its sides and yaw (±) in ranges."""
    w, h = size
    return _box(
        float(rng.uniform(1.0, w - 1.0)),
        float(rng.uniform(1.0, h - 1.0)),
        float(rng.uniform(*sides[0])),
        float(rng.uniform(*sides[1])),
        round(float(rng.uniform(-yaw, yaw)), 3),
    )


def _against_walls(lay: _Layout, n: int, depth: float, lengths: tuple[float, float]) -> None:
    """Shelves or benches flush against the outer walls, ``MIN_GAP`` from other pieces."""
    w, h = lay.spec.size
    rng = lay.rng
    for _ in range(n):
        for _ in range(200):
            side = int(rng.integers(4))
            length = float(rng.uniform(*lengths))
            along = float(rng.uniform(length / 2 + 0.5, (w if side < 2 else h) - length / 2 - 0.5))
            item = _against(side, along, length, depth, (w, h))
            if lay.clear(_shape(item).buffer(-1e-6), MIN_GAP, 0.0):
                lay.fixed(item)
                break


def _office(lay: _Layout) -> None:
    w, h = lay.spec.size
    rng = lay.rng
    _against_walls(lay, lay.count(2), 0.6, (1.5, 3.0))

    def desk() -> dict[str, Any]:
        return _rotated_box(rng, (w, h), ((1.4, 2.0), (0.7, 0.9)), math.pi / 2)

    def table() -> dict[str, Any]:
        return _circle(
            float(rng.uniform(1.0, w - 1.0)),
            float(rng.uniform(1.0, h - 1.0)),
            round(float(rng.uniform(0.4, 0.6)), 3),
        )

    def pillar() -> dict[str, Any]:
        return _circle(float(rng.uniform(2.0, w - 2.0)), float(rng.uniform(2.0, h - 2.0)), 0.25)

    lay.place(desk, lay.count(8))
    lay.place(table, lay.count(3))
    lay.place(pillar, lay.count(1))
    lay.park("chair", lay.spec.parked)


def _ward(lay: _Layout) -> None:
    w, h = lay.spec.size
    rng = lay.rng
    bed_l, bed_w = 2.1, 1.0
    for y_wall, sign in ((0.0, 1.0), (h, -1.0)):
        x = float(rng.uniform(0.8, 1.6))
        while x + bed_w < w - 0.5:
            if rng.uniform() < min(1.0, 0.8 * lay.spec.density):
                lay.fixed(_box(x + bed_w / 2, y_wall + sign * bed_l / 2, bed_w, bed_l))
                if rng.uniform() < 0.7 and x + bed_w + 0.5 < w - 0.5:  # a bedside cabinet
                    lay.fixed(_box(x + bed_w + 0.3, y_wall + sign * 0.25, 0.45, 0.45))
            x += float(rng.uniform(2.4, 3.0))

    def station() -> dict[str, Any]:
        yaw = 0.0 if rng.uniform() < 0.5 else round(math.pi / 2, 3)
        return _box(float(rng.uniform(3, w - 3)), float(rng.uniform(5, h - 5)), 3.0, 0.8, yaw)

    def chair_pair() -> dict[str, Any]:
        return _box(float(rng.uniform(2, w - 2)), float(rng.uniform(4, h - 4)), 1.2, 0.5)

    lay.place(station, 1)
    lay.place(chair_pair, lay.count(2))
    lay.park("trolley", max(0, lay.spec.parked - 1))
    lay.park("cart", min(1, lay.spec.parked))


def _doorways(lay: _Layout) -> None:
    w, h = lay.spec.size
    rng = lay.rng
    vertical = bool(rng.uniform() < 0.5)
    span, across = (h, w) if vertical else (w, h)
    for frac in (1 / 3, 2 / 3):
        at = across * frac + float(rng.uniform(-0.6, 0.6))
        door = float(rng.uniform(1.5, 2.0))
        lo = float(rng.uniform(1.0, span - 1.0 - door))
        for a, b in ((0.0, lo), (lo + door, span)):
            mid, length = (a + b) / 2, b - a
            lay.fixed(_box(at, mid, 0.2, length) if vertical else _box(mid, at, length, 0.2))

    def furniture() -> dict[str, Any]:
        return _rotated_box(rng, (w, h), ((0.8, 1.8), (0.5, 1.0)), 0.4)

    lay.place(furniture, lay.count(4))
    lay.park("chair", lay.spec.parked)


def _corridor(lay: _Layout) -> None:
    w, h = lay.spec.size
    rng = lay.rng
    width = float(rng.uniform(2.5, 3.2))
    lay.fixed(_box(w / 2, h / 2, w - 2 * width, h - 2 * width))
    n = lay.count(4)
    for _ in range(n):
        for _ in range(200):
            side = int(rng.integers(4))
            length = float(rng.uniform(1.0, 2.0))
            along = float(
                rng.uniform(width + length / 2, (w if side < 2 else h) - width - length / 2)
            )
            d = 0.5
            item = _against(side, along, length, d, (w, h))
            others = lay.shapes[1:]  # the central block is the corridor's other wall
            if all(_shape(item).distance(s) >= MIN_GAP for s in others):
                lay.fixed(item)
                break
    lay.park("chair", min(1, lay.spec.parked))


_FAMILY: dict[str, Callable[[_Layout], None]] = {
    "office": _office,
    "ward": _ward,
    "doorways": _doorways,
    "corridor": _corridor,
}


def generate(spec: SceneSpec) -> dict[str, Any]:
    """Return the scene document of ``spec`` (the form of a scene YAML file)."""
    lay = _Layout(spec.check())
    _FAMILY[spec.family](lay)
    return lay.doc()


def generated_world(spec: SceneSpec) -> World:
    """Return the planning world of a generated scene (its source: ``generated:NAME``)."""
    return scene_world(generate(spec), Path(f"generated:{spec.name}"))


def connected(world: World, a: npt.ArrayLike, b: npt.ArrayLike, radius: float) -> bool:
    """Return whether a disc of ``radius`` can move from ``a`` to ``b`` through free space.

    A necessary condition for pushing an object from one to the other (its footprint's
    circumradius); a bench draws only such tasks.
    """
    free = world.grid.dist > radius
    labels, _ = ndimage.label(free)
    i, j, inside = world.grid.cells(np.array([np.asarray(a)[:2], np.asarray(b)[:2]]))
    la, lb = labels[i, j]
    return bool(inside.all()) and bool(la) and bool(la == lb)
