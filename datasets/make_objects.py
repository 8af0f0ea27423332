"""Write the object and robot models into datasets/objects/ (run `make objects`).

For each object: <name>.urdf, <name>.yaml (footprint polygon in the object frame,
mass, casters, default keyframe step, tags) and <name>.ply (the rigid parts' mesh, for
registering depth clouds: ``object.cloud.model`` in a topic map). The simulator generates
the same URDF text and mesh from pushlog.models at run time; tests check that these
files are in sync.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from pushlog.models import OBJECTS, ROBOT, object_urdf, robot_urdf
from pushlog.sim.sensing import tag_in_object
from pushlog.stages.registration import model_mesh_of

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


def write_mesh(path: Path, name: str) -> None:
    """Write the object's mesh as ASCII PLY (open3d; text, so diffs show in review)."""
    import open3d  # noqa: PLC0415 - only this script and depth pipelines need it

    ok = open3d.io.write_triangle_mesh(
        str(path), model_mesh_of(OBJECTS[name]), write_ascii=True, write_vertex_normals=False
    )
    if not ok:
        raise SystemExit(f"{path}: open3d could not write the mesh")


def main() -> None:
    """Write every model file."""
    OUT.mkdir(parents=True, exist_ok=True)
    for name in sorted(OBJECTS):
        (OUT / f"{name}.urdf").write_text(object_urdf(OBJECTS[name]))
        (OUT / f"{name}.yaml").write_text(describe(name))
        write_mesh(OUT / f"{name}.ply", name)
    (OUT / "robot.urdf").write_text(robot_urdf(ROBOT))
    (OUT / "robot.yaml").write_text(robot_yaml())
    for p in sorted(OUT.iterdir()):
        print(p.relative_to(OUT.parent))


if __name__ == "__main__":
    main()
