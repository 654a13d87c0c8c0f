"""Small task-level behaviours used around PlaceByTouch in example trees."""

from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Status

from motion.descent import cartesian_line
from motion.trajectory import time_parameterise
from place_skill.errors import FailureCode
from place_skill.ports import PlaceResult
from place_skill.robot import MotionState, Robot

# failures after which a second attempt (another estimator) may run: nothing has moved the object
# onto the table yet, and the cause is not one a retry would meet again
RETRYABLE = frozenset({FailureCode.INVALID_INPUT, FailureCode.NO_CONTACT, FailureCode.LOW_CONFIDENCE,
                       FailureCode.INFEASIBLE_ALIGNMENT, FailureCode.IK_FAILED, FailureCode.PARAMETERISATION_FAILED,
                       FailureCode.INTERNAL_ERROR, FailureCode.OBJECT_SLIPPED})


class CanRetry(py_trees.behaviour.Behaviour):
    """SUCCESS when the last PlaceByTouch run under ``namespace`` failed before the object touched
    the table, in the estimate or align phase, for a reason a retry may cure (``RETRYABLE``);
    FAILURE otherwise (never re-align an object that already stands or is pressed on the table)."""

    def __init__(self, name: str = "CanRetry", namespace: str = "/place_by_touch"):
        super().__init__(name)
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key("result", access=py_trees.common.Access.READ)

    def update(self) -> Status:
        r = self.bb.get("result") if self.bb.exists("result") else None
        if not isinstance(r, PlaceResult) or r.success or r.touched_table or r.failed_phase not in ("estimate", "align"):
            self.feedback_message = "no retry: " + ("no failed run" if not isinstance(r, PlaceResult) or r.success else
                                                    f"the run failed in {r.failed_phase} (touched the table: {r.touched_table})")
            return Status.FAILURE
        if r.failure_code not in {c.value for c in RETRYABLE}:
            self.feedback_message = f"no retry after {r.failure_code}"
            return Status.FAILURE
        self.feedback_message = f"retrying after {r.failure_code}"
        return Status.SUCCESS


class WaitForGrasp(py_trees.behaviour.Behaviour):
    """RUNNING until both pads feel the object (max taxel above ``threshold``), e.g. after a hand-over."""

    def __init__(self, name: str = "WaitForGrasp", threshold: float = 0.05):
        super().__init__(name)
        self.threshold = threshold
        self.robot: Robot | None = None

    def setup(self, **kwargs) -> None:
        self.robot = kwargs.get("robot", self.robot)

    def update(self) -> Status:
        t = self.robot.tactile() if self.robot is not None else None
        if t is None:
            self.feedback_message = "no tactile data"
            return Status.RUNNING
        per_pad = np.asarray(t).reshape(2, -1).max(axis=1)
        if np.all(per_pad > self.threshold):
            self.feedback_message = "object grasped"
            return Status.SUCCESS
        self.feedback_message = "waiting for the object"
        return Status.RUNNING


class MoveToConfiguration(py_trees.behaviour.Behaviour):
    """Joint-space move to ``q_goal`` timed by TOPP-RA at ``velocity_scale`` of the limits."""

    def __init__(self, name: str, q_goal, velocity_scale: float = 0.5):
        super().__init__(name)
        self.q_goal = np.asarray(q_goal, dtype=float)
        self.velocity_scale = velocity_scale
        self.robot: Robot | None = None
        self._moving = False

    def setup(self, **kwargs) -> None:
        self.robot = kwargs.get("robot", self.robot)

    def initialise(self) -> None:
        self._moving = False
        self._error = None
        q = self.robot.joint_positions()
        if q is None:
            self._error = "no joint state"
            return
        try:
            lim = self.robot.kinematics.limits.scaled(self.velocity_scale)
            self.robot.execute(time_parameterise(np.array([q, self.q_goal]), lim))
            self._moving = True
        except Exception as exc:
            self._error = f"{type(exc).__name__}: {exc}"

    def update(self) -> Status:
        if self._error:
            self.feedback_message = self._error
            return Status.FAILURE
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            return Status.RUNNING
        self._moving = False
        if state is MotionState.DONE:
            return Status.SUCCESS
        self.feedback_message = f"move {state.value}: {why}"
        return Status.FAILURE

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._moving and self.robot is not None:
            self.robot.stop()
        self._moving = False


class BackOff(MoveToConfiguration):
    """Move the gripper straight back along its approach axis by ``distance`` m (after a release)."""

    def __init__(self, name: str = "BackOff", distance: float = 0.12, speed: float = 0.08):
        super().__init__(name, q_goal=np.zeros(1))
        self.distance, self.speed = distance, speed

    def initialise(self) -> None:
        self._moving = False
        self._error = None
        q = self.robot.joint_positions() if self.robot is not None else None
        if q is None:
            self._error = "no joint state"
            return
        try:
            approach = self.robot.kinematics.tcp_pose(q)[:3, 2]
            self.robot.execute(cartesian_line(self.robot.kinematics, q, -approach, self.distance, self.speed))
            self._moving = True
        except Exception as exc:
            self._error = f"{type(exc).__name__}: {exc}"
