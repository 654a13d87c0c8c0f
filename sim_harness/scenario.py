"""Hand-over scenarios: a plausible placing arm pose, an object at a random in-hand pose, a grasp.

In-hand pose (all in G): the object's centre sits between the pads; at theta = 0 its height axis
z_O lies along -z_G (placing face towards the fingertips, so the gripper would point straight
down to place it); theta rotates it about the grasp axis y_G within +-80 deg (the paper's 160 deg
range); the object slides along its own axis by ``axial`` and across it by ``lateral`` (m); small
tilts about x_G and z_G (rad) follow. The squeezed object axis y_O stays along y_G.
Placing poses come from the robot profile's ``scenario`` section.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from motion import ik
from motion.errors import IKNotConvergedError
from motion.rotation import axis_angle
from place_skill.robot_profile import PlacingPose, RobotProfile
from sim_harness.objects import ObjectSpec
from sim_harness.world import SimWorld

MAX_INHAND_ANGLE = np.radians(80.0)
GRASP_MARGIN = 0.006  # m of opening beyond the object's width before the fingers close


class ObjectDoesNotFitError(ValueError):
    """The object cannot be held by this robot's gripper (too wide, or reaching the palm)."""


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


def solve_arm_pose(profile: RobotProfile, position, pitch: float, yaw: float, roll: float) -> ArmPose:
    """IK for a placing pose from the profile's nominal seed (a lift joint stays at its nominal
    value). Raises IKNotConvergedError."""
    model = profile.kinematics()
    q0 = np.array(profile.scenario.nominal_seed)
    seeds = ik.default_seeds(model, q0, 20)
    locked = () if model.lift_index is None else (model.lift_index,)
    opts = ik.IKOptions(locked=locked, limit_margin=0.05, max_iterations=150)
    res = ik.solve_multi_seed(model, q0, gripper_rotation(pitch, yaw, roll), np.asarray(position), seeds, opts)
    return ArmPose(tuple(map(float, position)), pitch, yaw, roll, tuple(map(float, res.best.q)))


def _solve(profile: RobotProfile, pose: PlacingPose) -> ArmPose:
    return solve_arm_pose(profile, pose.position, *np.radians([pose.pitch_deg, pose.yaw_deg, pose.roll_deg]))


def random_arm_pose(profile: RobotProfile, rng: np.random.Generator) -> ArmPose:
    """A plausible placing pose in front of the robot above the table (the profile's ranges)."""
    sc = profile.scenario
    for _ in range(50):
        pos = tuple(rng.uniform(lo, hi) for lo, hi in sc.random_position)
        angles = [np.radians(rng.uniform(*r)) for r in (sc.random_pitch_deg, sc.random_yaw_deg, sc.random_roll_deg)]
        try:
            return solve_arm_pose(profile, pos, *angles)
        except IKNotConvergedError:
            continue
    raise RuntimeError(f"no reachable placing pose found in 50 draws for robot {profile.name!r}")


_EVAL: dict[str, tuple[ArmPose, ...]] = {}


def evaluation_arm_poses(profile: RobotProfile) -> tuple[ArmPose, ...]:
    """The fixed placing poses of the evaluation protocol (computed once per process and robot)."""
    key = f"{profile.source}:{profile.name}"
    if key not in _EVAL:
        _EVAL[key] = tuple(_solve(profile, pose) for pose in profile.scenario.evaluation_poses)
    return _EVAL[key]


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


def check_fits_gripper(spec: ObjectSpec, profile: RobotProfile) -> None:
    """Raise ObjectDoesNotFitError when the object is wider than the gripper opens."""
    width = 2 * profile.gripper.open
    if spec.grasp_width + GRASP_MARGIN > width + 1e-9:
        raise ObjectDoesNotFitError(
            f"object {spec.name!r}: grasp width {spec.grasp_width:.3f} m exceeds the gripper opening of robot "
            f"{profile.name!r} ({width:.3f} m, {GRASP_MARGIN * 1000:.0f} mm margin needed)"
        )


def fits_in_hand(spec: ObjectSpec, pose: InHandPose, palm_clearance: float) -> bool:
    """The object must not reach the palm (``palm_clearance`` m from G along -z_G)."""
    R, t = pose.transform()
    hx, hz = spec.size[0] / 2, spec.size[2] / 2
    corners = np.array([[sx * hx, 0, sz * hz] for sx in (-1, 1) for sz in (-1, 1)])
    zmin = (t + corners @ R.T)[:, 2].min()
    return bool(zmin > -palm_clearance)


