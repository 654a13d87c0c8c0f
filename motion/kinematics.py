"""Kinematic model over Pinocchio: the planning chain of one robot with the TCP frame G.

Configuration vector q: the planning joints in ``joint_names`` order (m for prismatic, rad for
revolute joints). ``lift_index`` names the joint used for the descent when the robot has one
(TIAGo's torso), else None (the descent is a Cartesian motion). Poses are 4x4 matrices T_WX.
The robot's facts (URDF, joints, limits) come from a robot profile (``place_skill.robot_profile``).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from motion.errors import PlanningCancelled
from motion.hand_geometry import collision_box_corners


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits in ``names`` order: position (lower, upper), velocity, acceleration."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def scaled(self, velocity_scale: float = 1.0, acceleration_scale: float = 1.0) -> JointLimits:
        if not (0.0 < velocity_scale <= 1.0 and 0.0 < acceleration_scale <= 1.0):
            raise ValueError("limit scales must lie in (0, 1]")
        return JointLimits(
            self.names, self.lower, self.upper, self.velocity * velocity_scale, self.acceleration * acceleration_scale,
        )

    def within(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


class RobotModel:
    """Pinocchio model of the planning chain (``joint_names``) with TCP frame G and the wrist frame.

    All other joints of the URDF (wheels, head, fingers) are locked at their neutral value.
    ``acceleration``: limit per planning joint (URDFs rarely give one); ``velocity``: optional
    overrides of the URDF's velocity limits; ``velocity_scale``: fraction of the velocity limits the
    planner uses while an object is held; ``hand_links``: the gripper's links whose collision
    boxes make up ``hand_points``, their corners in G (m, empty if none given)."""

    def __init__(
        self,
        urdf: str | Path,
        joint_names: Sequence[str],
        tcp_frame: str,
        wrist_frame: str,
        acceleration: Mapping[str, float],
        velocity: Mapping[str, float] | None = None,
        velocity_scale: float = 1.0,
        lift_joint: str | None = None,
        hand_links: Sequence[str] = (),
    ):
        urdf = Path(urdf)
        full = pin.buildModelFromUrdf(str(urdf))
        joint_names = tuple(joint_names)
        missing = [n for n in joint_names if not full.existJointName(n)]
        if missing:
            raise ValueError(f"{urdf}: joints {missing} not in the model")
        lock = [full.getJointId(full.names[i]) for i in range(1, full.njoints) if full.names[i] not in joint_names]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full))
        self.data = self.model.createData()
        order = [self.model.idx_qs[self.model.getJointId(n)] for n in joint_names]
        if order != list(range(len(joint_names))):
            raise ValueError(f"{urdf}: planning joints must be listed in chain order, got {joint_names}")
        if self.model.nq != len(joint_names):
            raise ValueError(f"{urdf}: planning joints must have one position each (no continuous or free joints)")
        self.joint_names = joint_names
        self.nq = self.model.nq
        for f in (tcp_frame, wrist_frame):
            if not self.model.existFrame(f):
                raise ValueError(f"{urdf}: frame '{f}' not found")
        self.tcp_id = self.model.getFrameId(tcp_frame)
        self.wrist_id = self.model.getFrameId(wrist_frame)
        unknown = [n for n in joint_names if n not in acceleration]
        if unknown:
            raise ValueError(f"no acceleration limit for {unknown}")
        vel = np.array(self.model.velocityLimit, dtype=float)
        for n, v in (velocity or {}).items():
            vel[joint_names.index(n)] = float(v)
        if not np.all(vel > 0):
            raise ValueError(f"{urdf}: every planning joint needs a positive velocity limit (URDF or profile)")
        self.limits = JointLimits(
            joint_names,
            np.array(self.model.lowerPositionLimit, dtype=float),
            np.array(self.model.upperPositionLimit, dtype=float),
            vel,
            np.array([float(acceleration[n]) for n in joint_names]),
        )
        if not (0.0 < velocity_scale <= 1.0):
            raise ValueError("velocity_scale must lie in (0, 1]")
        self.velocity_scale = float(velocity_scale)
        if lift_joint is not None and lift_joint not in joint_names:
            raise ValueError(f"lift joint {lift_joint!r} is not a planning joint")
        self.lift_index: int | None = None if lift_joint is None else joint_names.index(lift_joint)
        self.hand_points = self._hand_points(urdf, tuple(hand_links))
        self.cancelled: Callable[[], bool] | None = None  # a planning twin's withdrawal flag (with_own_data)

    def _hand_points(self, urdf: Path, links: tuple[str, ...]) -> np.ndarray:
        """The corners of ``links``' collision boxes in G (N, 3), the hand being rigid in G."""
        if not links:
            return np.zeros((0, 3))
        q = pin.neutral(self.model)
        pin.framesForwardKinematics(self.model, self.data, q)
        T_GW = self.data.oMf[self.tcp_id].inverse()
        pts = []
        for link, corners in collision_box_corners(urdf, links).items():
            if not self.model.existFrame(link):
                raise ValueError(f"{urdf}: hand link {link!r} is not in the model")
            T = (T_GW * self.data.oMf[self.model.getFrameId(link)]).homogeneous
            pts.append(corners @ T[:3, :3].T + T[:3, 3])
        return np.vstack(pts)

    def with_own_data(self, cancelled: Callable[[], bool] | None = None) -> RobotModel:
        """This model with a Pinocchio Data of its own, for planning on another thread while this
        one computes poses: Pinocchio's algorithms write into their Data (the Model is only read),
        and two threads sharing one Data can read each other's configuration's poses.
        ``cancelled``: polled by the planners' iterations (:meth:`check_cancelled`); once it
        returns True a plan on the twin raises ``PlanningCancelled`` within one IK iteration."""
        twin = copy.copy(self)
        twin.data = self.model.createData()
        twin.cancelled = cancelled
        return twin

    def check_cancelled(self) -> None:
        """Raise ``PlanningCancelled`` if this model's plan has been withdrawn (``with_own_data``)."""
        if self.cancelled is not None and self.cancelled():
            raise PlanningCancelled("the plan was withdrawn before it finished")

    def _check(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.nq,) or not all(map(math.isfinite, q.tolist())):  # 7x cheaper than np.isfinite here
            raise ValueError(f"q must be {self.nq} finite values ({self.joint_names}), got {q}")
        return q

    def tcp_pose(self, q: np.ndarray) -> np.ndarray:
        """T_WG for configuration q (a new array, not a view of the model's data)."""
        q = self._check(q)
        # the joints, then this one frame: bit for bit what framesForwardKinematics gives, at half its cost
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.tcp_id).homogeneous

    def wrist_pose(self, q: np.ndarray) -> np.ndarray:
        """T_W,wrist for configuration q (the wrist F/T link)."""
        q = self._check(q)
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.wrist_id).homogeneous

    def tcp_pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T_WG, J) with J (6, nq) the TCP Jacobian in LOCAL_WORLD_ALIGNED: rows [v; omega]."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(self.model, self.data, self.tcp_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return self.data.oMf[self.tcp_id].homogeneous, J
