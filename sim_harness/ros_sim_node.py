"""The simulated TIAGo as a ROS 2 robot (``place-by-touch ros sim``).

Runs the pybullet world in real time (or ``speed`` times faster), publishes joint states, both pad
images (sensor_msgs/Image 32FC1), the wrist wrench, the mocap pose of the placing frame (with the
tracker's noise and dropouts) and its ground truth, and follows trajectory_msgs/JointTrajectory
commands for arm+torso and gripper like a joint-trajectory controller.
Services: ``~/judge`` (std_srvs/Trigger) gives the physics verdict (upright on the table, released);
``~/handover`` (std_srvs/Trigger) starts a new hand-over with the parameters ``object``,
``seed``, ``theta_deg`` (NaN: random) and ``arm_pose``; ``~/drop_tactile`` (std_srvs/SetBool)
stops or resumes the tactile streams (to test a sensor failure).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict

import numpy as np
import py_trees
import rclpy
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image, JointState
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from motion.description import ARM_JOINTS, FINGER_JOINTS
from place_skill.ros.conversions import msg_to_trajectory, pad_to_image
from place_skill.ros.robot import RosTopics
from sim_harness.objects import load_objects
from sim_harness.robot import PybulletRobot
from sim_harness.scenario import HandOver, evaluation_arm_poses, perform_handover, sample_in_hand
from sim_harness.world import R_to_quat, SimWorld


def _pose_msg(R: np.ndarray, p: np.ndarray, stamp) -> PoseStamped:
    m = PoseStamped()
    m.header.stamp, m.header.frame_id = stamp, "world"
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in p)
    x, y, z, w = R_to_quat(R)
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = float(x), float(y), float(z), float(w)
    return m


class SimRobotNode(Node):
    def __init__(self, name: str = "place_by_touch_sim"):
        super().__init__(name)
        self.declare_parameter("object", "cylinder", ParameterDescriptor(description="object of the next hand-over"))
        self.declare_parameter("objects_file", "", ParameterDescriptor(description="YAML object file ('' = built-in)"))
        self.declare_parameter("seed", 0, ParameterDescriptor(description="seed of the next hand-over"))
        self.declare_parameter("theta_deg", float("nan"), ParameterDescriptor(description="in-hand angle (NaN: random)"))
        self.declare_parameter("arm_pose", -1, ParameterDescriptor(description="placing pose index (-1: seed % 5)"))
        self.declare_parameter("speed", 1.0, ParameterDescriptor(description="simulated seconds per wall second", read_only=True))
        self.declare_parameter("publish_rate", 100.0, ParameterDescriptor(description="sensor rate (Hz)", read_only=True))
        self.world = SimWorld(seed=0)
        self.robot = PybulletRobot(self.world)
        self.topics = RosTopics(ground_truth="/sim/placing_frame_truth")
        q = qos_profile_sensor_data
        self.pub_js = self.create_publisher(JointState, self.topics.joint_states, q)
        self.pub_left = self.create_publisher(Image, self.topics.tactile_left, q)
        self.pub_right = self.create_publisher(Image, self.topics.tactile_right, q)
        self.pub_wrench = self.create_publisher(WrenchStamped, self.topics.wrench, q)
        self.pub_mocap = self.create_publisher(PoseStamped, self.topics.mocap, q)
        self.pub_truth = self.create_publisher(PoseStamped, self.topics.ground_truth, q)
        self.create_subscription(JointTrajectory, self.topics.arm_command, self._on_arm, 10)
        self.create_subscription(JointTrajectory, self.topics.gripper_command, self._on_gripper, 10)
        self.create_service(Trigger, "~/handover", self._on_handover)
        self.create_service(SetBool, "~/drop_tactile", self._on_drop)
        self.create_service(Trigger, "~/judge", self._on_judge)
        self.tactile_enabled = True
        self._stopped = False
        self.rate = float(self.get_parameter("publish_rate").value)
        speed = float(self.get_parameter("speed").value)
        self.steps = max(1, int(round(speed / (self.rate * self.world.config.time_step))))
        self._handover(self._params())
        self.create_timer(1.0 / self.rate, self._step)

    def _params(self) -> dict:
        return {k: self.get_parameter(k).value for k in ("object", "objects_file", "seed", "theta_deg", "arm_pose")}

    def _handover(self, prm: dict) -> str:
        lib = load_objects(prm["objects_file"] or None)
        if prm["object"] not in lib:
            raise KeyError(f"unknown object {prm['object']!r}")
        spec = lib[prm["object"]]
        rng = np.random.default_rng(int(prm["seed"]))
        theta = None if math.isnan(prm["theta_deg"]) else math.radians(prm["theta_deg"])
        poses = evaluation_arm_poses()
        i = int(prm["seed"]) % len(poses) if prm["arm_pose"] < 0 else int(prm["arm_pose"])
        ih = sample_in_hand(spec, rng, theta)
        self.robot.stop()
        perform_handover(self.world, HandOver(spec, poses[i], ih))
        self.robot.stop()
        return f"{spec.name} handed over at {math.degrees(ih.theta):.1f} deg, arm pose {i}"

    def _on_handover(self, request, response):
        try:
            response.message = self._handover(self._params())
            response.success = True
        except Exception as exc:
            response.success, response.message = False, f"{type(exc).__name__}: {exc}"
        return response

    def _on_judge(self, request, response):
        """Physics verdict now: success when the object stands upright on the table, released."""
        from sim_harness.episode import judge

        if self.world.object is None:
            response.success, response.message = False, "no object"
            return response
        v = judge(self.world)
        response.success = bool(v.success)
        response.message = json.dumps({k: float(x) for k, x in asdict(v).items()})
        return response

    def _on_drop(self, request, response):
        self.tactile_enabled = not request.data
        response.success, response.message = True, "tactile streams " + ("stopped" if request.data else "running")
        return response

    def _on_arm(self, msg: JointTrajectory) -> None:
        try:
            traj = msg_to_trajectory(msg, ARM_JOINTS, self.world.arm_positions())
        except ValueError as exc:
            self.get_logger().error(f"rejected trajectory: {exc}")
            return
        self.robot.execute(traj)

    def _on_gripper(self, msg: JointTrajectory) -> None:
        if not msg.points:
            return
        target = max(msg.points[-1].positions)
        if target > float(self.world.finger_positions().mean()):
            self.robot.open_gripper()

    def _step(self) -> None:
        if self._stopped:
            return
        for _ in range(self.steps):
            self.robot.control()
            self.world.step()
        stamp = self.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = stamp
        js.name = list(ARM_JOINTS) + list(FINGER_JOINTS)
        js.position = [float(v) for v in np.concatenate([self.world.arm_positions(), self.world.finger_positions()])]
        self.pub_js.publish(js)
        if self.tactile_enabled:
            t = self.world.tactile()
            self.pub_left.publish(pad_to_image(t[0], stamp, "gripper_left_finger_link"))
            self.pub_right.publish(pad_to_image(t[1], stamp, "gripper_right_finger_link"))
        w = WrenchStamped()
        w.header.stamp, w.header.frame_id = stamp, "gripper_tcp_link"
        f = self.world.wrench()
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f[:3])
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = (float(v) for v in f[3:])
        self.pub_wrench.publish(w)
        if self.world.object is not None:
            _, pos = self.world.object_pose()
            R = self.world.mocap()
            if R is not None:
                self.pub_mocap.publish(_pose_msg(R, pos, stamp))
            self.pub_truth.publish(_pose_msg(self.world.placing_frame_W(), pos, stamp))

    def stop_motion(self) -> None:
        """Hold the arm and stop stepping (called from the signal handler, so the world is closed
        only after the executor has stopped: see main())."""
        self._stopped = True
        self.robot.stop()


def main(args=None) -> int:
    from place_skill.ros.spin import spin_until_signal

    py_trees.logging.level = py_trees.logging.Level.WARN
    rclpy.init(args=args)
    node = SimRobotNode()
    world = node.world
    try:
        return spin_until_signal(node, on_stop=node.stop_motion)
    finally:
        world.close()
