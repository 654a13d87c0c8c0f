"""PybulletRobot: the Robot protocol over a SimWorld. Trajectories are followed by the harness,
which calls :meth:`control` before every physics step."""

from __future__ import annotations

import numpy as np

from motion.description import FINGER_OPEN
from motion.kinematics import RobotModel, default_model
from motion.trajectory import JointTrajectory
from place_skill.robot import MotionState
from sim_harness.world import SimWorld


class PybulletRobot:
    """Robot protocol implementation. Fault hooks (used by ``sim_harness.faults``):
    ``tactile_dropout``, ``tactile_noise`` (extra std), ``stuck_joint`` (index into q or None)."""

    def __init__(self, world: SimWorld, kinematics: RobotModel | None = None, tracking_tolerance: float = 0.05):
        self.world = world
        self.kinematics = kinematics or default_model()
        self.tracking_tolerance = tracking_tolerance
        self._traj: JointTrajectory | None = None
        self._t0 = 0.0
        self._state = MotionState.IDLE
        self._why = ""
        self._open_since: float | None = None
        self.tactile_dropout = False
        self.tactile_noise = 0.0
        self.stuck_joint: int | None = None
        self._stuck_value: float | None = None
        self._noise = np.random.default_rng(99)

    # -- sensing ----------------------------------------------------------------------------
    def now(self) -> float:
        return self.world.time

    def joint_positions(self) -> np.ndarray:
        return self.world.arm_positions()

    def tactile(self) -> np.ndarray | None:
        if self.tactile_dropout:
            return None
        t = self.world.tactile()
        if self.tactile_noise > 0:
            t = np.clip(t + self.tactile_noise * self._noise.standard_normal(t.shape), 0, 1).astype(np.float32)
        return t

    def wrench(self) -> np.ndarray:
        return self.world.wrench()

    def mocap(self) -> np.ndarray | None:
        return self.world.mocap()

    def ground_truth_placing_normal(self) -> np.ndarray | None:
        return None if self.world.object is None else self.world.placing_normal_W()

    # -- acting -----------------------------------------------------------------------------
    def execute(self, trajectory: JointTrajectory) -> None:
        if tuple(trajectory.joint_names) != tuple(self.kinematics.joint_names):
            raise ValueError("trajectory joints do not match the robot's")
        self._traj, self._t0 = trajectory, self.world.time
        self._state, self._why = MotionState.RUNNING, ""

    def motion_state(self) -> tuple[MotionState, str]:
        return self._state, self._why

    def stop(self) -> None:
        q = self.world.arm_positions()
        if self._stuck_value is not None:
            q[self.stuck_joint] = self._stuck_value
        self.world.hold_arm(q)
        if self._state is MotionState.RUNNING:
            self._state, self._why = MotionState.STOPPED, "stopped"
        self._traj = None

    def open_gripper(self) -> None:
        self.world.open_fingers(FINGER_OPEN)
        self._open_since = self.world.time

    def gripper_is_open(self) -> bool:
        if self._open_since is None:
            return False
        q = self.world.finger_positions()
        return bool(np.all(q > FINGER_OPEN - 0.002) or self.world.time - self._open_since > 2.0)

    def close_gripper(self, force: float) -> None:
        self._open_since = None
        self.world.close_fingers(force)

    # -- called by the harness before each physics step ---------------------------------------
    def control(self) -> None:
        if self.stuck_joint is not None and self._stuck_value is None:
            self._stuck_value = float(self.world.arm_positions()[self.stuck_joint])
        if self._traj is None or self._state is not MotionState.RUNNING:
            if self._stuck_value is not None:
                q = self.world.arm_target.copy()
                q[self.stuck_joint] = self._stuck_value
                self.world.hold_arm(q)
            return
        t = self.world.time - self._t0
        q, qd = self._traj.sample(t)
        if self._stuck_value is not None:
            q[self.stuck_joint], qd[self.stuck_joint] = self._stuck_value, 0.0
        self.world.hold_arm(q, qd)
        if t >= self._traj.duration:
            err = np.abs(self.world.arm_positions() - self._traj.positions[-1]).max()
            if err > self.tracking_tolerance:
                if t > self._traj.duration + 1.0:
                    self._state, self._why = MotionState.FAILED, f"joint error {err:.3f} after the trajectory ended"
                    self._traj = None
                return
            self._state = MotionState.DONE
            self._traj = None
