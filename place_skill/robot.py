"""The Robot protocol: the only way a behaviour touches hardware (or the simulator).

Joint vector q: ``kinematics.joint_names`` order (TIAGo: torso m, arm_1..7 rad). Sensor reads return
None when the stream is missing or older than the implementation's staleness limit.
"""

from __future__ import annotations

from enum import Enum
from typing import Protocol, runtime_checkable

import numpy as np

from motion.kinematics import RobotModel
from motion.trajectory import JointTrajectory


class MotionState(str, Enum):
    IDLE = "idle"
    RUNNING = "running"
    DONE = "done"
    STOPPED = "stopped"
    FAILED = "failed"


@runtime_checkable
class Robot(Protocol):
    kinematics: RobotModel

    def now(self) -> float:
        """The robot's clock (s): simulated time in simulation, wall time on hardware."""

    def joint_positions(self) -> np.ndarray | None:
        """Current q, or None if joint states are missing/stale."""

    def tactile(self) -> np.ndarray | None:
        """Latest pad images (2, 16, 16) float32 in [0, 1], or None."""

    def wrench(self) -> np.ndarray | None:
        """Latest tared wrist wrench (6,) in G, or None."""

    def mocap(self) -> np.ndarray | None:
        """Tracked R^W_O' of the object, or None (no tracker / dropout)."""

    def ground_truth_placing_normal(self) -> np.ndarray | None:
        """z_p in W from ground truth (simulation), or None on real hardware."""

    def execute(self, trajectory: JointTrajectory) -> None:
        """Start following a joint trajectory (non-blocking; replaces any running one)."""

    def motion_state(self) -> tuple[MotionState, str]:
        """State of the last trajectory and a reason when it failed."""

    def stop(self) -> None:
        """Stop all motion now and hold the current configuration."""

    def open_gripper(self) -> None:
        """Start opening the gripper (non-blocking)."""

    def gripper_is_open(self) -> bool:
        """True once the gripper has finished opening."""


def gripper_pose(robot: Robot, q: np.ndarray | None = None) -> np.ndarray | None:
    """T_WG from the kinematic model at q (default: the current joint positions)."""
    q = robot.joint_positions() if q is None else q
    return None if q is None else robot.kinematics.tcp_pose(q)
