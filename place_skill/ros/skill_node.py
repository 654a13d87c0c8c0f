"""The PlaceByTouch skill as a ROS 2 node (``place-by-touch ros skill``).

* Ticks a tree containing PlaceByTouch from a timer; planning runs on a worker thread, so a tick
  never blocks the executor.
* ROS parameters (declared with descriptions and ranges) map onto the blackboard: ``estimator``,
  ``contact_threshold``, ``descent_speed``, ``max_travel``, ``retreat_distance``; they are validated
  when set at run time (an unknown estimator or an out-of-range value is refused with a reason).
  ``tree_rate``, ``sensor_max_age``, ``topics.*`` and the per-phase timeouts are read at start-up.
* ``~/start`` (std_srvs/Trigger) starts a placing run; it answers busy while one runs.
* Publishes ``/diagnostics`` (diagnostic_msgs/DiagnosticArray: tree status, running behaviour) and
  the last result as JSON on ``~/result`` (std_msgs/String, transient-local, i.e. latched).
"""

from __future__ import annotations

import json

import numpy as np
import py_trees
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from py_trees.common import Access, Status
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from std_srvs.srv import Trigger

from place_skill.config import (
    BLACKBOARD_PARAMETERS,
    DEFAULT_NAMESPACE,
    PlaceConfig,
    validate_parameter,
)
from place_skill.ros.robot import RosRobot, RosTopics
from trees import create_place_by_touch

RANGES = {
    "contact_threshold": (1e-4, 0.5, "mean pressure change on either pad that signals table contact (normalised units)"),
    "descent_speed": (1e-3, 0.07, "torso descent speed (m/s; TIAGo's torso allows 0.07)"),
    "max_travel": (1e-3, 0.35, "maximum descent before failing with no_table_contact (m)"),
    "retreat_distance": (0.0, 0.35, "upward retreat after release (m)"),
}


def _json_default(o):
    if isinstance(o, np.ndarray | np.generic):
        return o.tolist()
    return str(o)


