"""ClockTimeout: like ``py_trees.decorators.Timeout`` but on the robot's clock (simulated time in
simulation, the node's clock over ROS), and it reports ``timeout`` on the blackboard."""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from place_skill.config import DEFAULT_NAMESPACE
from place_skill.errors import Failure, FailureCode
from place_skill.ports import PORTS, PlaceResult


class ClockTimeout(py_trees.decorators.Decorator):
    """FAILURE (code ``timeout``) when the child runs longer than ``duration`` s; the child is then
    terminated (``INVALID``), which stops any motion it started."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, duration: float, namespace: str = DEFAULT_NAMESPACE, clock=None):
        super().__init__(name=name, child=child)
        if not duration > 0:
            raise ValueError("timeout duration must be positive")
        self.duration, self.clock = duration, clock
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        for k in PORTS["timeout"][1]:
            self.blackboard.register_key(k, access=Access.WRITE)
        self.finish_time = 0.0

    def setup(self, **kwargs) -> None:
        robot = kwargs.get("robot")
        if self.clock is None:
            if robot is None:
                raise RuntimeError(f"{self.name}: setup() needs robot=<Robot> for its clock")
            self.clock = robot.now

    def initialise(self) -> None:
        self.finish_time = self.clock() + self.duration

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and self.clock() > self.finish_time:
            msg = f"{self.decorated.name} did not finish within {self.duration:.1f} s"
            self.feedback_message = f"timeout: {msg}"
            phase = getattr(self.decorated, "phase", self.decorated.name)
            self.blackboard.set("error", Failure(FailureCode.TIMEOUT, msg, phase))
            r = self.blackboard.get("result") if self.blackboard.exists("result") else None
            if isinstance(r, PlaceResult):
                r.success, r.failure_code, r.failure_message, r.failed_phase = False, FailureCode.TIMEOUT.value, msg, phase
            return Status.FAILURE
        return self.decorated.status
