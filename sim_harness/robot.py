"""PybulletRobot: the Robot protocol over a SimWorld. Trajectories are followed by the harness,
which calls :meth:`control` before every physics step.

Fault hooks (used by ``sim_harness.faults``): ``tactile_filters`` and ``wrench_filters`` are
callables ``(frame, t) -> frame or None`` applied in order to every read (None = no data), and
``stuck_joint`` (an index into q, or None) stops that joint following commands.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from motion.trajectory import JointTrajectory
from place_skill.robot import MotionState
from sim_harness.world import SimWorld

Filter = Callable[[np.ndarray, float], "np.ndarray | None"]
GRIPPER_OPEN_TOLERANCE = 0.002  # m short of the open position that counts as open
GRIPPER_OPEN_TIMEOUT = 2.0  # s after which an opening counts as done (the fingers may rest on the object)


class PybulletRobot:
    has_wrench = True

    def __init__(self, world: SimWorld, tracking_tolerance: float = 0.05):
        self.world = world
        self.kinematics = world.profile.kinematics()
        self.pad_layout = world.sensors.layout
        self.tracking_tolerance = tracking_tolerance
        self._traj: JointTrajectory | None = None
        self._t0 = 0.0
        self._state = MotionState.IDLE
        self._why = ""
        self._open_since: float | None = None
        self._grip_force = 15.0
        self.tactile_filters: list[Filter] = []
        self.wrench_filters: list[Filter] = []
        self.stuck_joint: int | None = None
        self._stuck_value: float | None = None
        self.stop_count = 0

    # -- sensing ----------------------------------------------------------------------------
    def now(self) -> float:
        return self.world.time

    def age(self, stream: str) -> float | None:
        """Simulated sensors are sampled on demand: always fresh."""
        return 0.0

    def joint_positions(self) -> np.ndarray:
        return self.world.arm_positions()

    @staticmethod
    def _apply(frame, filters: list[Filter], t: float):
        for f in filters:
            if frame is None:
                return None
            frame = f(frame, t)
        return frame

    def tactile(self) -> np.ndarray | None:
        return self._apply(self.world.tactile(), self.tactile_filters, self.world.time)

    def wrench(self) -> np.ndarray | None:
        return self._apply(self.world.wrench(), self.wrench_filters, self.world.time)

    def mocap(self) -> np.ndarray | None:
        return self.world.sensors.mocap()

    # -- acting -----------------------------------------------------------------------------
    def execute(self, trajectory: JointTrajectory) -> None:
        if tuple(trajectory.joint_names) != tuple(self.kinematics.joint_names):
            raise ValueError("trajectory joints do not match the robot's")
        self._traj, self._t0 = trajectory, self.world.time
        self._state, self._why = MotionState.RUNNING, ""

    def motion_state(self) -> tuple[MotionState, str]:
        return self._state, self._why

    def stop(self) -> None:
        self.stop_count += 1
        q = self.world.arm_positions()
        if self._stuck_value is not None:
            q[self.stuck_joint] = self._stuck_value
        self.world.hold_arm(q)
        if self._state is MotionState.RUNNING:
            self._state, self._why = MotionState.STOPPED, "stopped"
        self._traj = None

    def open_gripper(self) -> None:
        self.world.fingers.open()
        self._open_since = self.world.time

    def close_gripper(self, force: float | None = None) -> None:
        self._open_since = None
        self.world.fingers.close(self._grip_force if force is None else force)

    def set_grip_force(self, force: float) -> None:
        self._grip_force = float(force)

    def loosen_grip(self, force: float) -> bool:
        """Squeeze with ``force`` N where the fingers are (the grasp force stays for ``close_gripper``)."""
        self._open_since = None
        self.world.fingers.close(float(force))
        return True

    def gripper_is_open(self) -> bool:
        if self._open_since is None:
            return False
        q = self.world.fingers.positions()
        opened = np.all(q > self.world.profile.gripper.open - GRIPPER_OPEN_TOLERANCE)
        return bool(opened or self.world.time - self._open_since > GRIPPER_OPEN_TIMEOUT)

    def gripper_opening(self) -> float | None:
        return float(np.sum(self.world.fingers.positions()))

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
