"""Parametric models of the robot and the passive objects, written out as URDF.

The objects are the paper's three: an office chair (five casters on a star base), a
food-tray cart and a serving trolley (four casters each). Each caster is a swivel joint
(vertical axis) carrying a fork, and a wheel joint (horizontal axis) whose axle trails the
swivel axis, so that the wheel turns to follow the motion as a real caster does. Wheels are
spheres: cylinder wheels in pybullet lose contact and stop coasting.

The URDF text is generated here (one element per line: pybullet's URDF reader fails on
very long lines) and written by ``datasets/make_objects.py`` into ``datasets/objects/``;
the simulator writes the same text to a temporary file, so it never depends on the
repository layout at run time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final


@dataclass(frozen=True, slots=True)
class Box:
    """A box part: size (x, y, z) metres, centre (x, y, z) in the object frame, mass kg."""

    size: tuple[float, float, float]
    center: tuple[float, float, float]
    mass: float
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0)
    yaw: float = 0.0


@dataclass(frozen=True, slots=True)
class Caster:
    """A caster: swivel axis position (x, y) and height, trail, wheel radius."""

    x: float
    y: float
    swivel_height: float
    trail: float = 0.035
    wheel_radius: float = 0.025


@dataclass(frozen=True, slots=True)
class Tag:
    """A fiducial on an object: its id, centre (m) in the object frame, outward normal's yaw.

    The tag frame: z along the outward normal, y up, x to the right of a viewer facing it.
    """

    id: int
    x: float
    y: float
    z: float
    yaw: float
    size: float = 0.1

    def axes(self) -> tuple[tuple[float, float, float], ...]:
        """Return the tag frame's rotation in the object frame (3 × 3, columns x, y, z)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return ((-s, 0.0, c), (c, 0.0, s), (0.0, 1.0, 0.0))


@dataclass(frozen=True, slots=True)
class ObjectModel:
    """A passive object on casters: rigid parts, casters, 2D footprint, keyframe step, tags."""

    name: str
    parts: tuple[Box, ...]
    casters: tuple[Caster, ...]
    footprint: tuple[tuple[float, float], ...]
    keyframe_every: int
    description: str = ""
    tags: tuple[Tag, ...] = ()

    def mirror_symmetric(self) -> bool:
        """Return whether parts, casters and footprint are symmetric about the object's x axis.

        Then a push mirrored across that axis has the mirrored outcome (in distribution):
        what ``record --mirror`` relies on. The fiducial tags do not move the object and
        are not compared.
        """

        def part(b: Box, sign: float) -> tuple[float, ...]:
            c, yaw = b.center, (sign * b.yaw) % math.pi  # a box turned by π is the same box
            return tuple(round(v, 4) for v in (*b.size, c[0], sign * c[1], c[2], b.mass, yaw))

        def caster(c: Caster, sign: float) -> tuple[float, ...]:
            return tuple(
                round(v, 4) for v in (c.x, sign * c.y, c.swivel_height, c.trail, c.wheel_radius)
            )

        import shapely  # noqa: PLC0415 - only `record --mirror` asks; the CLI starts without it

        outline = shapely.Polygon(self.footprint)
        mirrored = shapely.Polygon([(x, -y) for x, y in self.footprint])
        return (
            sorted(part(b, 1.0) for b in self.parts) == sorted(part(b, -1.0) for b in self.parts)
            and sorted(caster(c, 1.0) for c in self.casters)
            == sorted(caster(c, -1.0) for c in self.casters)
            and float(outline.symmetric_difference(mirrored).area) < 1e-9
        )

    def outline_between(self, z_lo: float, z_hi: float) -> tuple[tuple[float, float], ...]:
        """Return the convex outline (x, y) of the parts reaching into heights z_lo..z_hi.

        What a robot whose body spans those heights can touch: for the chair the seat, not
        the star base below the robot's bumper. Falls back to the footprint if no part does.
        """
        corners: list[tuple[float, float]] = []
        for part in self.parts:
            if part.center[2] + part.size[2] / 2 < z_lo or part.center[2] - part.size[2] / 2 > z_hi:
                continue
            hx, hy = part.size[0] / 2, part.size[1] / 2
            c, s = math.cos(part.yaw), math.sin(part.yaw)
            for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
                x, y = sx * hx, sy * hy
                corners.append((part.center[0] + c * x - s * y, part.center[1] + s * x + c * y))
        if len(corners) < 3:
            return self.footprint
        import shapely  # noqa: PLC0415 - here only: the CLI imports the models to start

        hull = shapely.MultiPoint(corners).convex_hull
        if not isinstance(hull, shapely.Polygon):  # the parts' corners are all on a line
            return self.footprint
        ring = shapely.geometry.polygon.orient(hull).exterior.coords  # counter-clockwise
        return tuple((round(x, 4), round(y, 4)) for x, y in list(ring)[:-1])

    @property
    def mass(self) -> float:
        """Return the total mass in kg (parts, forks and wheels)."""
        return sum(p.mass for p in self.parts) + len(self.casters) * (FORK_MASS + WHEEL_MASS)


