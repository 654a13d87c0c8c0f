"""The Robot protocol: the only way a behaviour touches hardware (or the simulator).

Joint vector q: ``kinematics.joint_names`` order (m for prismatic, rad for revolute joints).
Sensor reads return None when the stream is missing or older than the implementation's
staleness limit. Tactile frames are float32 ``pad_layout.shape`` in [0, 1]; the wrench is the
force (N) and torque (N m, about the origin of the kinematic model's wrist frame) the wrist exerts
on what the gripper holds, in G axes, gravity-compensated for the gripper itself and tared before
the grasp: a held object of weight W reads +W along +z_W (see :func:`carried_load`).
"""

from __future__ import annotations

from enum import Enum
from typing import Protocol, runtime_checkable

import numpy as np

from estimators.sensor_profile import PadLayout
from motion.kinematics import RobotModel
from motion.trajectory import JointTrajectory

STREAMS = ("joints", "tactile", "wrench", "mocap")


class MotionState(str, Enum):
    IDLE = "idle"
    RUNNING = "running"
    DONE = "done"
    STOPPED = "stopped"
    FAILED = "failed"


@runtime_checkable
class Robot(Protocol):
    kinematics: RobotModel
    pad_layout: PadLayout
    has_wrench: bool  # False for a robot without a wrist F/T sensor (contact then needs motion evidence)

    def now(self) -> float:
        """The robot's clock (s): simulated time in simulation, the node's clock over ROS."""

    def age(self, stream: str) -> float | None:
        """Seconds since the last message of ``stream`` (one of STREAMS), None if none arrived."""

    def joint_positions(self) -> np.ndarray | None:
        """Current q, or None if joint states are missing/stale."""

    def tactile(self) -> np.ndarray | None:
        """Latest pad images (2, rows, columns) float32 in [0, 1], or None."""

    def wrench(self) -> np.ndarray | None:
        """Latest tared wrist wrench (6,) in G, or None."""

    def mocap(self) -> np.ndarray | None:
        """Tracked R^W_O' of the object, or None (no tracker / dropout)."""

    def execute(self, trajectory: JointTrajectory) -> None:
        """Start following a joint trajectory (non-blocking; replaces any running one)."""

    def motion_state(self) -> tuple[MotionState, str]:
        """State of the last trajectory and a reason when it failed."""

    def stop(self) -> None:
        """Stop all motion now and hold: must work even when joint states are stale."""

    def open_gripper(self) -> None:
        """Start opening the gripper (non-blocking)."""

    def close_gripper(self) -> None:
        """Start closing the gripper with its grasp force (non-blocking): re-grip a falling object."""

    def gripper_is_open(self) -> bool:
        """True once the gripper has finished opening."""

    def gripper_opening(self) -> float | None:
        """m between the fingers' closed stops (the sum of the finger joints), None if unknown."""

    # Optional (looked up with getattr):
    # stops_late: bool  # True if stop() is a command that reaches the controller some joint states
    #     later (over ROS); the release then judges the support only once G stands still. Absent:
    #     stop() has taken effect when it returns (the in-process simulator).
    # A robot without loosen_grip skips the release's loose-grip test:
    # def loosen_grip(self, force: float) -> bool:
    #     """Keep the fingers where they are but squeeze with only ``force`` N; False if this
    #     gripper takes no force command (then nothing changed). ``close_gripper`` restores the grasp."""


def gripper_pose(robot: Robot, q: np.ndarray | None = None) -> np.ndarray | None:
    """T_WG from the kinematic model at q (default: the current joint positions)."""
    q = robot.joint_positions() if q is None else q
    return None if q is None else robot.kinematics.tcp_pose(q)


def carried_load(robot: Robot, wrench: np.ndarray | None, q: np.ndarray | None,
                 R_WG: np.ndarray | None = None) -> float | None:
    """The vertical load the wrist carries (N, the wrench's force along +z_W): W while holding an
    object of weight W in free air, 0 once the table carries it, -P while pressing it down by P.
    ``R_WG``: the gripper's orientation at q, where the caller has it (else from the kinematics)."""
    if wrench is None or q is None:
        return None
    if R_WG is None:
        R_WG = robot.kinematics.tcp_pose(q)[:3, :3]
    return float((R_WG @ np.asarray(wrench[:3], dtype=float))[2])
