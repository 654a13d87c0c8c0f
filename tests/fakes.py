"""A scripted robot for behaviour tests: kinematic trajectory following on a manual clock, pads
that read a line image, a wrist that carries the object's weight until the table takes it."""

from __future__ import annotations

import numpy as np

from estimators.sensor_profile import default_layout
from place_skill.robot import MotionState

Q_PLACE = np.array([0.30, 0.40, 0.58, -1.40, 2.10, -0.50, -0.70, -0.20])
WEIGHT = 1.0  # N
TABLE_STIFFNESS = 3000.0  # N/m between the object and the table (fake)


def line_image(theta: float, width: float = 0.6, level: float = 0.5) -> np.ndarray:
    idx = np.arange(16)
    X, Z = np.meshgrid(idx - 7.5, 7.5 - idx)
    d = np.array([-np.sin(theta), -np.cos(theta)])
    left = level * np.exp(-0.5 * ((X * d[1] - Z * d[0]) / width) ** 2)
    return np.stack([left, np.fliplr(left)]).astype(np.float32)


class FakeRobot:
    """``contact_height``: TCP height (m) at which the object meets the table (None: never);
    below it the table pushes back with TABLE_STIFFNESS, the wrist's load drops and the pads'
    pattern grows. ``tilt`` (rad): the object touches with an edge 8 cm below G and lies flat only
    once G has turned by that much about the contact (0: it lands flat; then any turn moves the
    table's reaction 15 mm towards the side going down). ``face_force`` (N) is added to the table
    force once the face lies flat and ``face_shift`` (m) is how far the reaction moves then."""

    has_wrench = True
    _model = None

    def __init__(self, q=Q_PLACE, theta: float = 0.4, contact_height: float | None = None, tilt: float = 0.0, seed: int = 0,
                 face_force: float = 0.0, face_shift: float = 0.015):
        if FakeRobot._model is None:
            from place_skill.robot_profile import load_robot_profile

            FakeRobot._model = load_robot_profile("tiago").kinematics()
        self.kinematics = FakeRobot._model
        self.pad_layout = default_layout()
        self.q = np.array(q, dtype=float)
        self.t = 0.0
        self.opening = 0.05  # m between the fingers (gripper_opening)
        self.falls_when_released = False  # the object is gone when the fingers close again
        self.theta = theta
        self.contact_height = contact_height
        self.tilt = tilt
        self.face_force, self.face_shift = face_force, face_shift
        self._R_contact = None
        self.image = None  # override the tactile image
        self.tactile_on = True
        self.wrench_on = True
        self.wrench_value = None  # override the wrench
        self.mocap_value = None
        self.traj = None
        self.t0 = 0.0
        self.state = MotionState.IDLE
        self.executed = []
        self.stops = 0
        self.opened_at = None
        self.closed = 0
        self.rng = np.random.default_rng(seed)

    # Robot protocol
    def now(self):
        return self.t

    def age(self, stream):
        return 0.0

    def joint_positions(self):
        return self.q.copy()

    def table_force(self) -> float:
        if self.contact_height is None:
            return 0.0
        T = self.kinematics.tcp_pose(self.q)
        f = max(0.0, (self.contact_height - T[2, 3]) * TABLE_STIFFNESS)
        return f + self.face_force if f > 0.0 and self._face_down(T)[0] else f

    def _face_down(self, T) -> tuple[bool, np.ndarray | None]:
        """(has G turned about the contact by more than the tilt, i.e. the face lies flat; the turn's axis)."""
        from motion.rotation import rotation_to_axis_angle

        if self._R_contact is None:
            return False, None
        n, turned = rotation_to_axis_angle(T[:3, :3] @ self._R_contact.T)
        return turned > max(self.tilt, 0.005), n

    def tactile(self):
        if not self.tactile_on:
            return None
        if self.image is not None:  # scripted, possibly invalid, image: delivered as it is
            return self.image.copy()
        img = line_image(self.theta) * (1.0 + 0.02 * self.table_force())
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)

    def wrench(self):
        if not self.wrench_on:
            return None
        if self.wrench_value is not None:
            return np.array(self.wrench_value, dtype=float)
        T = self.kinematics.tcp_pose(self.q)
        R_WG = T[:3, :3]
        F = self.table_force()
        held = not self.gripper_is_open()  # the fingers hold until fully open; then the wrist feels nothing
        force_W = np.array([0.0, 0.0, WEIGHT - F if held else 0.0])
        o = self.kinematics.wrist_pose(self.q)[:3, 3]
        torque_W = np.cross(self._reaction_point(T) - o, np.array([0.0, 0.0, -F if held else 0.0]))
        w = np.concatenate([R_WG.T @ force_W, R_WG.T @ torque_W])
        return w + np.array([0.01, 0.01, 0.01, 1e-4, 1e-4, 1e-4]) * self.rng.standard_normal(6)

    def _reaction_point(self, T) -> np.ndarray:
        if self.table_force() <= 0.0:
            self._R_contact = None
            return T[:3, 3]
        if self._R_contact is None:
            self._R_contact, self._P = T[:3, :3].copy(), T[:3, 3] - np.array([0.0, 0.0, 0.08])
        flat, n = self._face_down(T)
        if flat:  # the face carries the load: its centre is on the lowered side
            side = np.cross(n, [0.0, 0.0, 1.0])
            return self._P + self.face_shift * side / max(np.linalg.norm(side), 1e-9)
        return self._P

    def mocap(self):
        return self.mocap_value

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

    def close_gripper(self):
        self.closed += 1
        if self.opened_at is not None and self.falls_when_released:  # the fingers close on nothing
            self.opening -= 0.03
        self.opened_at = None

    def gripper_is_open(self):
        return self.opened_at is not None and self.t - self.opened_at >= 0.5

    def gripper_opening(self):
        return self.opening

    # test driver
    def advance(self, dt: float):
        self.t += dt
        if self.traj is not None and self.state is MotionState.RUNNING:
            self.q, _ = self.traj.sample(self.t - self.t0)
            if self.t - self.t0 >= self.traj.duration:
                self.state, self.traj = MotionState.DONE, None

    def true_placing_normal(self):
        R_WG = self.kinematics.tcp_pose(self.q)[:3, :3]
        return R_WG @ np.array([-np.sin(self.theta), 0, -np.cos(self.theta)])


def tick_until_done(root, robot: FakeRobot, dt: float = 0.01, max_ticks: int = 6000):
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
