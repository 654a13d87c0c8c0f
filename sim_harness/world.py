"""The pybullet world: a robot of a robot profile with our gripper (fixed base), a table, one
object; 1 kHz physics. Finger control lives in :mod:`sim_harness.fingers`, sensing in
:mod:`sim_harness.sensing` (both owned by the world: ``world.fingers``, ``world.sensors``).

Only the gripper collides: every other robot link has its collisions switched off (they never
touch the table or the object in our scenarios), which makes a step ~1.5x cheaper (PITFALLS).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from estimators.sensor_profile import SensorProfile
from place_skill.robot_profile import RobotProfile, load_robot_profile
from sim_harness.fingers import Fingers
from sim_harness.objects import ObjectSpec
from sim_harness.pad_geometry import Primitive
from sim_harness.pb import p
from sim_harness.quiet import c_stdout_to_stderr
from sim_harness.sensing import OBJECT_RAY_GROUP, Sensors

__all__ = ["SimConfig", "SimWorld", "R_to_quat", "quat_to_R", "p"]
# The table's contact is compliant: with pybullet's rigid default a 5 cm/s descent loads the table
# at 15 N per millisecond (measured), an impact no real table, object and drive train produce.
# 1e4 N/m with 20 N s/m builds ~5 N per 10 ms tick at 5 cm/s and sinks a 3 N object 0.3 mm.
TABLE_STIFFNESS = 1.0e4  # N/m
TABLE_DAMPING = 20.0  # N s/m
ACCEL_WINDOW = 10  # physics steps over which the object's acceleration is measured (the F/T model)


@dataclass(frozen=True)
class SimConfig:
    """Physics settings. Pad contacts are soft (stiffness N/m, damping N s/m) so grasps hold and the
    pads indent 0.5-2 mm. The table comes from the robot profile's scenario."""

    time_step: float = 1e-3
    solver_iterations: int = 20
    pad_stiffness: float = 1.0e4
    pad_damping: float = 20.0
    pad_friction: float = 1.0
    arm_max_force: float = 400.0
    arm_position_gain: float = 0.3
    arm_velocity_gain: float = 1.0
    mocap_rotation_noise: float = np.radians(0.3)  # rad, std of a random-axis rotation
    mocap_position_noise: float = 0.0005  # m
    mocap_dropout: float = 0.02  # probability that a mocap read has no data


def quat_to_R(q) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)


def R_to_quat(R: np.ndarray) -> tuple[float, float, float, float]:
    """xyzw quaternion of a rotation matrix."""
    R = np.asarray(R)
    w = np.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = np.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2
    y = np.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2
    z = np.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2
    x = np.copysign(x, R[2, 1] - R[1, 2])
    y = np.copysign(y, R[0, 2] - R[2, 0])
    z = np.copysign(z, R[1, 0] - R[0, 1])
    return (x, y, z, w)