FORK_MASS: Final = 0.15
WHEEL_MASS: Final = 0.2


def _star(n: int, radius: float, height: float, trail: float, wheel: float) -> tuple[Caster, ...]:
    return tuple(
        Caster(
            round(radius * math.cos(2 * math.pi * k / n), 4),
            round(radius * math.sin(2 * math.pi * k / n), 4),
            height,
            trail,
            wheel,
        )
        for k in range(n)
    )


def _rect(hx: float, hy: float, height: float, trail: float, wheel: float) -> tuple[Caster, ...]:
    return tuple(Caster(sx * hx, sy * hy, height, trail, wheel) for sx in (1, -1) for sy in (1, -1))


def _polygon(n: int, radius: float) -> tuple[tuple[float, float], ...]:
    return tuple(
        (
            round(radius * math.cos(2 * math.pi * k / n), 4),
            round(radius * math.sin(2 * math.pi * k / n), 4),
        )
        for k in range(n)
    )


def _box_outline(hx: float, hy: float) -> tuple[tuple[float, float], ...]:
    return ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))


WHEEL_Z: Final = 0.025  # wheel radius: the wheels' centres are this high when at rest

CHAIR: Final = ObjectModel(
    name="chair",
    description="office chair: five casters on a star base, seat and backrest",
    parts=(
        *(  # star base: five legs from the column to the casters
            Box(
                (0.30, 0.05, 0.03),
                (
                    round(0.15 * math.cos(2 * math.pi * k / 5), 4),
                    round(0.15 * math.sin(2 * math.pi * k / 5), 4),
                    0.095,
                ),
                1.0,
                (0.15, 0.15, 0.15, 1.0),
                round(2 * math.pi * k / 5, 6),
            )
            for k in range(5)
        ),
        Box((0.06, 0.06, 0.3), (0.0, 0.0, 0.26), 1.5, (0.3, 0.3, 0.3, 1.0)),  # gas column
        Box((0.46, 0.46, 0.08), (0.0, 0.0, 0.45), 3.0, (0.7, 0.1, 0.1, 1.0)),  # seat
        Box((0.06, 0.42, 0.45), (-0.21, 0.0, 0.72), 2.0, (0.7, 0.1, 0.1, 1.0)),  # backrest
    ),
    casters=_star(5, 0.30, 0.08, 0.035, 0.025),
    footprint=_polygon(5, 0.36),
    keyframe_every=10,
    tags=(
        Tag(0, 0.23, 0.0, 0.45, 0.0),
        Tag(1, 0.0, 0.23, 0.45, math.pi / 2),
        Tag(2, 0.0, -0.23, 0.45, -math.pi / 2),
        Tag(3, -0.24, 0.0, 0.72, math.pi),
    ),
)

