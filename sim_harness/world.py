"""The pybullet world: TIAGo + Myrmex gripper (fixed base), a table, one object; 1 kHz physics.

Only the gripper collides: every TIAGo link has its collisions switched off (they can never touch
the table or the object in our scenarios), which makes a step ~1.5x cheaper (PITFALLS).
Sensors are sampled on demand (``tactile()``, ``wrench()``, ``mocap()``), never every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motion.description import (
    ARM_JOINTS,
    FINGER_JOINTS,
    FINGER_OPEN,
    FT_JOINT,
    GRIPPER_LINKS,
    PAD_LINKS,
    PALM_LINK,
    TCP_FROM_PALM,
    tiago_myrmex_urdf,
)
from motion.rotation import axis_angle
from sim_harness.objects import ObjectSpec
from sim_harness.pb import p
from sim_harness.quiet import c_stdout_to_stderr
from sim_harness.tactile import (
    Primitive,
    SensorConfig,
    SensorModel,
    force_image,
    indentation_image,
    pad_points,
    ray_gaps,
)

OBJECT_RAY_GROUP = 0x8  # collision group bit of URDF objects, for the tactile ray casts
__all__ = ["SimConfig", "SimWorld", "R_to_quat", "quat_to_R", "p"]


@dataclass(frozen=True)
class SimConfig:
    """Physics settings. Pad contacts are soft (stiffness N/m, damping N s/m) so grasps hold and the
    pads indent 0.5-2 mm; table top height and centre in W (m)."""

    time_step: float = 1e-3
    solver_iterations: int = 20
    pad_stiffness: float = 1.0e4
    pad_damping: float = 20.0
    pad_friction: float = 1.0
    table_height: float = 0.76
    table_center: tuple[float, float] = (0.75, -0.15)
    table_size: tuple[float, float] = (0.7, 1.0)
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
    """One pybullet DIRECT client with the robot and the table (objects are spawned per scenario)."""

    def __init__(
        self,
        config: SimConfig = SimConfig(),
        sensor: SensorConfig = SensorConfig(),
        seed: int = 0,
    ):
        self.config = config
        self.sensor_config = sensor
        self.cid = p.connect(p.DIRECT)
        self.rng = np.random.default_rng(seed)
        self.sensor = SensorModel(sensor, seed)
        c = self.cid
        p.setTimeStep(config.time_step, physicsClientId=c)
        p.setPhysicsEngineParameter(numSolverIterations=config.solver_iterations, physicsClientId=c)
        p.setGravity(0, 0, -9.81, physicsClientId=c)
        # merging TIAGo's ~27 fixed links makes a physics step 2.7x cheaper (0.13 -> 0.05 ms measured)
        with c_stdout_to_stderr(discard=True):  # TIAGo's antenna links warn about inertia
            self.robot = p.loadURDF(
                str(tiago_myrmex_urdf()), useFixedBase=True,
                flags=p.URDF_USE_INERTIA_FROM_FILE | p.URDF_MERGE_FIXED_LINKS, physicsClientId=c,
            )
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {}
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):
            info = p.getJointInfo(self.robot, j, physicsClientId=c)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.arm = [self.joint_index[n] for n in ARM_JOINTS]
        self.fingers = [self.joint_index[n] for n in FINGER_JOINTS]
        self.pads = [self.link_index[n] for n in PAD_LINKS]
        self.palm = self.link_index[PALM_LINK]  # G = palm frame + TCP_FROM_PALM along z (merged link)
        self.ft_joint = self.joint_index[FT_JOINT]
        gripper = {self.link_index[n] for n in GRIPPER_LINKS if n in self.link_index}
        for link in [-1, *range(p.getNumJoints(self.robot, physicsClientId=c))]:
            if link not in gripper:
                p.setCollisionFilterGroupMask(self.robot, link, 0, 0, physicsClientId=c)
        for link in self.pads:
            p.changeDynamics(
                self.robot, link, contactStiffness=config.pad_stiffness, contactDamping=config.pad_damping,
                lateralFriction=config.pad_friction, spinningFriction=0.01, physicsClientId=c,
            )
        # all joints start motor-free except ours
        for j in range(p.getNumJoints(self.robot, physicsClientId=c)):
            p.setJointMotorControl2(self.robot, j, p.VELOCITY_CONTROL, force=0, physicsClientId=c)
        p.enableJointForceTorqueSensor(self.robot, self.ft_joint, True, physicsClientId=c)
        self._ft_lock()
        tx, ty = config.table_center
        sx, sy = config.table_size
        th = config.table_height
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.02], physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, 0.02], rgbaColor=[0.6, 0.45, 0.3, 1], physicsClientId=c)
        self.table = p.createMultiBody(0, col, vis, [tx, ty, th - 0.02], physicsClientId=c)
        p.changeDynamics(self.table, -1, lateralFriction=0.8, spinningFriction=0.001, physicsClientId=c)
        self.object: int | None = None
        self.object_spec: ObjectSpec | None = None
        self.primitives: list[Primitive] = []
        self._pad_pts = [pad_points(sensor.supersample, s) for s in (+1, -1)]
        self.ft_tare = np.zeros(6)
        self._grip_force: float | None = None
        self._grip_speed = 0.05
        self._open: list | None = None
        self._grip_prev: tuple[float, float] | None = None
        self.time = 0.0
        self.arm_target = self.arm_positions()
        self.arm_target_vel = np.zeros(len(self.arm))
        self.hold_arm(self.arm_target)

    def _ft_lock(self) -> None:
        p.setJointMotorControl2(self.robot, self.ft_joint, p.POSITION_CONTROL, targetPosition=0.0, force=1000.0,
                                positionGain=1.0, velocityGain=1.0, physicsClientId=self.cid)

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
        for _ in range(n):
            if self._grip_force is not None:
                self._grip_control()
            elif self._open is not None:
                self._open_control()
            p.stepSimulation(physicsClientId=self.cid)
        self.time += n * self.config.time_step

    def _open_control(self) -> None:
        target, goal, speed, force = self._open
        step = speed * self.config.time_step
        target = np.minimum(goal, target + step) if np.all(target <= goal) else np.maximum(goal, target - step)
        self._open[0] = target
        p.setJointMotorControlArray(
            self.robot, self.fingers, p.POSITION_CONTROL, targetPositions=list(target), forces=[force, force],
            positionGains=[0.2, 0.2], velocityGains=[1.0, 1.0], physicsClientId=self.cid,
        )

    def _grip_control(self) -> None:
        """Software mimic coupling of the fingers (TIAGo's fingers are coupled): the velocity motors
        close both fingers with the grip force, and a spring-damper on the difference of the finger
        positions pushes the pair back to the palm's centre line, with the reaction on the palm.
        The squeeze stays at the grip force and an off-axis load shifts the pair by load / 3000 N/m.
        (pybullet's JOINT_GEAR constraint, tried first, added up to 15 N of squeeze.)"""
        (ql, _, _, _), (qr, _, _, _) = p.getJointStates(self.robot, self.fingers, physicsClientId=self.cid)
        prev = self._grip_prev if self._grip_prev is not None else (ql, qr)
        e, de = ql - qr, ((ql - qr) - (prev[0] - prev[1])) / self.config.time_step
        self._grip_prev = (ql, qr)
        f = -(3000.0 * e + 20.0 * de)  # along +y of the finger frames (= +y_G)
        for link in self.pads:
            p.applyExternalForce(self.robot, link, [0.0, f, 0.0], [0.0, 0.0, 0.0], p.LINK_FRAME, physicsClientId=self.cid)
        p.applyExternalForce(self.robot, self.palm, [0.0, -2.0 * f, 0.0], [0.0, 0.0, 0.15], p.LINK_FRAME, physicsClientId=self.cid)

    def set_gravity(self, on: bool) -> None:
        p.setGravity(0, 0, -9.81 if on else 0.0, physicsClientId=self.cid)

    # ---- robot -----------------------------------------------------------------------------
    def reset_arm(self, q: np.ndarray, fingers: float = FINGER_OPEN) -> None:
        """Teleport torso+arm to q and the fingers to an opening, and hold them there."""
        for j, v in zip(self.arm, q, strict=True):
            p.resetJointState(self.robot, j, float(v), 0.0, physicsClientId=self.cid)
        for j in self.fingers:
            p.resetJointState(self.robot, j, fingers, 0.0, physicsClientId=self.cid)
        self.hold_arm(q)
        self.open_fingers(fingers)

    def hold_arm(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Position-control torso+arm towards q (with feed-forward velocity qd)."""
        self.arm_target = np.asarray(q, dtype=float)
        self.arm_target_vel = np.zeros(len(self.arm)) if qd is None else np.asarray(qd, dtype=float)
        n = len(self.arm)
        cfg = self.config
        p.setJointMotorControlArray(
            self.robot, self.arm, p.POSITION_CONTROL,
            targetPositions=list(self.arm_target), targetVelocities=list(self.arm_target_vel),
            forces=[cfg.arm_max_force] * n, positionGains=[cfg.arm_position_gain] * n,
            velocityGains=[cfg.arm_velocity_gain] * n, physicsClientId=self.cid,
        )

    def arm_positions(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.robot, self.arm, physicsClientId=self.cid)])

    def arm_velocities(self) -> np.ndarray:
        return np.array([s[1] for s in p.getJointStates(self.robot, self.arm, physicsClientId=self.cid)])

    def finger_positions(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.robot, self.fingers, physicsClientId=self.cid)])

    def close_fingers(self, force: float, speed: float = 0.05) -> None:
        """Force control: the fingers close at ``speed`` until each pushes with ``force`` N."""
        p.setJointMotorControlArray(
            self.robot, self.fingers, p.VELOCITY_CONTROL, targetVelocities=[-speed, -speed],
            forces=[force, force], physicsClientId=self.cid,
        )
        self._grip_force, self._grip_speed, self._open = float(force), float(speed), None
        self._grip_prev = None

    def open_fingers(self, opening: float = FINGER_OPEN, force: float = 40.0, speed: float = 0.03) -> None:
        """Open to ``opening`` per finger at ``speed`` m/s (a fast opening kicks a standing object):
        the position target ramps from the current opening."""
        self._grip_force = None
        q = self.finger_positions()
        self._open = [q.copy(), float(opening), float(speed), float(force)]

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """(R_WL, p_WL) of a robot link's URDF frame."""
        s = p.getLinkState(self.robot, link, computeForwardKinematics=True, physicsClientId=self.cid)
        return quat_to_R(s[5]), np.array(s[4])

    def tcp_pose(self) -> np.ndarray:
        """T_WG: the palm frame moved TCP_FROM_PALM along its z axis (G shares the palm's axes)."""
        R, t = self.link_pose(self.palm)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t + TCP_FROM_PALM * R[:, 2]
        return T

    # ---- object ----------------------------------------------------------------------------
    def spawn_object(self, spec: ObjectSpec, R_WO: np.ndarray, p_WO: np.ndarray) -> int:
        """Create the object (removing any previous one) at pose (R_WO, p_WO)."""
        c = self.cid
        self.remove_object()
        quat = R_to_quat(R_WO)
        if spec.shape == "urdf":
            body = p.loadURDF(str(spec.urdf), list(p_WO), quat, physicsClientId=c)
            # an extra collision group bit lets the tactile ray casts see only the object
            for link in range(-1, p.getNumJoints(body, physicsClientId=c)):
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
        p.changeDynamics(
            body, -1, mass=spec.mass, lateralFriction=spec.friction, spinningFriction=spec.spinning_friction,
            rollingFriction=0.0, linearDamping=0.0, angularDamping=0.0, physicsClientId=c,
        )
        self.object, self.object_spec = body, spec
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

    # ---- sensors ---------------------------------------------------------------------------
    def pad_contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(normal force per pad (2,) in N, tangential force vectors per pad (2, 3) in W)."""
        fn, ft = np.zeros(2), np.zeros((2, 3))
        if self.object is None:
            return fn, ft
        for i, link in enumerate(self.pads):
            for c in p.getContactPoints(self.object, self.robot, -1, link, physicsClientId=self.cid):
                fn[i] += c[9]
                ft[i] += c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
        return fn, ft

    def pad_contact_forces(self) -> np.ndarray:
        """(2, 2): per pad [normal force, tangential force magnitude] between pad and object (N)."""
        fn, ft = self.pad_contacts()
        return np.stack([fn, np.linalg.norm(ft, axis=1)], axis=1)

    def tactile_forces(self) -> np.ndarray:
        """Noise-free per-taxel forces (2, 16, 16) in N."""
        out = np.zeros((2, 16, 16))
        if self.object is None:
            return out
        R_WO, p_WO = self.object_pose()
        fn, ft = self.pad_contacts()
        # shear crosstalk from the load the object puts on the gripper: the pads' *net* tangential
        # force, shared by the pads in contact. pybullet's per-pad friction forces also carry
        # internal forces that wind up between the pads (measured 3 -> 11 N per pad over 8 s of arm
        # motion while the object weighs 1 N), which a real foam sensor would not see.
        touching = fn > 0.0
        shear = self.sensor_config.shear_crosstalk * float(np.linalg.norm(ft.sum(axis=0))) / max(1, touching.sum())
        for i, (link, side) in enumerate(zip(self.pads, (+1, -1), strict=True)):
            if not touching[i]:
                continue
            R, t = self.link_pose(link)
            origins = t + self._pad_pts[i] @ R.T
            direction = R @ np.array([0.0, -side, 0.0])
            if self.primitives:
                gaps = ray_gaps(origins, direction, R_WO, p_WO, self.primitives)
            else:
                gaps = self._raycast_gaps(origins, direction)
            ind = indentation_image(gaps, self.sensor_config.supersample, self.sensor_config.compliance)
            out[i] = force_image(ind, fn[i] + shear)
        return out

    def _raycast_gaps(self, origins: np.ndarray, direction: np.ndarray, back: float = 0.01) -> np.ndarray:
        """Gaps by pybullet ray casts (URDF/mesh objects): rays start ``back`` m behind the pad."""
        start = origins - back * direction
        end = origins + 0.05 * direction
        res = p.rayTestBatch(start.tolist(), end.tolist(), collisionFilterMask=OBJECT_RAY_GROUP, physicsClientId=self.cid)
        gaps = np.full(len(origins), np.inf)
        for i, r in enumerate(res):
            if r[0] == self.object:
                gaps[i] = r[2] * (0.05 + back) - back
        return gaps

    def tactile(self) -> np.ndarray:
        """Sensor readings (2, 16, 16) float32 in [0, 1]: channel 0 left pad, 1 right pad."""
        return self.sensor.read(self.tactile_forces())

    def raw_wrench(self) -> np.ndarray:
        """Untared reaction wrench of the wrist F/T joint, in G axes (N, N m)."""
        return np.array(p.getJointState(self.robot, self.ft_joint, physicsClientId=self.cid)[2])

    def tare_wrench(self) -> None:
        self.ft_tare = self.raw_wrench()

    def wrench(self) -> np.ndarray:
        """Tared wrist wrench (6,) = [force (N); torque (N m)] in G axes."""
        return self.raw_wrench() - self.ft_tare

    def mocap(self) -> np.ndarray | None:
        """Tracked R^W_O' with the tracker's noise; None on a dropout."""
        if self.object is None or self.rng.random() < self.config.mocap_dropout:
            return None
        noise = axis_angle(self.rng.normal(size=3), self.rng.normal() * self.config.mocap_rotation_noise)
        return noise @ self.placing_frame_W()
