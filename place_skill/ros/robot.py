"""RosRobot: the Robot protocol over ROS 2 topics with standard messages.

In: ``sensor_msgs/JointState``, one ``sensor_msgs/Image`` (16x16, 32FC1, [0, 1]) per pad,
``geometry_msgs/WrenchStamped`` (tared, in G), optionally ``geometry_msgs/PoseStamped`` of the
object's placing frame from a motion-capture system (and, in simulation, ground truth).
Out: ``trajectory_msgs/JointTrajectory`` to the arm+torso controller and to the gripper controller.
Sensor streams use the sensor-data QoS; a message older than ``max_age`` counts as missing.
Callbacks only store the latest message; nothing here blocks the executor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from motion.description import FINGER_JOINTS, FINGER_OPEN
from motion.kinematics import RobotModel, default_model
from motion.trajectory import JointTrajectory as Trajectory
from place_skill.robot import MotionState
from place_skill.ros.conversions import image_to_pad, pose_to_R, trajectory_to_msg, wrench_to_array


@dataclass(frozen=True)
class RosTopics:
    """Topic names (TIAGo-like defaults; remap to your robot's)."""

    joint_states: str = "/joint_states"
    tactile_left: str = "/tactile/left/image"
    tactile_right: str = "/tactile/right/image"
    wrench: str = "/wrist_ft"
    mocap: str = "/mocap/object_pose"
    ground_truth: str = ""  # simulation only: PoseStamped of the placing frame
    arm_command: str = "/arm_torso_controller/joint_trajectory"
    gripper_command: str = "/gripper_controller/joint_trajectory"


class RosRobot:
    def __init__(self, node: Node, topics: RosTopics = RosTopics(), kinematics: RobotModel | None = None,
                 max_age: float = 0.1, gripper_open: float = FINGER_OPEN, gripper_open_time: float = 1.0,
                 tracking_tolerance: float = 0.05):
        self.node = node
        self.topics = topics
        self.kinematics = kinematics or default_model()
        self.max_age = max_age
        self.gripper_open_target = gripper_open
        self.gripper_open_time = gripper_open_time
        self.tracking_tolerance = tracking_tolerance
        self._latest: dict[str, tuple[float, object]] = {}
        q = qos_profile_sensor_data
        # sensor callbacks get their own reentrant group: with a multi-threaded executor they keep
        # arriving while a tree tick runs
        group = ReentrantCallbackGroup()

        def sub(msg_type, topic, key):
            node.create_subscription(msg_type, topic, lambda m: self._store(key, m), q, callback_group=group)

        sub(JointState, topics.joint_states, "joints")
        sub(Image, topics.tactile_left, "left")
        sub(Image, topics.tactile_right, "right")
        sub(WrenchStamped, topics.wrench, "wrench")
        if topics.mocap:
            sub(PoseStamped, topics.mocap, "mocap")
        if topics.ground_truth:
            sub(PoseStamped, topics.ground_truth, "truth")
        self._arm_pub = node.create_publisher(JointTrajectory, topics.arm_command, 10)
        self._grip_pub = node.create_publisher(JointTrajectory, topics.gripper_command, 10)
        self._traj: Trajectory | None = None
        self._t0 = 0.0
        self._state, self._why = MotionState.IDLE, ""
        self._open_since: float | None = None
        self.last_tactile_arrival: float | None = None  # arrival (s) of the older pad image last read

    # -- storage ----------------------------------------------------------------------------
    def _store(self, key: str, msg) -> None:
        t = self.now()
        self._latest[key] = (t, msg)

    def _fresh(self, key: str):
        item = self._latest.get(key)
        if item is None or self.now() - item[0] > self.max_age:
            return None
        return item[1]

    def age(self, key: str) -> float | None:
        """Seconds since the last message of a stream (joints, left, right, wrench, mocap), or None."""
        item = self._latest.get(key)
        return None if item is None else self.now() - item[0]

    # -- Robot protocol ---------------------------------------------------------------------
    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _joint_map(self) -> dict[str, float] | None:
        msg = self._fresh("joints")
        if msg is None:
            return None
        return dict(zip(msg.name, msg.position, strict=False))

    def joint_positions(self) -> np.ndarray | None:
        m = self._joint_map()
        if m is None or any(n not in m for n in self.kinematics.joint_names):
            return None
        return np.array([m[n] for n in self.kinematics.joint_names], dtype=float)

    def tactile(self) -> np.ndarray | None:
        left, right = self._fresh("left"), self._fresh("right")
        if left is None or right is None:
            return None
        try:
            out = np.stack([image_to_pad(left), image_to_pad(right)])
            self.last_tactile_arrival = min(self._latest["left"][0], self._latest["right"][0])
            return out
        except ValueError as exc:
            self.node.get_logger().warning(f"pad image rejected: {exc}", throttle_duration_sec=5.0)
            return None

    def wrench(self) -> np.ndarray | None:
        msg = self._fresh("wrench")
        return None if msg is None else wrench_to_array(msg)

    def mocap(self) -> np.ndarray | None:
        msg = self._fresh("mocap")
        return None if msg is None else pose_to_R(msg.pose)

    def ground_truth_placing_normal(self) -> np.ndarray | None:
        msg = self._fresh("truth")
        return None if msg is None else pose_to_R(msg.pose)[:, 2]

    def execute(self, trajectory: Trajectory) -> None:
        self._arm_pub.publish(trajectory_to_msg(trajectory))
        self._traj, self._t0 = trajectory, self.now()
        self._state, self._why = MotionState.RUNNING, ""

    def motion_state(self) -> tuple[MotionState, str]:
        if self._state is MotionState.RUNNING and self._traj is not None:
            t = self.now() - self._t0
            if t >= self._traj.duration:
                q = self.joint_positions()
                if q is not None and np.abs(q - self._traj.positions[-1]).max() <= self.tracking_tolerance:
                    self._state = MotionState.DONE
                elif t > self._traj.duration + 2.0:
                    self._state = MotionState.FAILED
                    self._why = "controller did not reach the trajectory's end" if q is not None else "no joint states"
        return self._state, self._why

    def stop(self) -> None:
        """Replace the running trajectory by a hold at the current positions."""
        q = self.joint_positions()
        if q is not None:
            msg = JointTrajectory()
            msg.joint_names = list(self.kinematics.joint_names)
            pt = JointTrajectoryPoint()
            pt.positions = [float(v) for v in q]
            pt.velocities = [0.0] * len(q)
            pt.time_from_start.nanosec = 50_000_000
            msg.points.append(pt)
            self._arm_pub.publish(msg)
        if self._state is MotionState.RUNNING:
            self._state, self._why = MotionState.STOPPED, "stopped"
        self._traj = None

    def open_gripper(self) -> None:
        msg = JointTrajectory()
        msg.joint_names = list(FINGER_JOINTS)
        pt = JointTrajectoryPoint()
        pt.positions = [self.gripper_open_target] * 2
        pt.time_from_start.sec = int(self.gripper_open_time)
        pt.time_from_start.nanosec = int((self.gripper_open_time % 1) * 1e9)
        msg.points.append(pt)
        self._grip_pub.publish(msg)
        self._open_since = self.now()

    def gripper_is_open(self) -> bool:
        if self._open_since is None:
            return False
        m = self._joint_map() or {}
        q = [m.get(n) for n in FINGER_JOINTS]
        opened = all(v is not None and v > self.gripper_open_target - 0.003 for v in q)
        return opened or self.now() - self._open_since > self.gripper_open_time + 2.0
