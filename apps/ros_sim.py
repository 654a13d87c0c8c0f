"""The simulated robot as a ROS 2 robot (``place-by-touch ros sim``): any robot profile with a
``scenario`` section, in pybullet.

Publishes (relative names, so ``-r __ns:=/robot1`` moves them all): the profile's joint states,
``tactile/left/image`` and ``tactile/right/image`` (sensor_msgs/Image 32FC1, the sensor profile's
rows x columns), ``wrist_ft`` (WrenchStamped in G), ``mocap/object_pose`` (PoseStamped of the
placing frame with the tracker's noise and dropouts), ``~/placing_frame_truth`` (its ground truth)
and, with ``publish_clock``, ``/clock`` (simulated time: run the skill with use_sim_time:=true).
Follows trajectory_msgs/JointTrajectory on the profile's arm and gripper command topics like a
joint-trajectory controller (an arm trajectory without points holds the arm where it is; a
gripper target above the fingers' position opens, below closes with the grasp force).

Services: ``~/handover`` (Trigger): a new hand-over with the parameters ``object``, ``seed``,
``theta_deg``, ``arm_pose``; ``~/judge`` (Trigger): the physics verdict as JSON (success = upright
on the table, released; ``max_table_force``: the most the table carried, N, object and robot,
sampled at the publishing rate since the hand-over); ``~/drop_tactile`` (SetBool): stop (true) or resume the pad images, to
test a sensor failure. A run: handover -> the skill's goal -> judge -> handover -> ...
"""

from __future__ import annotations

import json
import math

import numpy as np
import py_trees
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, JointState
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from apps import ros_parameters
from place_skill.ros.conversions import msg_to_trajectory, pad_to_image
from place_skill.ros.robot import RosTopics


def _pose_msg(R: np.ndarray, p: np.ndarray, stamp, frame: str = "world") -> PoseStamped:
    from sim_harness.world import R_to_quat

    m = PoseStamped()
    m.header.stamp, m.header.frame_id = stamp, frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in p)
    x, y, z, w = R_to_quat(R)
    m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = float(x), float(y), float(z), float(w)
    return m


