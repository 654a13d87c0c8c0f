"""A scripted robot for behaviour tests: kinematic trajectory following on a manual clock."""

from __future__ import annotations

import numpy as np

from motion.kinematics import RobotModel
from place_skill.robot import MotionState

Q_PLACE = np.array([0.30, 0.40, 0.58, -1.40, 2.10, -0.50, -0.70, -0.20])


def line_image(theta: float, width: float = 0.6, level: float = 0.5) -> np.ndarray:
    idx = np.arange(16)
    X, Z = np.meshgrid(idx - 7.5, 7.5 - idx)
    d = np.array([-np.sin(theta), -np.cos(theta)])
    left = level * np.exp(-0.5 * ((X * d[1] - Z * d[0]) / width) ** 2)
    return np.stack([left, np.fliplr(left)]).astype(np.float32)


class FakeRobot:
    _model: RobotModel | None = None

    def __init__(self, q=Q_PLACE, theta: float = 0.4, contact_torso: float | None = None):
        if FakeRobot._model is None:
            FakeRobot._model = RobotModel()
        self.kinematics = FakeRobot._model
        self.q = np.array(q, dtype=float)
        self.t = 0.0
        self.theta = theta
        self.contact_torso = contact_torso  # tactile rises when the torso goes below this
        self.image = None  # override the tactile image
        self.tactile_on = True
        self.wrench_value = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
        self.mocap_value = None
        self.traj = None
        self.t0 = 0.0
        self.state = MotionState.IDLE
        self.executed = []
        self.stops = 0
        self.opened_at = None
        self.rng = np.random.default_rng(0)

    # Robot protocol
    def now(self):
        return self.t

    def joint_positions(self):
        return self.q.copy()

    def tactile(self):
        if not self.tactile_on:
            return None
        if self.image is not None:  # scripted, possibly invalid, image: delivered as it is
            return self.image.copy()
        img = line_image(self.theta)
        if self.contact_torso is not None and self.q[0] < self.contact_torso:
            img = img + 0.02
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)

    def wrench(self):
        return self.wrench_value

    def mocap(self):
        return self.mocap_value

    def ground_truth_placing_normal(self):
        R_WG = self.kinematics.tcp_pose(self.q)[:3, :3]
        return R_WG @ np.array([-np.sin(self.theta), 0, -np.cos(self.theta)])

    def execute(self, traj):
        self.traj, self.t0, self.state = traj, self.t, MotionState.RUNNING
        self.executed.append(traj)

    def motion_state(self):
        return self.state, ""

    def stop(self):
        self.stops += 1
        if self.state is MotionState.RUNNING:
            self.state = MotionState.STOPPED
        self.traj = None

    def open_gripper(self):
        self.opened_at = self.t

    def gripper_is_open(self):
        return self.opened_at is not None and self.t - self.opened_at >= 0.5

    # test driver
    def advance(self, dt: float):
        self.t += dt
        if self.traj is not None and self.state is MotionState.RUNNING:
            self.q, _ = self.traj.sample(self.t - self.t0)
            if self.t - self.t0 >= self.traj.duration:
                self.state, self.traj = MotionState.DONE, None


def tick_until_done(root, robot: FakeRobot, dt: float = 0.01, max_ticks: int = 5000):
    from py_trees.common import Status

    for _ in range(max_ticks):
        root.tick_once()
        if root.status in (Status.SUCCESS, Status.FAILURE):
            return root.status
        robot.advance(dt)
    return root.status


def tick_into_descent(root, robot: FakeRobot, seconds: float = 0.0, dt: float = 0.01, max_ticks: int = 3000) -> bool:
    """Tick until the descent (the second trajectory) has run for ``seconds``; True if it got there."""
    for _ in range(max_ticks):
        root.tick_once()
        robot.advance(dt)
        if len(robot.executed) == 2 and robot.t - robot.t0 >= seconds:
            return True
    return False