def placing_protrusion(spec: ObjectSpec, pose: InHandPose, fingers: tuple[float, float, float, float, float]) -> float:
    """m by which the object's placing face, once turned to face the table, reaches below the
    fingers' lowest point (negative: the fingertips meet the table first and no lowering can put
    the object down). ``fingers``: ``motion.description.finger_extent`` of the gripper."""
    R, t = pose.transform()
    d = -R[:, 2]  # the placing face's outward normal in G: straight down once aligned
    face = float((t - R[:, 2] * spec.size[2] / 2) @ d)
    x_lo, x_hi, z_lo, z_hi, thick = fingers
    y = spec.grasp_width / 2 + thick
    corners = np.array([[x, sy * y, z] for x in (x_lo, x_hi) for sy in (-1, 1) for z in (z_lo, z_hi)])
    return face - float((corners @ d).max())


def make_placeable(spec: ObjectSpec, pose: InHandPose, fingers: tuple[float, float, float, float, float],
                   protrusion: float) -> InHandPose:
    """``pose`` slid along the object's axis towards the fingertips until its placing face reaches
    ``protrusion`` m below the fingers (unchanged if it already does). Raises ObjectDoesNotFitError
    when the object's centre would leave the fingers' faces by then (it would no longer be held)."""
    short = protrusion - placing_protrusion(spec, pose, fingers)
    if short <= 0:
        return pose
    moved = InHandPose(pose.theta, pose.axial - short, pose.lateral, pose.tilt_x, pose.tilt_z)
    _, t = moved.transform()
    x_lo, x_hi, z_lo, z_hi, _ = fingers
    if not (x_lo < t[0] < x_hi and z_lo < t[2] < z_hi):
        raise ObjectDoesNotFitError(f"object {spec.name!r} at theta={np.degrees(pose.theta):.1f} deg cannot reach "
                                    f"{1000 * protrusion:.0f} mm beyond the fingertips while held between them")
    return moved


def sample_in_hand(spec: ObjectSpec, rng: np.random.Generator, theta: float | None, palm_clearance: float) -> InHandPose:
    """A random in-hand pose (theta uniform in +-80 deg unless given) that fits in the hand.
    Raises ObjectDoesNotFitError when none does."""
    for _ in range(100):
        th = rng.uniform(-MAX_INHAND_ANGLE, MAX_INHAND_ANGLE) if theta is None else theta
        pose = InHandPose(
            th, rng.uniform(-0.015, 0.015), rng.uniform(-0.008, 0.008),
            rng.uniform(-np.radians(3), np.radians(3)), rng.uniform(-np.radians(3), np.radians(3)),
        )
        if fits_in_hand(spec, pose, palm_clearance):
            return pose
        if theta is not None:  # shrink offsets for a fixed angle
            pose = InHandPose(th)
            if fits_in_hand(spec, pose, palm_clearance):
                return pose
    at = "any in-hand angle" if theta is None else f"theta={np.degrees(theta):.1f} deg"
    raise ObjectDoesNotFitError(f"object {spec.name!r} does not fit in the hand at {at} (it would reach the palm)")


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
    fingers with gravity off, close under force control, switch gravity on and settle. A new grasp
    draws the pads' per-grasp misalignment. Raises GraspError, ObjectDoesNotFitError."""
    spec = ho.spec
    check_fits_gripper(spec, world.profile)
    opening = min(world.profile.gripper.open, spec.grasp_width / 2 + GRASP_MARGIN)
    world.remove_object()
    world.set_gravity(True)
    world.reset_arm(np.array(ho.arm_pose.q), fingers=opening)
    world.step(30)
    world.sensors.tare_wrench()
    world.set_gravity(False)
    T = world.tcp_pose()
    R_GO, p_GO = ho.in_hand.transform()
    world.spawn_object(spec, T[:3, :3] @ R_GO, T[:3, :3] @ p_GO + T[:3, 3])
    world.sensors.pad.new_grasp(world.rng)
    world.fingers.close(min(spec.grip_force, world.profile.gripper.max_grip_force))
    steps = int(close_timeout / world.config.time_step)
    for _ in range(steps // 10):
        world.step(10)
        if np.all(world.sensors.pad_contact_forces()[:, 0] > 0.5 * spec.grip_force):
            break
    world.step(50)
    world.set_gravity(True)
    world.step(int(settle / world.config.time_step))
    f = world.sensors.pad_contact_forces()[:, 0]
    if not np.all(f > 0.2 * spec.grip_force):
        raise GraspError(f"grasp of {spec.name} failed: pad forces {f.round(2)} N")
