"""RosRobot: the Robot protocol over ROS 2 topics with standard messages, for any robot profile.

In: ``sensor_msgs/JointState``, one ``sensor_msgs/Image`` per pad (32FC1, the sensor profile's
rows x columns, values in [0, 1]), ``geometry_msgs/WrenchStamped`` (in G, tared with the gripper
empty), optionally ``geometry_msgs/PoseStamped`` of the object's placing frame (motion capture).
Out: ``trajectory_msgs/JointTrajectory`` to the arm (with lift) controller and to the gripper
controller. Topic names are relative (``-r __ns:=/robot1`` moves all of them). Sensor streams use
the sensor-data QoS; a message older than ``max_age`` s on the node's clock (sim time with
``use_sim_time``) counts as missing. Callbacks only store the latest message and never block.

``stop()`` always commands a hold: at the latest joint positions, fresh or not (a stale stream is
when stopping matters most); only before the first joint state ever arrived is there nothing to
hold and it says so in the log.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from estimators.sensor_profile import PadLayout
from motion.trajectory import JointTrajectory as Trajectory
from place_skill.robot import MotionState
from place_skill.robot_profile import RobotProfile
from place_skill.ros.conversions import image_to_pad, pose_to_R, trajectory_to_msg, wrench_to_array

TRACKING_TOLERANCE = 0.05  # rad (m for a lift joint) between the trajectory's end and where the robot ended
END_GRACE = 2.0  # s past a trajectory's end before it counts as not reached
GRIPPER_OPEN_TIME = 1.0  # s the opening command takes
GRIPPER_TOLERANCE = 0.003  # m per finger within which the gripper counts as open


@dataclass(frozen=True)
class RosTopics:
    """Topic names, relative to the node's namespace. Empty ``wrench``/``mocap``: no such sensor."""

    joint_states: str = "joint_states"
    tactile_left: str = "tactile/left/image"
    tactile_right: str = "tactile/right/image"
    wrench: str = "wrist_ft"
    mocap: str = "mocap/object_pose"
    arm_command: str = "arm_controller/joint_trajectory"
    gripper_command: str = "gripper_controller/joint_trajectory"

    @classmethod
    def for_profile(cls, profile: RobotProfile, **overrides: str) -> RosTopics:
        """The profile's names for joint states and commands; ``overrides`` with '' are ignored
        for those (keep the profile's) and kept for the optional sensors (none)."""
        base = cls(joint_states=profile.ros.joint_states, arm_command=profile.ros.arm_command,
                   gripper_command=profile.ros.gripper_command)
        kept = {k: v for k, v in overrides.items() if v or k in ("wrench", "mocap")}
        return cls(**{**base.__dict__, **kept})


def _positions(msg: JointState, names: list[str]) -> np.ndarray | None:
    """The positions of ``names`` in a joint state (in that order), None if one is missing."""
    m = dict(zip(msg.name, msg.position, strict=False))
    return np.array([m[n] for n in names], dtype=float) if all(n in m for n in names) else None


