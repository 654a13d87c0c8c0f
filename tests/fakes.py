"""A scripted robot for behaviour tests: kinematic trajectory following on a manual clock, pads
that read a line image, a wrist that carries the object's weight until the table takes it."""

from __future__ import annotations

import numpy as np

from estimators.sensor_profile import default_layout
from place_skill.robot import MotionState

Q_PLACE = np.array([0.30, 0.40, 0.58, -1.40, 2.10, -0.50, -0.70, -0.20])
WEIGHT = 1.0  # N
TABLE_STIFFNESS = 3000.0  # N/m between the object and the table (fake)
FRICTION = 0.7  # kinetic friction coefficient of a sliding edge on the table
SLIDING = 0.002  # m/s: an edge moving slower sticks (a pivot about a point located a little off creeps)
EDGE_DEPTH = 0.08  # m the object's lowest point lies below G when it first touches (default)


def line_image(theta: float, width: float = 0.6, level: float = 0.5) -> np.ndarray:
    idx = np.arange(16)
    X, Z = np.meshgrid(idx - 7.5, 7.5 - idx)
    d = np.array([-np.sin(theta), -np.cos(theta)])
    left = level * np.exp(-0.5 * ((X * d[1] - Z * d[0]) / width) ** 2)
    return np.stack([left, np.fliplr(left)]).astype(np.float32)