class SimWorld:
    """One pybullet DIRECT client with the robot and the table (objects are spawned per scenario).
    ``sensor``: the pads' sensor profile (default: the robot profile's)."""

    def __init__(
        self, config: SimConfig = SimConfig(), seed: int = 0, robot: RobotProfile | str | None = None,
        sensor: SensorProfile | str | None = None,
    ):
        self.profile = robot if isinstance(robot, RobotProfile) else load_robot_profile(robot)
        if self.profile.scenario is None:
            raise ValueError(f"robot profile {self.profile.name!r} has no 'scenario' section: it cannot be simulated")
        self.config = config
        self.cid = p.connect(p.DIRECT)
        self.time = 0.0
        self.rng = np.random.default_rng(seed)
        c = self.cid
        p.setTimeStep(config.time_step, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=config.solver_iterations, physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        self._load_robot()
        self._make_table()
        self.object: int | None = None
        self.object_spec: ObjectSpec | None = None
        self.primitives: list[Primitive] = []
        self._velocities: deque = deque(maxlen=ACCEL_WINDOW + 1)
        self.fingers = Fingers(self)
        self.sensors = Sensors(self, sensor if sensor is not None else self.profile.sensor_name, seed)
        self.arm_target = self.arm_positions()
        self.arm_target_vel = np.zeros(len(self.arm))
        self.hold_arm(self.arm_target)

    def _load_robot(self) -> None:
        c, prof, g = self.cid, self.profile, self.profile.gripper
        # merging fixed links makes a TIAGo physics step 2.7x cheaper (0.13 -> 0.05 ms measured)
        with c_stdout_to_stderr(discard=True):  # TIAGo's antenna links warn about inertia
            self.robot = p.loadURDF(
                str(prof.urdf()), useFixedBase=True,
                flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS, physicsClientId=c,
            )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):
            info = p.getJointInfo(self.robot, j, physicsClientId=c)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.arm = [self.joint_index[n] for n in prof.joints]
        cfg, dof = self.config, len(self.arm)
        self._arm_gains = ([cfg.arm_max_force] * dof, [cfg.arm_position_gain] * dof, [cfg.arm_velocity_gain] * dof)
        self.finger_joints = [self.joint_index[n] for n in g.finger_joints]
        self.pads = [self.link_index[n] for n in g.pad_links]
        self.palm = self.link_index[g.palm_link]  # G = palm frame + tcp_from_palm along z (merged link)
        self.ft_joint = self.joint_index[g.ft_joint]
        gripper = {self.palm, *self.pads}
        for link in [-1, *range(p.getNumJoints(self.robot, physicsClientId=c))]:
            if link not in gripper:
                p.setCollisionFilterGroupMask(self.robot, link, 0, 0, physicsClientId=c)
        for link in self.pads:
            p.changeDynamics(self.robot, link, contactStiffness=cfg.pad_stiffness, contactDamping=cfg.pad_damping,
                             lateralFriction=cfg.pad_friction, spinningFriction=0.01, physicsClientId=c)
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):  # motor-free except ours
            p.setJointMotorControl2(self.robot, j, p.VELOCITY_CONTROL, force=0, physicsClientId=c)
        self.lock_ft_joint()

    def lock_ft_joint(self) -> None:
        """The wrist F/T joint is a zero-travel revolute joint held by a stiff motor."""
        p.setJointMotorControl2(self.robot, self.ft_joint, p.POSITION_CONTROL, targetPosition=0.0, force=1000.0,
                                positionGain=1.0, velocityGain=1.0, physicsClientId=self.cid)

    def _make_table(self) -> None:
        c, sc = self.cid, self.profile.scenario
        (tx, ty), (sx, sy), th = sc.table_centre, sc.table_size, sc.table_height
        self.table_height = th
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.02], physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.02], rgbaColor=[0.6, 0.45, 0.3, 1], physicsClientId=c)
        self.table = p.createMultiBody(0, col, vis, [tx, ty, th - 0.02], physicsClientId=c)
        p.changeDynamics(self.table, -1, lateralFriction=0.8, spinningFriction=0.001, contactStiffness=TABLE_STIFFNESS,
                         contactDamping=TABLE_DAMPING, physicsClientId=c)

    # ---- lifecycle -------------------------------------------------------------------------
    def close(self) -> None:
        if self.cid is not None and p.isConnected(self.cid):
            p.disconnect(self.cid)
        self.cid = None

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def step(self, n: int = 1) -> None:
        control, cid, body, velocities = self.fingers.control, self.cid, self.object, self._velocities
        for _ in range(n):
            control()
            p.stepSimulation(physicsClientId=cid)
            if body is not None:
                velocities.append(p.getBaseVelocity(body, physicsClientId=cid)[0])
        self.time += n * self.config.time_step

    def object_acceleration(self) -> np.ndarray:
        """The object's linear acceleration (m/s^2, W) over the last ACCEL_WINDOW steps."""
        v = self._velocities
        if len(v) < 2:
            return np.zeros(3)
        return (np.asarray(v[-1]) - np.asarray(v[0])) / ((len(v) - 1) * self.config.time_step)

    def set_gravity(self, on: bool) -> None:
        p.setGravity(0, 0, -9.81 if on else 0.0, physicsClientId=self.cid)

    # ---- robot -----------------------------------------------------------------------------
    def reset_arm(self, q: np.ndarray, fingers: float | None = None) -> None:
        """Teleport the planning joints to q and the fingers to an opening, and hold them there."""
        for j, v in zip(self.arm, q, strict=True):
            p.resetJointState(self.robot, j, float(v), 0.0, physicsClientId=self.cid)
        self.fingers.reset(self.profile.gripper.open if fingers is None else fingers)
        self.hold_arm(q)

    def hold_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Position-control the planning joints towards q (with feed-forward velocity qd)."""
        self.arm_target = np.asarray(q, dtype=float)
        self.arm_target_vel = np.zeros(len(self.arm)) if qd is None else np.asarray(qd, dtype=float)
        forces, kp, kd = self._arm_gains
        p.setJointMotorControlArray(  # runs before every physics step of a trajectory: lists built once
            self.robot, self.arm, p.POSITION_CONTROL,
            targetPositions=self.arm_target.tolist(), targetVelocities=self.arm_target_vel.tolist(),
            forces=forces, positionGains=kp, velocityGains=kd, physicsClientId=self.cid,
        )

    def arm_positions(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.robot, self.arm, physicsClientId=self.cid)])

    def arm_velocities(self) -> np.ndarray:
        return np.array([s[1] for s in p.getJointStates(self.robot, self.arm, physicsClientId=self.cid)])

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """(R_WL, p_WL) of a robot link's URDF frame."""
        s = p.getLinkState(self.robot, link, computeForwardKinematics=True, physicsClientId=self.cid)
        return quat_to_R(s[5]), np.array(s[4])

    def tcp_pose(self) -> np.ndarray:
        """T_WG: the palm frame moved tcp_from_palm along its z axis (G shares the palm's axes)."""
        R, t = self.link_pose(self.palm)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t + self.profile.gripper.tcp_from_palm * R[:, 2]
        return T

    # ---- object ----------------------------------------------------------------------------
    def spawn_object(self, spec: ObjectSpec, R_WO: np.ndarray, p_WO: np.ndarray) -> int:
        """Create the object (removing any previous one) at pose (R_WO, p_WO)."""
        c = self.cid
        self.remove_object()
        quat = R_to_quat(R_WO)
        if spec.shape == "urdf":
            body = p.loadURDF(str(spec.urdf), list(p_WO), quat, physicsClientId=c)
            for link in range(-1, p.getNumJoints(body, physicsClientId=c)):  # seen by the tactile ray casts only
                p.setCollisionFilterGroupMask(body, link, 1 | OBJECT_RAY_GROUP, 0xFFFF, physicsClientId=c)
            self.primitives = []
        else:
            if spec.shape == "cylinder":
                col = p.createCollisionShape(p.GEOM_CYLINDER, radius=spec.radius, height=spec.height, physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_CYLINDER, radius=spec.radius, length=spec.height, rgbaColor=[0.2, 0.5, 0.9, 1], physicsClientId=c)
                prim = Primitive("cylinder", (spec.radius, spec.height / 2), np.eye(3), np.zeros(3))
            else:
                he = [s / 2 for s in spec.size]
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, rgbaColor=[0.9, 0.6, 0.1, 1], physicsClientId=c)
                prim = Primitive("box", tuple(he), np.eye(3), np.zeros(3))
            body = p.createMultiBody(spec.mass, col, vis, list(p_WO), quat, physicsClientId=c)
            self.primitives = [prim]
        p.changeDynamics(body, -1, mass=spec.mass, lateralFriction=spec.friction, spinningFriction=spec.spinning_friction,
                         rollingFriction=0.0, linearDamping=0.0, angularDamping=0.0, physicsClientId=c)
        self.object, self.object_spec = body, spec
        self._velocities.clear()
        return body

    def remove_object(self) -> None:
        if self.object is not None:
            p.removeBody(self.object, physicsClientId=self.cid)
        self.object, self.object_spec, self.primitives = None, None, []

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        pos, q = p.getBasePositionAndOrientation(self.object, physicsClientId=self.cid)
        return quat_to_R(q), np.array(pos)

    def object_velocity(self) -> tuple[np.ndarray, np.ndarray]:
        v, w = p.getBaseVelocity(self.object, physicsClientId=self.cid)
        return np.array(v), np.array(w)

    def placing_normal_W(self) -> np.ndarray:
        """Ground truth z_p in W."""
        R, _ = self.object_pose()
        return R @ self.object_spec.placing_normal_O()

    def placing_frame_W(self) -> np.ndarray:
        """Ground truth R^W_O'."""
        R, _ = self.object_pose()
        return R @ self.object_spec.placing_R

    # ---- sensing shortcuts (see sim_harness.sensing) ------------------------------------------
    def tactile(self) -> np.ndarray:
        """Pad readings (2, rows, columns) float32 in [0, 1]: channel 0 left pad, 1 right pad."""
        return self.sensors.tactile()

    def wrench(self) -> np.ndarray:
        """Tared wrist wrench (6,) = [force (N); torque (N m)] in G axes."""
        return self.sensors.wrench()
