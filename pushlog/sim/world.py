"""A headless pybullet world: floor, the omnidirectional robot, one passive object, obstacles.

Parameters that matter (found by measurement, see the README):

* wheels are spheres with compliant contact (stiffness ~3e5, damping ~2000): with rigid
  contact one of four or five wheels carries no load and neither rolls nor swivels;
* rolling resistance is wheel-joint friction ``crr · load · r`` (a velocity motor with
  target 0 and that force): pybullet's ``rollingFriction`` was 3–30× too weak;
* swivel joints have a small friction (~0.03 N·m); linear and angular damping are 0;
* 240 Hz, ≥ 50 solver iterations;
* the robot is driven through planar joints (prismatic x → prismatic y → revolute z) with
  velocity motors at real force limits, the body-frame command rotated into the world by
  the current yaw each step.

pybullet reports a base's pose at its centre of mass; :meth:`World.object_pose` converts to
the object frame of the URDF (on the floor, under the seat).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from pushlog.geometry import se2
from pushlog.models import (
    FLOORS,
    OBJECTS,
    ROBOT,
    ObjectModel,
    RobotModel,
    object_urdf,
    robot_urdf,
)
from pushlog.sim._pybullet import pb

FloatArray = npt.NDArray[np.float64]
GRAVITY: Final = 9.81


@dataclass(frozen=True, slots=True)
class WorldParams:
    """Everything that defines the physics of a world; stored in every log it makes."""

    object_name: str = "chair"
    floor: str = "hard"
    rate_hz: int = 240
    solver_iterations: int = 50
    contact_stiffness: float = 3e5
    contact_damping: float = 2000.0
    swivel_friction: float = 0.03
    wheel_friction: float = 0.9  # tyre lateral friction (times the floor's)
    obstacles: tuple[tuple[tuple[float, float], tuple[float, float], float], ...] = field(
        default=()
    )  # boxes: (centre xy, size xy, yaw), 1 m tall
    prisms: tuple[tuple[tuple[float, float], ...], ...] = field(default=())  # convex, 1 m tall

    def as_dict(self) -> dict[str, Any]:
        """Return the parameters as plain JSON-ready data."""
        return {
            "object": self.object_name,
            "floor": self.floor,
            "rate_hz": self.rate_hz,
            "solver_iterations": self.solver_iterations,
            "contact_stiffness": self.contact_stiffness,
            "contact_damping": self.contact_damping,
            "swivel_friction": self.swivel_friction,
            "wheel_friction": self.wheel_friction,
            "floor_lateral_friction": FLOORS[self.floor].lateral_friction,
            "floor_crr": FLOORS[self.floor].crr,
            "obstacles": [[list(o[0]), list(o[1]), o[2]] for o in self.obstacles],
            "prisms": len(self.prisms),
        }


class World:
    """One pybullet client in DIRECT mode holding the robot, one object and obstacles."""

    def __init__(self, params: WorldParams, robot: RobotModel = ROBOT) -> None:
        """Build the world; the object starts at the origin, the robot 2 m behind it."""
        if params.object_name not in OBJECTS:
            raise KeyError(params.object_name)
        self.params = params
        self.model: ObjectModel = OBJECTS[params.object_name]
        self.robot_model = robot
        self.floor = FLOORS[params.floor]
        self.dt = 1.0 / params.rate_hz
        self.cid = pb.connect(pb.DIRECT)
        self._tmp = tempfile.TemporaryDirectory(prefix="pushlog-sim-")
        try:
            self._build()
        except BaseException:
            self.close()
            raise
        self.command = np.zeros(3)
        self.sim_time = 0.0

    # -- construction -----------------------------------------------------------------

    def _build(self) -> None:
        c = self.cid
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, -GRAVITY, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=self.dt,
            numSolverIterations=self.params.solver_iterations,
            numSubSteps=0,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        self.floor_id = pb.createMultiBody(0, plane, physicsClientId=c)
        pb.changeDynamics(
            self.floor_id, -1, lateralFriction=self.floor.lateral_friction, physicsClientId=c
        )
        tmp = Path(self._tmp.name)
        (tmp / "robot.urdf").write_text(robot_urdf(self.robot_model))
        (tmp / f"{self.model.name}.urdf").write_text(object_urdf(self.model))
        self.robot_id = pb.loadURDF(str(tmp / "robot.urdf"), useFixedBase=True, physicsClientId=c)
        self.object_id = pb.loadURDF(
            str(tmp / f"{self.model.name}.urdf"),
            basePosition=(0.0, 0.0, 0.0),
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        self.obstacle_ids = [self._add_box(*o) for o in self.params.obstacles]
        self.obstacle_ids += [self._add_prism(p) for p in self.params.prisms]
        self._configure_robot()
        self._configure_object()
        self.place_robot(np.array([-2.0, 0.0, 0.0]))

    def _add_prism(self, points: tuple[tuple[float, float], ...]) -> int:
        """Add a static convex prism (a footprint extruded 1 m up)."""
        c = self.cid
        verts = [(x, y, z) for x, y in points for z in (0.0, 1.0)]
        shape = pb.createCollisionShape(pb.GEOM_MESH, vertices=verts, physicsClientId=c)
        return int(pb.createMultiBody(0, shape, basePosition=(0, 0, 0), physicsClientId=c))

    def _add_box(self, center: tuple[float, float], size: tuple[float, float], yaw: float) -> int:
        c = self.cid
        shape = pb.createCollisionShape(
            pb.GEOM_BOX, halfExtents=(size[0] / 2, size[1] / 2, 0.5), physicsClientId=c
        )
        q = pb.getQuaternionFromEuler((0, 0, yaw))
        return int(
            pb.createMultiBody(
                0,
                shape,
                basePosition=(center[0], center[1], 0.5),
                baseOrientation=q,
                physicsClientId=c,
            )
        )

    def _configure_robot(self) -> None:
        c = self.cid
        self.robot_joints = [0, 1, 2]  # x, y, yaw
        for j in self.robot_joints:
            pb.changeDynamics(
                self.robot_id, j, linearDamping=0, angularDamping=0, physicsClientId=c
            )
        pb.changeDynamics(self.robot_id, 2, lateralFriction=0.6, physicsClientId=c)

    def _configure_object(self) -> None:
        c = self.cid
        oid = self.object_id
        pb.changeDynamics(oid, -1, linearDamping=0, angularDamping=0, physicsClientId=c)
        n = pb.getNumJoints(oid, physicsClientId=c)
        self.swivel_joints: list[int] = []
        self.wheel_joints: list[int] = []
        for j in range(n):
            name = pb.getJointInfo(oid, j, physicsClientId=c)[1].decode()
            pb.changeDynamics(oid, j, linearDamping=0, angularDamping=0, physicsClientId=c)
            if name.startswith("swivel_"):
                self.swivel_joints.append(j)
            elif name.startswith("wheel_"):
                self.wheel_joints.append(j)
        load = self.model.mass * GRAVITY / len(self.wheel_joints)
        for j, caster in zip(self.wheel_joints, self.model.casters, strict=True):
            pb.changeDynamics(
                oid,
                j,
                lateralFriction=self.params.wheel_friction,
                rollingFriction=0.0,
                spinningFriction=0.0,
                contactStiffness=self.params.contact_stiffness,
                contactDamping=self.params.contact_damping,
                physicsClientId=c,
            )
            resistance = self.floor.crr * load * caster.wheel_radius
            pb.setJointMotorControl2(
                oid, j, pb.VELOCITY_CONTROL, targetVelocity=0.0, force=resistance, physicsClientId=c
            )
        for j in self.swivel_joints:
            pb.setJointMotorControl2(
                oid,
                j,
                pb.VELOCITY_CONTROL,
                targetVelocity=0.0,
                force=self.params.swivel_friction,
                physicsClientId=c,
            )
        info = pb.getDynamicsInfo(oid, -1, physicsClientId=c)
        self._com_local = (tuple(info[3]), tuple(info[4]))

    # -- state ------------------------------------------------------------------------

    def robot_pose(self) -> FloatArray:
        """Return the robot's pose (x, y, θ) in map."""
        states = pb.getJointStates(self.robot_id, self.robot_joints, physicsClientId=self.cid)
        return np.array([states[0][0], states[1][0], se2.wrap(states[2][0])])

    def object_pose(self) -> FloatArray:
        """Return the object's pose (x, y, θ) in map (the URDF frame, not the COM)."""
        pos, orn = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=self.cid)
        inv_pos, inv_orn = pb.invertTransform(*self._com_local)
        p, q = pb.multiplyTransforms(pos, orn, inv_pos, inv_orn)
        return np.array([p[0], p[1], float(se2.yaw_from_quaternion(q))])

    def object_tilt(self) -> float:
        """Return the object's tilt from upright, radians."""
        _, orn = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=self.cid)
        m = pb.getMatrixFromQuaternion(orn)
        return float(math.acos(max(-1.0, min(1.0, m[8]))))

    def object_speed(self) -> tuple[float, float]:
        """Return the object's planar speed (m/s) and yaw rate magnitude (rad/s)."""
        lin, ang = pb.getBaseVelocity(self.object_id, physicsClientId=self.cid)
        return math.hypot(lin[0], lin[1]), abs(ang[2])

    def caster_angles(self) -> FloatArray:
        """Return the swivel angles of the casters (radians, wrapped)."""
        states = pb.getJointStates(self.object_id, self.swivel_joints, physicsClientId=self.cid)
        return se2.wrap(np.array([s[0] for s in states]))

    def place_robot(self, pose: npt.ArrayLike) -> None:
        """Put the robot at ``pose`` at rest (between trials: a documented shortcut)."""
        p = np.asarray(pose, dtype=np.float64)
        for j, v in zip(self.robot_joints, p, strict=True):
            pb.resetJointState(self.robot_id, j, float(v), 0.0, physicsClientId=self.cid)
        self.set_command((0.0, 0.0, 0.0))

    def place_object(self, pose: npt.ArrayLike) -> None:
        """Move the object's base to ``pose`` keeping its casters' joint angles (re-centring)."""
        p = np.asarray(pose, dtype=np.float64)
        pos, orn = pb.getBasePositionAndOrientation(self.object_id, physicsClientId=self.cid)
        q = pb.getQuaternionFromEuler((0.0, 0.0, float(p[2])))
        frame_z = pb.multiplyTransforms(pos, orn, *pb.invertTransform(*self._com_local))[0][2]
        new_pos, new_orn = pb.multiplyTransforms(
            (float(p[0]), float(p[1]), frame_z), q, *self._com_local
        )
        pb.resetBasePositionAndOrientation(
            self.object_id, new_pos, new_orn, physicsClientId=self.cid
        )
        pb.resetBaseVelocity(self.object_id, (0, 0, 0), (0, 0, 0), physicsClientId=self.cid)

    # -- driving ----------------------------------------------------------------------

    def set_command(self, command: npt.ArrayLike) -> None:
        """Set the body-frame velocity command (vx, vy, ω); applied from the next step."""
        self.command = np.asarray(command, dtype=np.float64).copy()

    def step(self, n: int = 1) -> None:
        """Advance ``n`` physics steps, re-rotating the command by the current yaw each step."""
        c = self.cid
        m = self.robot_model
        forces = [m.max_force, m.max_force, m.max_torque]
        for _ in range(n):
            yaw = pb.getJointState(self.robot_id, 2, physicsClientId=c)[0]
            cy, sy = math.cos(yaw), math.sin(yaw)
            vx, vy, w = self.command
            target = [cy * vx - sy * vy, sy * vx + cy * vy, w]
            pb.setJointMotorControlArray(
                self.robot_id,
                self.robot_joints,
                pb.VELOCITY_CONTROL,
                targetVelocities=target,
                forces=forces,
                physicsClientId=c,
            )
            pb.stepSimulation(physicsClientId=c)
        self.sim_time += n * self.dt

    def settle(self, seconds: float = 1.0) -> None:
        """Let the world come to rest with zero command (after building or placing)."""
        self.set_command((0.0, 0.0, 0.0))
        self.step(round(seconds / self.dt))

    def contacts(self, a: int, b: int) -> int:
        """Return the number of contact points between two bodies."""
        return len(pb.getContactPoints(a, b, physicsClientId=self.cid))

    def close(self) -> None:
        """Disconnect the client and remove the temporary URDFs."""
        if self.cid >= 0:
            pb.disconnect(physicsClientId=self.cid)
            self.cid = -1
        self._tmp.cleanup()