class FakeRobot:
    """``contact_height``: TCP height (m) at which the object meets the table (None: never);
    below it the table pushes back with ``table_stiffness``, the wrist's load drops and the pads'
    pattern grows. ``tilt`` (rad): the object touches with an edge ``edge_depth`` below G and lies flat only
    once G has turned by that much about the contact (0: it lands flat; then any turn moves the
    table's reaction 15 mm towards the side going down). ``face_force`` (N) is added to the table
    force once the face lies flat and ``face_shift`` (m) is how far the reaction moves then;
    ``tilt_sense`` +-1: the face lies flat only after a turn that way about the horizontal y_G of
    the contact (0: either way). The hand (``kinematics.hand_points``) is rigid too: once its
    lowest point goes below the contact point's height the table pushes it back at its lowest
    point (``hand_low``: the lowest it came relative to the contact point, m). A sliding edge
    feels FRICTION: without it only the prior fixes the contact's height along the vertical force
    (force noise, ``force_noise``, uncorrelated with the torque's pulled it 17 mm off, measured)."""

    has_wrench = True
    _model = None

    def __init__(self, q=Q_PLACE, theta: float = 0.4, contact_height: float | None = None, tilt: float = 0.0, seed: int = 0,
                 face_force: float = 0.0, face_shift: float = 0.015, tilt_sense: int = 0,
                 force_noise: float = 0.01, edge_depth: float = EDGE_DEPTH, table_stiffness: float = TABLE_STIFFNESS,
                 stop_lag: float = 0.0):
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
        self.face_force, self.face_shift, self.tilt_sense = face_force, face_shift, tilt_sense
        self.hand_low = np.inf
        self._friction = np.zeros(2)  # the table's friction on a sliding edge per N of normal force (W x, y)
        self.force_noise = force_noise  # N (sigma); the torque's is 1e-4 N m
        self.edge_depth = edge_depth  # m the object's lowest point lies below G when it first touches
        self.table_stiffness = table_stiffness  # N/m
        self.stop_lag = stop_lag  # s a stop takes to reach the controller (over ROS: a few joint states)
        self.stops_late = stop_lag > 0.0  # the Robot protocol's optional flag
        self._stop_at = None  # while a stop is on its way: when it arrives (the trajectory runs on until then)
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
        f = max(0.0, (self.contact_height - self.edge_depth - self._edge(T)[2]) * self.table_stiffness)
        f = f + self.face_force if f > 0.0 and self._face_down(T)[0] else f
        return f + self._hand_force(T)[0]

    def _edge(self, T) -> np.ndarray:
        """The object's lowest point in W: EDGE_DEPTH below G until it touches, then rigid in G
        (it slides with G, and stays put while G turns about it)."""
        if self._R_contact is None:
            return T[:3, 3] - np.array([0.0, 0.0, self.edge_depth])
        return T[:3, :3] @ self._E_G + T[:3, 3]

    def _hand_force(self, T) -> tuple[float, np.ndarray]:
        """(N the table pushes the hand with, the hand's lowest point in W) once an edge touched."""
        from motion.hand_geometry import lowest_point

        pts = self.kinematics.hand_points
        if self._R_contact is None or not len(pts):
            return 0.0, T[:3, 3]
        low = lowest_point(T, pts)
        table = self.contact_height - self.edge_depth
        self.hand_low = min(self.hand_low, low - table)
        W = pts @ T[:3, :3].T + T[:3, 3]
        return max(0.0, (table - low) * self.table_stiffness), W[np.argmin(W[:, 2])]

    def _face_down(self, T) -> tuple[bool, np.ndarray | None]:
        """(has G turned about the contact by more than the tilt, i.e. the face lies flat; the turn's axis)."""
        from motion.rotation import rotation_to_axis_angle

        if self._R_contact is None:
            return False, None
        n, turned = rotation_to_axis_angle(T[:3, :3] @ self._R_contact.T)
        y = self._R_contact[:, 1] - self._R_contact[2, 1] * np.array([0.0, 0.0, 1.0])
        right_way = self.tilt_sense == 0 or self.tilt_sense * float(n @ y) > 0
        return turned > max(self.tilt, 0.005) and right_way, n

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
        table = np.array([*(self._friction * F), F]) if held else np.zeros(3)  # the table's push on the object
        force_W = np.array([0.0, 0.0, WEIGHT if held else 0.0]) - table
        o = self.kinematics.wrist_pose(self.q)[:3, 3]
        torque_W = np.cross(self._reaction_point(T) - o, -table)
        w = np.concatenate([R_WG.T @ force_W, R_WG.T @ torque_W])
        return w + np.array([*[self.force_noise] * 3, 1e-4, 1e-4, 1e-4]) * self.rng.standard_normal(6)

    def _reaction_point(self, T) -> np.ndarray:
        if self.table_force() <= 0.0:  # in the air; the object keeps the pose in the hand it touched with
            return T[:3, 3]
        if self._R_contact is None:
            self._R_contact, self._E_G = T[:3, :3].copy(), T[:3, :3].T @ np.array([0.0, 0.0, -self.edge_depth])
        flat, n = self._face_down(T)
        point = self._edge(T)
        if flat:  # the face carries the load: its centre is on the lowered side
            side = np.cross(n, [0.0, 0.0, 1.0])
            point = point + self.face_shift * side / max(np.linalg.norm(side), 1e-9)
        f_hand, hand = self._hand_force(T)
        F = self.table_force()
        return point + (hand - point) * min(1.0, f_hand / F)

    def mocap(self):
        return self.mocap_value

    def execute(self, traj):
        self.traj, self.t0, self.state, self._stop_at = traj, self.t, MotionState.RUNNING, None
        self.executed.append(traj)

    def motion_state(self):
        return self.state, ""

    def stop(self):
        """Reported STOPPED at once; the arm stops ``stop_lag`` s later (the trajectory runs on)."""
        self.stops += 1
        running = self.state is MotionState.RUNNING
        if running:
            self.state = MotionState.STOPPED
        if running and self.stop_lag > 0.0 and self.traj is not None:
            self._stop_at = self.t + self.stop_lag
        else:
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
        if self._stop_at is not None and self.t > self._stop_at:
            self.traj, self._stop_at = None, None
        if self.traj is not None and (self.state is MotionState.RUNNING or self._stop_at is not None):
            before = self._edge(self.kinematics.tcp_pose(self.q))
            self.q, _ = self.traj.sample(self.t - self.t0)
            slide = (self._edge(self.kinematics.tcp_pose(self.q)) - before)[:2]
            moving = self._R_contact is not None and np.linalg.norm(slide) > SLIDING * dt  # else it sticks
            self._friction = -FRICTION * slide / np.linalg.norm(slide) if moving else np.zeros(2)
            if self.t - self.t0 >= self.traj.duration:
                self.traj, self._stop_at = None, None
                if self.state is MotionState.RUNNING:
                    self.state = MotionState.DONE

    def true_placing_normal(self):
        R_WG = self.kinematics.tcp_pose(self.q)[:3, :3]
        return R_WG @ np.array([-np.sin(self.theta), 0, -np.cos(self.theta)])


def tick_until_done(root, robot: FakeRobot, dt: float = 0.01, max_ticks: int = 6000, on_tick=None):
    """Tick until SUCCESS or FAILURE; ``on_tick(root)`` runs after every tick."""
    from py_trees.common import Status

    for _ in range(max_ticks):
        root.tick_once()
        if on_tick is not None:
            on_tick(root)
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
