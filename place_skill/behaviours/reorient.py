"""TurnBaseDown: place again, base down, after a probe landed a box on a side.

``VerifyAndCorrect`` weighs a probe's landed object and tells its base from a side
(``_face_verdict``). For a side it knows more than "wrong": the pads' faces are a pair of the
box's faces (the grasp closes on them), the landed side is a second pair, so the base is the third,
normal to both, and the weighed centre of mass says which of its two faces lies farther from G (the
end the fingers stay clear of). Where it can, verify lifts the object clear of the table, writes
that placing normal (an ``estimators.Estimate`` from the landing, not from an estimator) to
``reorientation`` and fails ``wrong_face``. This decorator, around the align - lower - verify
sequence, then makes it the run's estimate and runs the sequence again: the alignment turns the
base down, the descent lowers until a plausible contact, verify checks that the face lies flat.
At most ``PlaceConfig.max_reorientations`` times per run; any other failure, or a wrong face
without a reorientation, passes through unchanged.
"""

from __future__ import annotations

import py_trees
from py_trees.common import Access, Status

from place_skill.config import DEFAULT_NAMESPACE
from place_skill.errors import FailureCode
from place_skill.ports import PORTS, REORIENTED, PlaceResult

SOURCE = "side_landing"  # ``Estimate.extras["source"]`` of the base-down estimate verify leaves on ``reorientation``


class TurnBaseDown(py_trees.decorators.Decorator):
    """RUNNING again (the child restarted) when the child failed ``wrong_face`` and left a
    ``reorientation``, up to ``max_reorientations`` times; otherwise the child's status."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, max_reorientations: int = 1,
                 namespace: str = DEFAULT_NAMESPACE):
        super().__init__(name=name, child=child)
        if max_reorientations < 0:
            raise ValueError("max_reorientations must be >= 0")
        self.max_reorientations = int(max_reorientations)
        self.blackboard = self.attach_blackboard_client(name=name, namespace=namespace)
        reads, writes = PORTS["reorient"]
        for k in reads:
            self.blackboard.register_key(k, access=Access.READ)
        for k in writes:
            self.blackboard.register_key(k, access=Access.WRITE)
        self.turns = 0

    def initialise(self) -> None:
        self.turns = 0

    def _get(self, key: str):
        return self.blackboard.get(key) if self.blackboard.exists(key) else None

    def update(self) -> Status:
        status = self.decorated.status
        if status is not Status.FAILURE:
            return status
        error, turned = self._get("error"), self._get("reorientation")
        self.blackboard.set("reorientation", None)  # consumed by any failure: never read by a later one
        r = self._get("result")
        if (turned is None or error is None or error.code is not FailureCode.WRONG_FACE
                or self.turns >= self.max_reorientations or not isinstance(r, PlaceResult)):
            return status
        self.turns += 1
        self.blackboard.set("estimate", turned)
        self.blackboard.set("error", None)
        r.strategy, r.z_p_G, r.reorientations = REORIENTED, turned.z_p_G.tolist(), self.turns
        r.failure_code = r.failure_message = r.failed_phase = None
        r.corrections, r.residual_tilt = 0, None
        self.feedback_message = f"{error.message}: placing again with the base down ({self.turns}/{self.max_reorientations})"
        self.logger.info(self.feedback_message)
        return Status.RUNNING
