"""The PlaceByTouch skill as a ROS 2 node (``place-by-touch ros skill``).

* The tree is built and set up once, at start-up (estimator loaded, planning thread started); a
  run only resets the blackboard's outputs, so starting never races the sensor streams, and a phase
  that finds no fresh data waits for it (``sensor_wait``) before failing.
* ``~/place`` (``place_by_touch_interfaces/action/PlaceByTouch``): goal = estimator + parameter
  overrides for this run; feedback = phase, elapsed time, estimate and confidence, contact height;
  result = success, failure code and message, placing normal, angles, phase times. Cancelling
  preempts the tree and commands a hold at once (in the cancel callback), then answers CANCELED.
* ``~/start`` and ``~/cancel`` (std_srvs/Trigger): the same without the action, results as JSON on
  ``~/result`` (latched). ``~/tree`` (std_msgs/String, latched): JSON snapshot on every status change.
  ``diagnostics``: tree state, last failure, stream ages, why pad images were rejected.
* One SingleThreadedExecutor: every callback is short (planning runs on the tree's worker thread,
  the goal's execute callback is a coroutine that awaits the run's end). rclpy's
  MultiThreadedExecutor was measured to starve the sensor callbacks here (696 of ~4,000 messages
  delivered in 40 s, gaps up to 2 s, on 2 cores), so it is not used.
* Time: everything runs on the node's clock, i.e. the simulator's ``/clock`` under use_sim_time.
* With ``tick_on_new_pads`` (off by default) ticks follow the pads (``place_skill/ros/pacing.py``):
  a timer tick runs the tree only once both pads sent a new image since the previous tick, since
  the phases' rules count frames; after ``FRAME_WAIT`` without a new pair it ticks at its rate
  again. ``diagnostics`` counts the run's ``ticks`` and ``ticks.repeated_pads`` either way.
"""

from __future__ import annotations

import json
import threading

import py_trees
from diagnostic_msgs.msg import DiagnosticArray
from py_trees.common import Access, Status
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from std_msgs.msg import String
from std_srvs.srv import Trigger

from apps import ros_parameters
from apps.ros_action import action_type as _action_type
from apps.ros_action import json_default as _json_default
from place_skill.config import (
    BLACKBOARD_PARAMETERS,
    CARTESIAN_SPEED_LIMIT,
    DEFAULT_NAMESPACE,
    validate_parameter,
)
from place_skill.ports import OUTPUTS, read_result
from place_skill.robot_profile import load_robot_profile
from place_skill.ros.pacing import PadPacer, TickCount
from place_skill.ros.robot import RosRobot
from trees import create_place_by_touch

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
TIMEOUT_KEYS = ("estimate_timeout", "align_timeout", "lower_timeout", "verify_timeout", "release_timeout")