class PlaceSkillNode(Node):
    def __init__(self, name: str = "place_by_touch_skill", namespace: str = DEFAULT_NAMESPACE):
        super().__init__(name)
        self.bb_namespace = namespace
        d = PlaceConfig()
        self.declare_parameter("estimator", d.estimator, ParameterDescriptor(
            description="estimator of the placing normal: tactile, tactile_ft, ft, pca, hough, mocap or a plugin"))
        for k, (lo, hi, text) in RANGES.items():
            self.declare_parameter(k, float(getattr(d, k)), ParameterDescriptor(
                description=text, floating_point_range=[FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]))
        self.declare_parameter("tree_rate", 100.0, ParameterDescriptor(description="tree tick rate (Hz)", read_only=True))
        self.declare_parameter("sensor_max_age", 0.1, ParameterDescriptor(
            description="sensor messages older than this (s) count as missing", read_only=True))
        for k in ("estimate_timeout", "align_timeout", "lower_timeout", "release_timeout"):
            self.declare_parameter(k, float(getattr(d, k)), ParameterDescriptor(description=f"{k} (s)", read_only=True))
        topics = RosTopics()
        for field in topics.__dataclass_fields__:
            self.declare_parameter(f"topics.{field}", getattr(topics, field), ParameterDescriptor(
                description=f"topic for {field}", read_only=True))
        topics = RosTopics(**{f: self.get_parameter(f"topics.{f}").value for f in topics.__dataclass_fields__})
        if (why := validate_parameter("estimator", self.get_parameter("estimator").value)) is not None:
            raise ValueError(why)
        self.add_on_set_parameters_callback(self._on_set)
        self.robot = RosRobot(self, topics, max_age=float(self.get_parameter("sensor_max_age").value))
        self._writer = py_trees.blackboard.Client(name="ros_parameters", namespace=namespace)
        for k in BLACKBOARD_PARAMETERS:
            self._writer.register_key(k, access=Access.WRITE)
            self._writer.register_key(k, access=Access.READ)
        self._writer.register_key("result", access=Access.READ)
        self._push_parameters()
        self.root: py_trees.behaviour.Behaviour | None = None
        self.running = False
        import estimators

        estimators.create(self.get_parameter("estimator").value)  # load torch and the model now, not mid-run
        self.last_result: dict | None = None
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
        self.result_pub = self.create_publisher(String, "~/result", latched)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_service(Trigger, "~/start", self._on_start)
        rate = float(self.get_parameter("tree_rate").value)
        self.create_timer(1.0 / rate, self._tick)
        self.create_timer(0.5, self._diagnostics)
        self.get_logger().info(f"ready: estimator={self.get_parameter('estimator').value}, call ~/start to place")

    # -- parameters -------------------------------------------------------------------------
    def _on_set(self, params) -> SetParametersResult:
        for prm in params:
            if prm.name in BLACKBOARD_PARAMETERS:
                value = prm.value
                if prm.name != "estimator" and isinstance(value, int) and not isinstance(value, bool):
                    value = float(value)
                if (why := validate_parameter(prm.name, value)) is not None:
                    return SetParametersResult(successful=False, reason=why)
        for prm in params:
            if prm.name in BLACKBOARD_PARAMETERS:
                self._writer.set(prm.name, prm.value if prm.name == "estimator" else float(prm.value))
        return SetParametersResult(successful=True)

    def _push_parameters(self) -> None:
        for k in BLACKBOARD_PARAMETERS:
            v = self.get_parameter(k).value
            self._writer.set(k, v if k == "estimator" else float(v))

    # -- runs -------------------------------------------------------------------------------
    def _on_start(self, request, response):
        if self.running:
            response.success, response.message = False, "busy: a placing run is in progress"
            return response
        cfg = {k: float(self.get_parameter(k).value) for k in ("estimate_timeout", "align_timeout", "lower_timeout", "release_timeout")}
        self.root = create_place_by_touch(namespace=self.bb_namespace, robot=self.robot, **cfg)
        self._push_parameters()
        py_trees.trees.setup(self.root, robot=self.robot)
        self.running = True
        response.success, response.message = True, f"placing with estimator {self._writer.get('estimator')}"
        self.get_logger().info(response.message)
        return response

    def _tick(self) -> None:
        if not self.running or self.root is None:
            return
        self.root.tick_once()
        if self.root.status in (Status.SUCCESS, Status.FAILURE):
            self.running = False
            res = dict(self._writer.get("result") or {}) if self._writer.exists("result") else {}
            res["tree_status"] = self.root.status.name
            self.last_result = res
            self.result_pub.publish(String(data=json.dumps(res, default=_json_default)))
            self.get_logger().info(f"run finished: {self.root.status.name} {res.get('failure_code') or ''}")

    def stop_motion(self) -> None:
        """Preempt a running tree (its behaviours stop the robot) and hold the arm."""
        if self.root is not None and self.root.status == Status.RUNNING:
            self.root.stop(Status.INVALID)
        self.running = False
        self.robot.stop()

    def _diagnostics(self) -> None:
        st = DiagnosticStatus(name="place_by_touch: skill", hardware_id="place_by_touch")
        tip = self.root.tip().name if self.root is not None and self.root.tip() is not None else ""
        status = self.root.status.name if self.root is not None else "IDLE"
        st.level = DiagnosticStatus.ERROR if status == "FAILURE" else DiagnosticStatus.OK
        st.message = "running" if self.running else (status.lower() if self.root is not None else "idle")
        st.values = [KeyValue(key="tree_status", value=status), KeyValue(key="running_behaviour", value=tip),
                     KeyValue(key="estimator", value=str(self._writer.get("estimator")))]
        if self.last_result:
            st.values.append(KeyValue(key="last_failure_code", value=str(self.last_result.get("failure_code"))))
        arr = DiagnosticArray()
        arr.header.stamp = self.get_clock().now().to_msg()
        arr.status = [st]
        self.diag_pub.publish(arr)


def main(args=None) -> int:
    from place_skill.ros.spin import spin_until_signal

    rclpy.init(args=args)
    node = PlaceSkillNode()
    return spin_until_signal(node, on_stop=node.stop_motion)