CART: Final = ObjectModel(
    name="cart",
    description="food-tray cart: tall, four casters, narrow base",
    parts=(
        Box((0.50, 0.40, 0.04), (0.0, 0.0, 0.10), 4.0, (0.6, 0.6, 0.65, 1.0)),  # bottom frame
        Box((0.50, 0.40, 0.9), (0.0, 0.0, 0.60), 10.0, (0.75, 0.75, 0.8, 1.0)),  # cabinet
    ),
    casters=_rect(0.2, 0.15, 0.08, 0.03, 0.03),
    footprint=_box_outline(0.27, 0.22),
    keyframe_every=8,
    tags=(
        Tag(10, 0.25, 0.0, 0.6, 0.0),
        Tag(11, 0.0, 0.2, 0.6, math.pi / 2),
        Tag(12, -0.25, 0.0, 0.6, math.pi),
        Tag(13, 0.0, -0.2, 0.6, -math.pi / 2),
    ),
)

TROLLEY: Final = ObjectModel(
    name="trolley",
    description="serving trolley: two shelves on posts, four casters",
    parts=(
        Box((0.80, 0.50, 0.03), (0.0, 0.0, 0.12), 3.0, (0.5, 0.35, 0.2, 1.0)),  # low shelf
        Box((0.80, 0.50, 0.03), (0.0, 0.0, 0.75), 3.0, (0.5, 0.35, 0.2, 1.0)),  # top shelf
        Box((0.03, 0.03, 0.63), (0.385, 0.235, 0.435), 0.5),
        Box((0.03, 0.03, 0.63), (-0.385, 0.235, 0.435), 0.5),
        Box((0.03, 0.03, 0.63), (0.385, -0.235, 0.435), 0.5),
        Box((0.03, 0.03, 0.63), (-0.385, -0.235, 0.435), 0.5),
    ),
    casters=_rect(0.35, 0.2, 0.09, 0.03, 0.03),
    footprint=_box_outline(0.42, 0.27),
    keyframe_every=10,
    tags=(
        Tag(20, 0.4, 0.0, 0.7, 0.0),
        Tag(21, 0.0, 0.25, 0.7, math.pi / 2),
        Tag(22, -0.4, 0.0, 0.7, math.pi),
        Tag(23, 0.0, -0.25, 0.7, -math.pi / 2),
    ),
)

OBJECTS: Final = {m.name: m for m in (CHAIR, CART, TROLLEY)}


@dataclass(frozen=True, slots=True)
class Floor:
    """A floor: tyre–floor friction and the casters' rolling-resistance coefficient."""

    name: str
    lateral_friction: float
    crr: float


FLOORS: Final = {
    "hard": Floor("hard", lateral_friction=0.9, crr=0.015),
    "carpet": Floor("carpet", lateral_friction=1.0, crr=0.05),
}


@dataclass(frozen=True, slots=True)
class RobotModel:
    """The CoBot-like omnidirectional base with a basket sticking out in front."""

    radius: float = 0.25
    body_height: float = 0.7
    body_bottom: float = 0.15
    mass: float = 40.0
    basket: Box = field(
        default_factory=lambda: Box(
            (0.16, 0.42, 0.22), (0.31, 0.0, 0.46), 2.0, (0.9, 0.8, 0.2, 1.0)
        )
    )
    max_force: float = 400.0  # N, per planar axis: the drive's force limit
    max_torque: float = 80.0  # N·m about z
    # the camera on its mast (camera_link in base_link), looking forward and down
    camera_xyz: tuple[float, float, float] = (0.05, 0.0, 0.9)
    camera_pitch_deg: float = 30.0
    camera_fov_deg: tuple[float, float] = (87.0, 58.0)  # horizontal, vertical (a D455)
    camera_range: tuple[float, float] = (0.3, 3.5)  # m: tags are detected in between

    @property
    def footprint(self) -> tuple[tuple[float, float], ...]:
        """Return the 2D outline: the body circle (16-gon) and the basket in front."""
        hx = self.basket.center[0] + self.basket.size[0] / 2
        hy = self.basket.size[1] / 2
        circle = [
            (self.radius * math.cos(a), self.radius * math.sin(a))
            for a in (2 * math.pi * k / 16 for k in range(16))
        ]
        # the basket's front corners bulge the outline forward
        pts = [p for p in circle if p[0] < 0.0 or abs(p[1]) > hy]
        pts += [(hx, -hy), (hx, hy)]
        pts.sort(key=lambda p: math.atan2(p[1], p[0]))
        return tuple((round(x, 4), round(y, 4)) for x, y in pts)

    @property
    def heights(self) -> tuple[float, float]:
        """Return the lowest and highest z of the body and the basket (what can touch)."""
        b = self.basket
        top = max(self.body_bottom + self.body_height, b.center[2] + b.size[2] / 2)
        return (min(self.body_bottom, b.center[2] - b.size[2] / 2), top)

    @property
    def front(self) -> float:
        """Return the x of the basket's front face in base_link."""
        return self.basket.center[0] + self.basket.size[0] / 2