class SimRobotNode(Node):
    def __init__(self, name: str = "place_by_touch_sim"):
        super().__init__(name)
        from sim_harness.objects import load_objects
        from sim_harness.robot import PybulletRobot
        from sim_harness.safety import table_force
        from sim_harness.world import SimWorld

        self._table_force = table_force

        self.prm = ros_parameters.declare(self, "sim")
        self.library = load_objects(self.prm["objects_file"] or None)
        if (why := self._check_handover(self.prm)) is not None:
            raise ValueError(why)
        self.world = SimWorld(seed=0, robot=self.prm["robot"], sensor=self.prm["sensor"] or None)
        self.robot = PybulletRobot(self.world)
        prof = self.world.profile
        names = prof.ros
        self.arm_urdf = list(self.robot.kinematics.joint_names)
        self.arm_ros = [names.ros_name(j) for j in self.arm_urdf]
        self.finger_ros = [names.ros_name(j) for j in prof.gripper.finger_joints]
        self.topics = RosTopics.for_profile(prof)
        q = qos_profile_sensor_data
        self.pub_js = self.create_publisher(JointState, self.topics.joint_states, q)
        self.pub_left = self.create_publisher(Image, self.topics.tactile_left, q)
        self.pub_right = self.create_publisher(Image, self.topics.tactile_right, q)
        self.pub_wrench = self.create_publisher(WrenchStamped, self.topics.wrench, q)
        self.pub_mocap = self.create_publisher(PoseStamped, self.topics.mocap, q)
        self.pub_truth = self.create_publisher(PoseStamped, "~/placing_frame_truth", q)
        self.pub_clock = self.create_publisher(Clock, "/clock", 10) if self.prm["publish_clock"] else None
        self.create_subscription(JointTrajectory, self.topics.arm_command, self._on_arm, 10)
        self.create_subscription(JointTrajectory, self.topics.gripper_command, self._on_gripper, 10)
        self.create_service(Trigger, "~/handover", self._on_handover)
        self.create_service(SetBool, "~/drop_tactile", self._on_drop)
        self.create_service(Trigger, "~/judge", self._on_judge)
        self.add_on_set_parameters_callback(self._on_set)
        self.tactile_enabled = True
        self.max_table_force = 0.0  # N since the last hand-over (judge)
        self._stopped = False
        rate = self.prm["publish_rate"]
        dt = self.world.config.time_step
        self.steps = max(1, int(round(1.0 / (rate * dt))))  # physics steps per published frame
        self.get_logger().info(self._handover(self.prm))
        # all callbacks share the node's default (mutually exclusive) group: pybullet is not thread-safe
        self.create_timer(self.steps * dt / self.prm["speed"], self._step)

    # -- parameters -------------------------------------------------------------------------
    def _check_handover(self, prm: dict) -> str | None:
        if prm["object"] not in self.library:
            return f"parameter 'object': unknown object {prm['object']!r}; known: {', '.join(self.library)}"
        return None

    def _on_set(self, params) -> SetParametersResult:
        table = ros_parameters.table("sim")
        new = dict(self.prm)
        for p in params:
            if p.name in table:
                try:
                    new[p.name] = table[p.name].coerce(p.value)
                except ValueError as exc:
                    return SetParametersResult(successful=False, reason=str(exc))
        if (why := self._check_handover(new)) is not None:
            return SetParametersResult(successful=False, reason=why)
        self.prm = new
        return SetParametersResult(successful=True)

    # -- services ---------------------------------------------------------------------------
    def _handover(self, prm: dict) -> str:
        from sim_harness.scenario import (
            HandOver,
            evaluation_arm_poses,
            perform_handover,
            sample_in_hand,
        )

        spec = self.library[prm["object"]]
        rng = np.random.default_rng(int(prm["seed"]))
        theta = None if math.isnan(prm["theta_deg"]) else math.radians(prm["theta_deg"])
        poses = evaluation_arm_poses(self.world.profile)
        if prm["arm_pose"] >= len(poses):
            raise ValueError(f"parameter 'arm_pose' must be -1 or below {len(poses)}, got {prm['arm_pose']}")
        i = int(prm["seed"]) % len(poses) if prm["arm_pose"] < 0 else int(prm["arm_pose"])
        ih = sample_in_hand(spec, rng, theta, self.world.profile.gripper.palm_clearance)
        self.robot.stop()
        perform_handover(self.world, HandOver(spec, poses[i], ih))
        self.robot.set_grip_force(min(spec.grip_force, self.world.profile.gripper.max_grip_force))
        self.robot.stop()
        self.max_table_force = 0.0
        return f"{spec.name} handed over at {math.degrees(ih.theta):.1f} deg, arm pose {i}"

    def _on_handover(self, request, response):
        try:
            response.message, response.success = self._handover(self.prm), True
        except Exception as exc:  # a grasp that fails is an answer, not a crash
            response.success, response.message = False, f"{type(exc).__name__}: {exc}"
        return response

    def _on_judge(self, request, response):
        from sim_harness.judge import judge

        if self.world.object is None:
            response.success, response.message = False, json.dumps({"error": "no object"})
            return response
        v = judge(self.world)
        verdict = {**v.as_dict(), "max_table_force": round(self.max_table_force, 2)}
        response.success, response.message = bool(v.success), json.dumps(verdict)
        return response

    def _on_drop(self, request, response):
        self.tactile_enabled = not request.data
        response.success, response.message = True, "tactile streams " + ("stopped" if request.data else "running")
        return response

    # -- controllers ------------------------------------------------------------------------
    def _on_arm(self, msg: JointTrajectory) -> None:
        if not msg.points:  # the controllers' convention: an empty trajectory cancels and holds here
            self.robot.stop()
            return
        to_urdf = dict(zip(self.arm_ros, self.arm_urdf, strict=True))
        msg.joint_names = [to_urdf.get(n, n) for n in msg.joint_names]
        try:
            traj = msg_to_trajectory(msg, self.arm_urdf, self.world.arm_positions())
        except ValueError as exc:
            self.get_logger().error(f"rejected trajectory: {exc}")
            return
        self.robot.execute(traj)

    def _on_gripper(self, msg: JointTrajectory) -> None:
        if not msg.points or not msg.points[-1].positions:
            return
        target = max(msg.points[-1].positions)
        if target > float(np.mean(self.world.fingers.positions())):
            self.robot.open_gripper()
        else:
            self.robot.close_gripper()

    # -- the loop ---------------------------------------------------------------------------
    def _step(self) -> None:
        if self._stopped:
            return
        for _ in range(self.steps):
            self.robot.control()
            self.world.step()
        if self.world.object is not None:
            self.max_table_force = max(self.max_table_force, self._table_force(self.world))
        t = self.world.time
        stamp = _stamp(t)
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=stamp))
        js = JointState()
        js.header.stamp = stamp
        js.name = self.arm_ros + self.finger_ros
        js.position = [float(v) for v in np.concatenate([self.world.arm_positions(), self.world.fingers.positions()])]
        self.pub_js.publish(js)
        if self.tactile_enabled:
            img = self.world.tactile()
            g = self.world.profile.gripper
            self.pub_left.publish(pad_to_image(img[0], stamp, g.pad_links[0]))
            self.pub_right.publish(pad_to_image(img[1], stamp, g.pad_links[1]))
        w = WrenchStamped()
        w.header.stamp, w.header.frame_id = stamp, self.world.profile.tcp_frame
        f = self.world.wrench()
        w.wrench.force.x, w.wrench.force.y, w.wrench.force.z = (float(v) for v in f[:3])
        w.wrench.torque.x, w.wrench.torque.y, w.wrench.torque.z = (float(v) for v in f[3:])
        self.pub_wrench.publish(w)
        if self.world.object is not None:
            _, pos = self.world.object_pose()
            R = self.world.sensors.mocap()
            if R is not None:
                self.pub_mocap.publish(_pose_msg(R, pos, stamp))
            self.pub_truth.publish(_pose_msg(self.world.placing_frame_W(), pos, stamp))

    def stop_motion(self) -> None:
        """Hold the arm and stop stepping (the world is closed only after the executor stopped)."""
        self._stopped = True
        self.robot.stop()


def _stamp(t: float):
    from builtin_interfaces.msg import Time

    s = int(math.floor(t))
    return Time(sec=s, nanosec=int((t - s) * 1e9) % 1_000_000_000)


def main(args=None) -> int:
    from apps.ros_spin import spin_until_signal, start_node

    py_trees.logging.level = py_trees.logging.Level.WARN
    node = start_node(SimRobotNode, args)
    if node is None:
        return 2
    world = node.world
    try:
        return spin_until_signal(node, on_stop=node.stop_motion, threads=1)
    finally:
        world.close()