class PlaceSkillNode(Node):
    def __init__(self, name: str = "place_by_touch_skill", namespace: str = DEFAULT_NAMESPACE):
        super().__init__(name)
        self.bb_namespace = namespace
        self.prm = ros_parameters.declare(self, "skill")
        if (why := validate_parameter("estimator", self.prm["estimator"])) is not None:
            raise ValueError(f"parameter 'estimator': {why}")
        profile = load_robot_profile(self.prm["robot"])
        self.robot = RosRobot.from_parameters(self, profile, self.prm)
        m = self.robot.kinematics
        self.max_descent_speed = float(m.limits.velocity[m.lift_index]) if m.lift_index is not None else CARTESIAN_SPEED_LIMIT
        self._writer = py_trees.blackboard.Client(name="ros_parameters", namespace=namespace)
        for k in (*BLACKBOARD_PARAMETERS, *OUTPUTS):
            self._writer.register_key(k, access=Access.WRITE)
        self._push({})
        self.add_on_set_parameters_callback(self._on_set)
        # the tree, once: estimator loaded and planning thread started here, not in a callback
        self.root = create_place_by_touch(namespace=namespace, robot=self.robot, clock=self.robot.now,
                                          sensor_wait=self.prm["sensor_wait"], tactile_only_contact=self.prm["tactile_only_contact"],
                                          estimator_kwargs=profile.estimator_kwargs(),
                                          **{k: self.prm[k] for k in TIMEOUT_KEYS})
        py_trees.trees.setup(self.root, robot=self.robot)
        self._lock = threading.RLock()
        self.running, self._run, self._t_start = False, 0, 0.0
        self.pacer, self.tick_count = PadPacer(), TickCount()  # tick_on_new_pads (place_skill/ros/pacing.py)
        self._goal, self._done_future, self._feedback_at = None, None, 0.0
        self.last_result: dict | None = None
        self._snapshot = ""
        services = ReentrantCallbackGroup()
        self.result_pub = self.create_publisher(String, "~/result", LATCHED)
        self.tree_pub = self.create_publisher(String, "~/tree", LATCHED)
        self.diag_pub = self.create_publisher(DiagnosticArray, "diagnostics", 10)
        self.create_service(Trigger, "~/start", self._on_start, callback_group=services)
        self.create_service(Trigger, "~/cancel", self._on_cancel, callback_group=services)
        self.action_type = _action_type()
        if self.action_type is not None:
            self._server = ActionServer(self, self.action_type, "~/place", execute_callback=self._execute,
                                        goal_callback=self._on_goal, cancel_callback=self._on_cancel_goal,
                                        callback_group=services)
        else:
            self.get_logger().warning("place_by_touch_interfaces is not built (make interfaces): no ~/place action, only ~/start")
        self.create_timer(1.0 / self.prm["tree_rate"], self._tick, callback_group=MutuallyExclusiveCallbackGroup())
        self.create_timer(1.0, self._diagnostics, callback_group=services)
        self._publish_tree()
        self.get_logger().info(f"ready: robot {profile.name}, estimator {self.prm['estimator']}; "
                               "send a goal to ~/place (or call ~/start)")

    # -- parameters -------------------------------------------------------------------------
    def _on_set(self, params) -> SetParametersResult:
        table = ros_parameters.table("skill")
        checked = {}
        for prm in params:
            if prm.name not in table:
                continue
            try:
                value = table[prm.name].coerce(prm.value)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            if prm.name in BLACKBOARD_PARAMETERS and (why := self._check(prm.name, value)) is not None:
                return SetParametersResult(successful=False, reason=why)
            checked[prm.name] = value
        self.prm.update(checked)
        if not self.running:
            self._push({})
        return SetParametersResult(successful=True)

    def _check(self, name: str, value) -> str | None:
        return validate_parameter(name, value, self.max_descent_speed)

    def _push(self, overrides: dict) -> None:
        for k in BLACKBOARD_PARAMETERS:
            self._writer.set(k, overrides.get(k, self.prm[k]))

    def _overrides(self, parameters) -> dict:
        """rcl_interfaces/Parameter[] of a goal -> checked values; raises ValueError with the reason."""
        return ros_parameters.goal_overrides(parameters, BLACKBOARD_PARAMETERS, self._check)

    def begin(self, estimator: str = "", parameters=()) -> tuple[int | None, str]:
        """Start a run (node parameters, then the goal's). Returns (run id, message); id None if refused."""
        with self._lock:
            if self.running:
                return None, "busy: a placing run is in progress"
            try:
                overrides = self._overrides(parameters)
                if estimator:
                    if (why := self._check("estimator", estimator)) is not None:
                        raise ValueError(why)
                    overrides["estimator"] = estimator
            except ValueError as exc:
                return None, str(exc)
            for k in OUTPUTS:
                self._writer.set(k, None)
            self._push(overrides)
            self.running, self._t_start = True, self.robot.now()
            self.pacer.reset()
            self.tick_count.reset()
            self._run += 1
            msg = f"placing with estimator {self._writer.get('estimator')}"
            self.get_logger().info(msg)
            return self._run, msg

    def cancel(self, reason: str) -> bool:
        """Preempt the running tree (its phases stop the robot) and command a hold. True if a run was cancelled."""
        with self._lock:
            was = self.running
            if was:
                self.root.stop(Status.INVALID)
                self.robot.stop()
                self._finish(Status.INVALID, reason)
            return was

    def _finish(self, status: Status, reason: str = "") -> None:
        res = (read_result(self.bb_namespace) or None)
        res = res.to_dict() if res is not None else {}
        res["tree_status"] = status.name
        if status is Status.INVALID:
            res.update(success=False, failure_code="preempted", failure_message=reason)
        self.last_result = res
        self.running = False
        self.result_pub.publish(String(data=json.dumps(res, default=_json_default)))
        text = f"run finished: {status.name} {res.get('failure_code') or ''} {res.get('failure_message') or ''}".rstrip()
        if res.get("success"):  # (rclpy ties a severity to the call site: two calls, not one)
            self.get_logger().info(text)
        else:
            self.get_logger().error(text)
        self._publish_tree()
        if self._done_future is not None and not self._done_future.done():
            self._done_future.set_result(True)

    def _tick(self) -> None:
        try:
            self._tick_once()
        except Exception as exc:  # a bug must not stop the executor (and with it every hold command)
            self.get_logger().error(f"tick failed: {type(exc).__name__}: {exc}")
            self.robot.stop()
            with self._lock:
                if self.running:
                    self.running = False
                    self.last_result = {"success": False, "failure_code": "internal_error", "failure_message": str(exc)}
                    if self._done_future is not None and not self._done_future.done():
                        self._done_future.set_result(True)

    def _tick_once(self) -> None:
        with self._lock:
            if not self.running:
                return
            received = self.robot.pad_images_received()
            if self.prm["tick_on_new_pads"] and not self.pacer.due(received, self.robot.now()):
                return
            self.tick_count.tick(received)
            self.root.tick_once()
            self._publish_tree()
            if self.root.status in (Status.SUCCESS, Status.FAILURE):
                self._finish(self.root.status)
            else:
                self._feedback()

    def stop_motion(self) -> None:
        """On a signal: cancel a run, and hold the arm in every case."""
        self.cancel("the skill node is shutting down")
        self.robot.stop()

    # -- Trigger compatibility --------------------------------------------------------------
    def _on_start(self, request, response):
        run, response.message = self.begin()
        response.success = run is not None
        return response

    def _on_cancel(self, request, response):
        response.success = self.cancel("cancelled through ~/cancel")
        response.message = "run cancelled, arm holding" if response.success else "no run in progress"
        return response

    # -- action -----------------------------------------------------------------------------
    def _on_goal(self, goal) -> GoalResponse:
        return GoalResponse.REJECT if self.running else GoalResponse.ACCEPT

    def _on_cancel_goal(self, goal_handle) -> CancelResponse:
        self.cancel("cancelled by the action client")  # stop now, not at the execute loop's next poll
        return CancelResponse.ACCEPT

    async def _execute(self, goal_handle):
        """A coroutine on the single-threaded executor: it waits for the run's end without
        holding a thread; the tick publishes the feedback."""
        from apps.ros_action import result_message

        A = self.action_type
        run, why = self.begin(goal_handle.request.estimator, goal_handle.request.parameters)
        if run is None:
            goal_handle.abort()
            return A.Result(success=False, failure_code="preempted" if why.startswith("busy") else "bad_parameter",
                            failure_message=why)
        self._goal, self._feedback_at = goal_handle, -1e9
        self._done_future = Future()
        await self._done_future
        self._goal = None
        res = self.last_result or {}
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif res.get("success"):
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return result_message(A, res)

    def _feedback(self) -> None:
        from apps.ros_action import feedback_message

        g = self._goal
        now = self.robot.now()
        if g is None or now - self._feedback_at < 1.0 / self.prm["feedback_rate"]:
            return
        self._feedback_at = now
        g.publish_feedback(feedback_message(self.action_type, self.root, self.bb_namespace, now - self._t_start))

    # -- introspection ----------------------------------------------------------------------
    def _publish_tree(self) -> None:
        from apps.ros_status import tree_snapshot

        snap = tree_snapshot(self.root, self.running)
        if snap != self._snapshot:
            self._snapshot = snap
            self.tree_pub.publish(String(data=snap))

    def _diagnostics(self) -> None:
        from apps.ros_status import diagnostics

        arr = diagnostics(f"{self.get_name()}: skill", self.root, self.running, self.last_result, self.robot,
                          str(self._writer.get("estimator")), ticks=(self.tick_count.ticks, self.tick_count.repeated, self.pacer.waited))
        arr.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(arr)


def main(args=None) -> int:
    from apps.ros_spin import spin_until_signal, start_node

    node = start_node(PlaceSkillNode, args)
    if node is None:
        return 2
    return spin_until_signal(node, on_stop=node.stop_motion, threads=1)