ROBOT: Final = RobotModel()


# ----------------------------------------------------------------------------------------
# URDF text


def _inertia_box(m: float, s: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = s
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


def _f(v: float) -> str:
    return f"{v:.6g}"


def _vec(v: tuple[float, ...]) -> str:
    return " ".join(_f(x) for x in v)


def _inertial(
    mass: float, com: tuple[float, float, float], ixyz: tuple[float, float, float]
) -> list[str]:
    ixx, iyy, izz = ixyz
    return [
        "    <inertial>",
        f'      <origin xyz="{_vec(com)}" rpy="0 0 0"/>',
        f'      <mass value="{_f(mass)}"/>',
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>',
        "    </inertial>",
    ]


def _box_geometry(tag: str, b: Box) -> list[str]:
    out = [
        f"    <{tag}>",
        f'      <origin xyz="{_vec(b.center)}" rpy="0 0 {_f(b.yaw)}"/>',
        f'      <geometry><box size="{_vec(b.size)}"/></geometry>',
    ]
    if tag == "visual":
        name = "rgba_" + "_".join(f"{round(100 * c):d}" for c in b.rgba)
        out.append(f'      <material name="{name}"><color rgba="{_vec(b.rgba)}"/></material>')
    out.append(f"    </{tag}>")
    return out


def object_urdf(model: ObjectModel) -> str:
    """Return the URDF of a passive object; its base link is named after the object."""
    total = sum(p.mass for p in model.parts)
    com = tuple(sum(p.mass * p.center[i] for p in model.parts) / total for i in range(3))
    ixx = iyy = izz = 0.0
    for p in model.parts:
        i = _inertia_box(p.mass, p.size)
        d = [p.center[k] - com[k] for k in range(3)]
        ixx += i[0] + p.mass * (d[1] ** 2 + d[2] ** 2)
        iyy += i[1] + p.mass * (d[0] ** 2 + d[2] ** 2)
        izz += i[2] + p.mass * (d[0] ** 2 + d[1] ** 2)
    lines = [
        '<?xml version="1.0"?>',
        f'<robot name="{model.name}">',
        f'  <link name="{model.name}">',
    ]
    lines += _inertial(total, com, (ixx, iyy, izz))  # type: ignore[arg-type]
    for p in model.parts:
        lines += _box_geometry("visual", p)
        lines += _box_geometry("collision", p)
    lines.append("  </link>")
    for k, c in enumerate(model.casters):
        r = c.wheel_radius
        fork = c.swivel_height - r
        lines += [
            f'  <link name="fork_{k}">',
            *_inertial(FORK_MASS, (-c.trail / 2, 0.0, -0.02), (2e-4, 2e-4, 2e-4)),
            "    <visual>",
            f'      <origin xyz="{_f(-c.trail / 2)} 0 {_f(-fork / 2)}" rpy="0 0 0"/>',
            f'      <geometry><box size="{_f(c.trail + 0.02)} 0.02 {_f(fork)}"/></geometry>',
            "    </visual>",
            "  </link>",
            f'  <link name="wheel_{k}">',
            *_inertial(WHEEL_MASS, (0.0, 0.0, 0.0), (0.4 * WHEEL_MASS * r * r,) * 3),
            "    <visual>",
            '      <origin xyz="0 0 0" rpy="1.5708 0 0"/>',
            f'      <geometry><cylinder radius="{_f(r)}" length="0.02"/></geometry>',
            '      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>',
            "    </visual>",
            "    <collision>",
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'      <geometry><sphere radius="{_f(r)}"/></geometry>',
            "    </collision>",
            "  </link>",
            f'  <joint name="swivel_{k}" type="continuous">',
            f'    <parent link="{model.name}"/>',
            f'    <child link="fork_{k}"/>',
            f'    <origin xyz="{_f(c.x)} {_f(c.y)} {_f(c.swivel_height)}" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            "  </joint>",
            f'  <joint name="wheel_{k}" type="continuous">',
            f'    <parent link="fork_{k}"/>',
            f'    <child link="wheel_{k}"/>',
            f'    <origin xyz="{_f(-c.trail)} 0 {_f(r - c.swivel_height)}" rpy="0 0 0"/>',
            '    <axis xyz="0 1 0"/>',
            "  </joint>",
        ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def robot_urdf(model: RobotModel = ROBOT) -> str:
    """Return the URDF of the robot: planar joints x → y → yaw on a fixed base.

    The body floats ``body_bottom`` above the floor: it is driven through the joints, not
    by wheels, which tracks commands without drift and stalls at the force limit.
    """
    z = model.body_bottom + model.body_height / 2
    cylinder = f'<cylinder radius="{_f(model.radius)}" length="{_f(model.body_height)}"/>'
    small = (1e-3, 1e-3, 1e-3)
    b = model.basket
    lines = [
        '<?xml version="1.0"?>',
        '<robot name="robot">',
        '  <link name="world_anchor">',
        *_inertial(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
        "  </link>",
        '  <link name="slider_x">',
        *_inertial(0.5, (0.0, 0.0, 0.0), small),
        "  </link>",
        '  <link name="slider_y">',
        *_inertial(0.5, (0.0, 0.0, 0.0), small),
        "  </link>",
        '  <link name="base_link">',
        *_inertial(
            model.mass,
            (0.0, 0.0, z),
            (
                model.mass * (3 * model.radius**2 + model.body_height**2) / 12,
                model.mass * (3 * model.radius**2 + model.body_height**2) / 12,
                model.mass * model.radius**2 / 2,
            ),
        ),
        "    <visual>",
        f'      <origin xyz="0 0 {_f(z)}" rpy="0 0 0"/>',
        f"      <geometry>{cylinder}</geometry>",
        '      <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>',
        "    </visual>",
        "    <collision>",
        f'      <origin xyz="0 0 {_f(z)}" rpy="0 0 0"/>',
        f"      <geometry>{cylinder}</geometry>",
        "    </collision>",
        *_box_geometry("visual", b),
        *_box_geometry("collision", b),
        "  </link>",
        *_PLANAR_JOINTS,
        "</robot>",
    ]
    return "\n".join(lines) + "\n"


# the robot's planar joints: world_anchor -x-> slider_x -y-> slider_y -yaw-> base_link
_PLANAR_JOINTS = (
    '  <joint name="x" type="prismatic">',
    '    <parent link="world_anchor"/>',
    '    <child link="slider_x"/>',
    '    <axis xyz="1 0 0"/>',
    '    <limit lower="-1000" upper="1000" effort="1000" velocity="5"/>',
    "  </joint>",
    '  <joint name="y" type="prismatic">',
    '    <parent link="slider_x"/>',
    '    <child link="slider_y"/>',
    '    <axis xyz="0 1 0"/>',
    '    <limit lower="-1000" upper="1000" effort="1000" velocity="5"/>',
    "  </joint>",
    '  <joint name="yaw" type="continuous">',
    '    <parent link="slider_y"/>',
    '    <child link="base_link"/>',
    '    <axis xyz="0 0 1"/>',
    "  </joint>",
)


# How the robot starts a push, in recording and in execution alike: it reaches a pose this
# far behind the push's start pose, then drives straight up to it (m).
APPROACH_DISTANCE: Final = 0.4
