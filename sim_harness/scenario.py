"""Hand-over scenarios: a plausible placing arm pose, an object at a random in-hand pose, a grasp.

In-hand pose (all in G): the object's centre sits between the pads; at theta = 0 its height axis
z_O lies along -z_G (placing face towards the fingertips, so the gripper would point straight
down to place it); theta rotates it about the grasp axis y_G within +-80 deg (the paper's 160 deg
range); the object slides along its own axis by ``axial`` and across it by ``lateral`` (m); small
tilts about x_G and z_G (rad) follow. The squeezed object axis y_O stays along y_G.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from motion import ik
from motion.description import FINGER_OPEN, TCP_FROM_PALM
from motion.errors import IKNotConvergedError
from motion.kinematics import RobotModel, default_model
from motion.rotation import axis_angle
from sim_harness.objects import ObjectSpec
from sim_harness.world import SimWorld

MAX_INHAND_ANGLE = np.radians(80.0)
PALM_CLEARANCE = TCP_FROM_PALM - 0.03 - 0.006  # m from G to the palm face, minus a margin
NOMINAL_SEED = np.array([0.30, 0.35, 0.55, -1.40, 2.10, -0.50, -0.70, -0.20])


@dataclass(frozen=True)
class ArmPose:
    """A placing pose of the gripper: TCP position (m, W), approach pitch below horizontal, yaw
    about z_W and roll about the approach (rad); ``q`` the joint configuration that realises it."""

    position: tuple[float, float, float]
    pitch: float
    yaw: float
    roll: float
    q: tuple[float, ...]


def gripper_rotation(pitch: float, yaw: float, roll: float) -> np.ndarray:
    """R^W_G with z_G pitched ``pitch`` below the horizontal towards ``yaw``, rolled by ``roll``."""
    z = np.array([np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)])
    y = axis_angle(z, roll) @ np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return np.column_stack([np.cross(y, z), y, z])


def planning_model() -> RobotModel:
    return default_model()


def solve_arm_pose(position, pitch: float, yaw: float, roll: float, torso: float = 0.30) -> ArmPose:
    """IK for a placing pose with the torso at ``torso`` m. Raises IKNotConvergedError."""
    model = planning_model()
    q0 = NOMINAL_SEED.copy()
    q0[0] = torso
    seeds = ik.default_seeds(model, q0, 20)
    opts = ik.IKOptions(locked=(0,), limit_margin=0.05, max_iterations=150)
    res = ik.solve_multi_seed(model, q0, gripper_rotation(pitch, yaw, roll), np.asarray(position), seeds, opts)
    return ArmPose(tuple(map(float, position)), pitch, yaw, roll, tuple(map(float, res.best.q)))


def random_arm_pose(rng: np.random.Generator) -> ArmPose:
    """A plausible placing pose in front of the robot above the table."""
    for _ in range(50):
        pos = (rng.uniform(0.55, 0.68), rng.uniform(-0.28, 0.0), rng.uniform(0.93, 1.0))
        try:
            return solve_arm_pose(
                pos, rng.uniform(np.radians(25), np.radians(55)), rng.uniform(np.radians(-25), np.radians(15)),
                rng.uniform(np.radians(-15), np.radians(15)),
            )
        except IKNotConvergedError:
            continue
    raise RuntimeError("no reachable placing pose found in 50 draws")


EVAL_POSE_PARAMS = (
    ((0.62, -0.15, 0.97), 40, -5, 0),
    ((0.58, -0.24, 0.95), 30, -20, 8),
    ((0.66, -0.06, 0.99), 50, 8, -8),
    ((0.64, -0.12, 0.96), 35, -10, -5),
    ((0.56, -0.20, 0.99), 45, 0, 10),
)


@lru_cache(maxsize=1)
def evaluation_arm_poses() -> tuple[ArmPose, ...]:
    """The five fixed placing poses of the evaluation protocol."""
    return tuple(solve_arm_pose(p, *np.radians([a, y, r])) for p, a, y, r in EVAL_POSE_PARAMS)


@dataclass(frozen=True)
class InHandPose:
    """See the module docstring. Angles in rad, offsets in m."""

    theta: float
    axial: float = 0.0
    lateral: float = 0.0
    tilt_x: float = 0.0
    tilt_z: float = 0.0

    def transform(self) -> tuple[np.ndarray, np.ndarray]:
        """(R_GO, p_GO) of the object frame in G before the grasp settles."""
        base = np.diag([-1.0, 1.0, -1.0])  # z_O -> -z_G, y_O -> y_G
        R = axis_angle([0, 0, 1], self.tilt_z) @ axis_angle([1, 0, 0], self.tilt_x) @ axis_angle([0, 1, 0], self.theta) @ base
        p = self.axial * R[:, 2] + self.lateral * R[:, 0]
        p[1] = 0.0
        return R, p


def fits_in_hand(spec: ObjectSpec, pose: InHandPose) -> bool:
    """The object must not reach the palm and must cross the pad centre region."""
    R, t = pose.transform()
    hx, hz = spec.size[0] / 2, spec.size[2] / 2
    corners = np.array([[sx * hx, 0, sz * hz] for sx in (-1, 1) for sz in (-1, 1)])
    zmin = (t + corners @ R.T)[:, 2].min()
    return bool(zmin > -PALM_CLEARANCE)


def sample_in_hand(spec: ObjectSpec, rng: np.random.Generator, theta: float | None = None) -> InHandPose:
    """A random in-hand pose (theta uniform in +-80 deg unless given) that fits in the hand."""
    for _ in range(100):
        th = rng.uniform(-MAX_INHAND_ANGLE, MAX_INHAND_ANGLE) if theta is None else theta
        pose = InHandPose(
            th, rng.uniform(-0.015, 0.015), rng.uniform(-0.008, 0.008),
            rng.uniform(-np.radians(3), np.radians(3)), rng.uniform(-np.radians(3), np.radians(3)),
        )
        if fits_in_hand(spec, pose):
            return pose
        if theta is not None:  # shrink offsets for a fixed angle
            pose = InHandPose(th)
            if fits_in_hand(spec, pose):
                return pose
    raise ValueError(f"{spec.name} does not fit in the hand at theta={theta}")


def protocol_angles(n: int, rng: np.random.Generator, jitter: bool = True) -> np.ndarray:
    """n in-hand angles spread over the 160 deg range (stratified, optionally jittered)."""
    u = (np.arange(n) + (rng.uniform(0, 1, n) if jitter else 0.5)) / n
    return -MAX_INHAND_ANGLE + 2 * MAX_INHAND_ANGLE * u


class GraspError(RuntimeError):
    """The simulated hand-over did not end in a stable two-pad grasp."""


@dataclass
class HandOver:
    spec: ObjectSpec
    arm_pose: ArmPose
    in_hand: InHandPose

    def params(self) -> dict:
        return {"object": self.spec.name, "arm_pose": asdict(self.arm_pose), "in_hand": asdict(self.in_hand)}


def perform_handover(world: SimWorld, ho: HandOver, settle: float = 0.5, close_timeout: float = 0.6) -> None:
    """Teleport the arm to the placing pose, tare the F/T sensor, put the object between the open
    fingers with gravity off, close under force control, switch gravity on and settle."""
    spec = ho.spec
    opening = min(FINGER_OPEN, spec.grasp_width / 2 + 0.006)
    world.remove_object()
    world.set_gravity(True)
    world.reset_arm(np.array(ho.arm_pose.q), fingers=opening)
    world.open_fingers(opening)
    world.step(30)
    world.tare_wrench()
    world.set_gravity(False)
    T = world.tcp_pose()
    R_GO, p_GO = ho.in_hand.transform()
    world.spawn_object(spec, T[:3, :3] @ R_GO, T[:3, :3] @ p_GO + T[:3, 3])
    world.close_fingers(spec.grip_force)
    steps = int(close_timeout / world.config.time_step)
    for _ in range(steps // 10):
        world.step(10)
        if np.all(world.pad_contact_forces()[:, 0] > 0.5 * spec.grip_force):
            break
    world.step(50)
    world.set_gravity(True)
    world.step(int(settle / world.config.time_step))
    f = world.pad_contact_forces()[:, 0]
    if not np.all(f > 0.2 * spec.grip_force):
        raise GraspError(f"grasp of {spec.name} failed: pad forces {f.round(2)} N")
