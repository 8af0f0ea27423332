"""Write the object and robot models into datasets/objects/ (run `make objects`).

For each object: <name>.urdf and <name>.yaml (footprint polygon in the object frame,
mass, casters, default keyframe step). The simulator generates the same URDF text from
pushlog.sim.models at run time; a test checks that these files are in sync.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from pushlog.sim.models import OBJECTS, ROBOT, object_urdf, robot_urdf
from pushlog.sim.sensing import tag_in_object

OUT = Path(__file__).resolve().parent / "objects"


def describe(name: str) -> str:
    """Return the YAML description of an object model."""
    m = OBJECTS[name]
    doc = {
        "name": m.name,
        "description": m.description,
        "mass_kg": round(m.mass, 3),
        "footprint": [list(p) for p in m.footprint],
        "keyframe_every": m.keyframe_every,
        # fiducials: the tag frame (z out of the tag, y up) in the object frame, rpy radians
        "tags": [
            {
                "id": t.id,
                "xyz": [t.x, t.y, t.z],
                "rpy": [round(float(a), 6) for a in tag_in_object(t).r.as_euler("xyz")],
                "size": t.size,
            }
            for t in m.tags
        ],
        "casters": [
            {
                "swivel_xy": [c.x, c.y],
                "swivel_height": c.swivel_height,
                "trail": c.trail,
                "wheel_radius": c.wheel_radius,
            }
            for c in m.casters
        ],
    }
    return yaml.safe_dump(doc, sort_keys=False)


def robot_yaml() -> str:
    """Return the YAML description of the robot model."""
    doc = {
        "name": "robot",
        "description": "CoBot-like omnidirectional base with a basket in front",
        "mass_kg": ROBOT.mass,
        "radius": ROBOT.radius,
        "footprint": [list(p) for p in ROBOT.footprint],
        "max_force_n": ROBOT.max_force,
        "max_torque_nm": ROBOT.max_torque,
        "camera": {
            "xyz": list(ROBOT.camera_xyz),
            "pitch_deg": ROBOT.camera_pitch_deg,
            "fov_deg": list(ROBOT.camera_fov_deg),
            "range_m": list(ROBOT.camera_range),
        },
    }
    return yaml.safe_dump(doc, sort_keys=False)


def main() -> None:
    """Write every model file."""
    OUT.mkdir(parents=True, exist_ok=True)
    for name in sorted(OBJECTS):
        (OUT / f"{name}.urdf").write_text(object_urdf(OBJECTS[name]))
        (OUT / f"{name}.yaml").write_text(describe(name))
    (OUT / "robot.urdf").write_text(robot_urdf(ROBOT))
    (OUT / "robot.yaml").write_text(robot_yaml())
    for p in sorted(OUT.iterdir()):
        print(p.relative_to(OUT.parent))


if __name__ == "__main__":
    main()
