"""Kinematic model over Pinocchio: TIAGo torso + 7-DoF arm with the TCP frame G.

Configuration vector q (8,): [torso_lift_joint (m), arm_1..arm_7 (rad)], in ``ARM_JOINTS`` order.
Poses are 4x4 homogeneous matrices T_WX (frame X in world W).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import yaml

from motion.description import ARM_JOINTS, TCP_FRAME, WRIST_FRAME, tiago_myrmex_urdf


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
            self.names,
            self.lower,
            self.upper,
            self.velocity * velocity_scale,
            self.acceleration * acceleration_scale,
        )

    def within(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        q = np.asarray(q)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))


def _load_limits_yaml(path: Path | None) -> dict:
    if path is None:
        text = resources.files("motion.description").joinpath("tiago_limits.yaml").read_text()
    else:
        text = Path(path).read_text()
    cfg = yaml.safe_load(text) or {}
    if "acceleration" not in cfg or not isinstance(cfg["acceleration"], dict):
        raise ValueError(f"limits file {path or 'tiago_limits.yaml'}: missing mapping 'acceleration'")
    return cfg


class RobotModel:
    """Pinocchio model of the planning chain (``joint_names``) with TCP frame G and the wrist frame.

    All other joints of the URDF (wheels, head, fingers) are locked at their neutral value.
    """

    def __init__(
        self,
        urdf: str | Path | None = None,
        joint_names: tuple[str, ...] = ARM_JOINTS,
        tcp_frame: str = TCP_FRAME,
        wrist_frame: str = WRIST_FRAME,
        limits_file: str | Path | None = None,
    ):
        urdf = Path(urdf) if urdf is not None else tiago_myrmex_urdf()
        full = pin.buildModelFromUrdf(str(urdf))
        missing = [n for n in joint_names if not full.existJointName(n)]
        if missing:
            raise ValueError(f"{urdf}: joints {missing} not in the model")
        lock = [
            full.getJointId(full.names[i])
            for i in range(1, full.njoints)
            if full.names[i] not in joint_names
        ]
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full))
        self.data = self.model.createData()
        order = [self.model.idx_qs[self.model.getJointId(n)] for n in joint_names]
        if order != list(range(len(joint_names))):
            raise ValueError(f"joint order of {urdf} differs from {joint_names}")
        self.joint_names = tuple(joint_names)
        self.nq = self.model.nq
        for f in (tcp_frame, wrist_frame):
            if not self.model.existFrame(f):
                raise ValueError(f"{urdf}: frame '{f}' not found")
        self.tcp_id = self.model.getFrameId(tcp_frame)
        self.wrist_id = self.model.getFrameId(wrist_frame)
        cfg = _load_limits_yaml(limits_file)
        acc = cfg["acceleration"]
        unknown = [n for n in joint_names if n not in acc]
        if unknown:
            raise ValueError(f"limits file: no acceleration limit for {unknown}")
        self.limits = JointLimits(
            self.joint_names,
            np.array(self.model.lowerPositionLimit, dtype=float),
            np.array(self.model.upperPositionLimit, dtype=float),
            np.array(self.model.velocityLimit, dtype=float),
            np.array([float(acc[n]) for n in joint_names]),
        )
        self.velocity_scale = float(cfg.get("velocity_scale", 1.0))

    def _check(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.nq,) or not np.all(np.isfinite(q)):
            raise ValueError(f"q must be {self.nq} finite values ({self.joint_names}), got {q}")
        return q

    def tcp_pose(self, q: np.ndarray) -> np.ndarray:
        """T_WG for configuration q."""
        q = self._check(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tcp_id].homogeneous.copy()

    def wrist_pose(self, q: np.ndarray) -> np.ndarray:
        """T_W,wrist for configuration q (the wrist F/T link)."""
        q = self._check(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.wrist_id].homogeneous.copy()

    def tcp_pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T_WG, J) with J (6, nq) the TCP Jacobian in LOCAL_WORLD_ALIGNED: rows [v; omega]."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J = pin.getFrameJacobian(
            self.model, self.data, self.tcp_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return self.data.oMf[self.tcp_id].homogeneous, J


_DEFAULT: RobotModel | None = None


def default_model() -> RobotModel:
    """The TIAGo + Myrmex model, built once per process (parsing the URDF costs ~0.2 s)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = RobotModel()
    return _DEFAULT