class RosRobot:
    def __init__(self, node: Node, profile: RobotProfile, topics: RosTopics | None = None, max_age: float = 0.1,
                 layout: PadLayout | None = None):
        self.node = node
        self.profile = profile
        self.topics = topics or RosTopics.for_profile(profile)
        self.kinematics = profile.kinematics()
        self.pad_layout = layout or profile.sensor.layout
        self.max_age = max_age
        self.has_wrench = bool(self.topics.wrench)
        self.stops_late = True  # stop() is a message: the controller stops some joint states later
        names = profile.ros
        self._arm_names = [names.ros_name(j) for j in self.kinematics.joint_names]
        self._finger_names = [names.ros_name(j) for j in profile.gripper.finger_joints]
        self._latest: dict[str, tuple[float, object]] = {}
        self._received = {"left": 0, "right": 0}  # pad images accepted so far
        self._lock = threading.Lock()
        self.rejected: str | None = None  # why the last pad image was refused (for diagnostics)
        self.rejected_at: float | None = None
        group = ReentrantCallbackGroup()  # with a multi-threaded executor sensors never wait for a tick
        q = qos_profile_sensor_data

        def sub(msg_type, topic, key):
            node.create_subscription(msg_type, topic, lambda m: self._store(key, m), q, callback_group=group)

        sub(JointState, self.topics.joint_states, "joints")
        sub(Image, self.topics.tactile_left, "left")
        sub(Image, self.topics.tactile_right, "right")
        if self.topics.wrench:
            sub(WrenchStamped, self.topics.wrench, "wrench")
        if self.topics.mocap:
            sub(PoseStamped, self.topics.mocap, "mocap")
        self._arm_pub = node.create_publisher(JointTrajectory, self.topics.arm_command, 10)
        self._grip_pub = node.create_publisher(JointTrajectory, self.topics.gripper_command, 10)
        self._traj: Trajectory | None = None
        self._t0 = 0.0
        self._state, self._why = MotionState.IDLE, ""
        self._open_since: float | None = None
        self.last_tactile_arrival: float | None = None  # arrival (s) of the older pad image last read

    @classmethod
    def from_parameters(cls, node: Node, profile: RobotProfile, prm: dict) -> RosRobot:
        """The robot of the skill node's parameters: ``sensor`` ('' = the profile's), ``sensor_max_age``
        and ``topics.<name>`` ('' = the profile's)."""
        layout = None
        if prm.get("sensor"):
            from estimators.sensor_profile import load_sensor_profile

            layout = load_sensor_profile(prm["sensor"]).layout
        topics = RosTopics.for_profile(profile, **{k: prm[f"topics.{k}"] for k in RosTopics.__dataclass_fields__})
        return cls(node, profile, topics, prm["sensor_max_age"], layout)

    # -- storage ----------------------------------------------------------------------------
    def _store(self, key: str, msg) -> None:
        t = self.now()
        if key in ("left", "right"):  # decode on arrival: a bad image is reported even while idle
            try:
                msg = image_to_pad(msg, self.pad_layout.rows, self.pad_layout.columns)
            except ValueError as exc:
                self.rejected, self.rejected_at = f"{key} pad: {exc}", t
                self.node.get_logger().warning(f"pad image rejected: {key} pad: {exc}", throttle_duration_sec=5.0)
                return
        with self._lock:
            self._latest[key] = (t, msg)
            if key in self._received:
                self._received[key] += 1

    def _fresh(self, key: str):
        with self._lock:
            item = self._latest.get(key)
        if item is None or self.now() - item[0] > self.max_age:
            return None
        return item[1]

    def age(self, key: str) -> float | None:
        """Seconds since the last message of a stream (joints, left, right, wrench, mocap), or None."""
        with self._lock:
            item = self._latest.get(key)
        return None if item is None else self.now() - item[0]

    # -- Robot protocol ---------------------------------------------------------------------
    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def joint_positions(self) -> np.ndarray | None:
        msg = self._fresh("joints")
        return None if msg is None else _positions(msg, self._arm_names)

    def tactile(self) -> np.ndarray | None:
        left, right = self._fresh("left"), self._fresh("right")
        if left is None or right is None:
            return None
        out = np.stack([left, right])
        with self._lock:
            self.last_tactile_arrival = min(self._latest["left"][0], self._latest["right"][0])
        return out

    def pad_images_received(self) -> tuple[int, int]:
        """How many (accepted) left and right pad images have arrived since start-up: a new image
        is one that raised its count (arrival times can repeat while the sim clock stands)."""
        with self._lock:
            return self._received["left"], self._received["right"]

    def wrench(self) -> np.ndarray | None:
        msg = self._fresh("wrench") if self.has_wrench else None
        return None if msg is None else wrench_to_array(msg)

    def mocap(self) -> np.ndarray | None:
        msg = self._fresh("mocap")
        return None if msg is None else pose_to_R(msg.pose)

    def execute(self, trajectory: Trajectory) -> None:
        msg = trajectory_to_msg(trajectory)
        msg.joint_names = list(self._arm_names)
        self._arm_pub.publish(msg)
        self._traj, self._t0 = trajectory, self.now()
        self._state, self._why = MotionState.RUNNING, ""

    def motion_state(self) -> tuple[MotionState, str]:
        """Completion is judged on the node's clock (sim time under use_sim_time)."""
        if self._state is MotionState.RUNNING and self._traj is not None:
            t = self.now() - self._t0
            if t >= self._traj.duration:
                q = self.joint_positions()
                if q is not None and np.abs(q - self._traj.positions[-1]).max() <= TRACKING_TOLERANCE:
                    self._state = MotionState.DONE
                elif t > self._traj.duration + END_GRACE:
                    self._state = MotionState.FAILED
                    self._why = "controller did not reach the trajectory's end" if q is not None else "no joint states"
        return self._state, self._why

    def stop(self) -> None:
        """Replace any running trajectory by a hold where the controller is now: an empty
        JointTrajectory on the arm's command topic (the joint-trajectory controller's topic
        convention: no points = cancel and hold the current position). The controller holds
        its own current position, not this node's newest joint state, which can lag by a few
        states on a loaded host (a hold there moved the arm back up by what it had travelled
        since, measured 1.2 mm in CI). Sent in every case, also before any joint state arrived."""
        msg = JointTrajectory()
        msg.joint_names = list(self._arm_names)
        self._arm_pub.publish(msg)
        if self._state is MotionState.RUNNING:
            self._state, self._why = MotionState.STOPPED, "stopped"
        self._traj = None

    def _gripper(self, target: float, duration: float) -> None:
        msg = JointTrajectory()
        msg.joint_names = list(self._finger_names)
        pt = JointTrajectoryPoint()
        pt.positions = [float(target)] * 2
        pt.time_from_start.sec = int(duration)
        pt.time_from_start.nanosec = int((duration % 1) * 1e9)
        msg.points.append(pt)
        self._grip_pub.publish(msg)

    def open_gripper(self) -> None:
        self._gripper(self.profile.gripper.open, GRIPPER_OPEN_TIME)
        self._open_since = self.now()

    def close_gripper(self) -> None:
        """Close to the fully closed position: the controller's effort limit stops the fingers on
        the object (the grasp force)."""
        self._gripper(0.0, GRIPPER_OPEN_TIME)
        self._open_since = None

    def gripper_is_open(self) -> bool:
        if self._open_since is None:
            return False
        msg = self._fresh("joints")
        q = None if msg is None else _positions(msg, self._finger_names)
        opened = q is not None and bool(np.all(q > self.profile.gripper.open - GRIPPER_TOLERANCE))
        return opened or self.now() - self._open_since > GRIPPER_OPEN_TIME + END_GRACE

    def gripper_opening(self) -> float | None:
        msg = self._fresh("joints")
        q = None if msg is None else _positions(msg, self._finger_names)
        return None if q is None else float(q.sum())
