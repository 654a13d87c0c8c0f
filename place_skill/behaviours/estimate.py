"""Phase 1: validate every parameter, wait for fresh sensor data, estimate R^G_O' from a window.

Nothing moves in this phase. It fails before any motion on a bad parameter, an unknown estimator,
a sensor stream that stays missing for ``sensor_wait`` s, or an invalid frame. The estimate is the
windowed one of ``estimators.window`` over ``estimate_window`` s of frames. A ``low_confidence``
estimate succeeds only with ``probe_on_low_confidence`` (the result's strategy becomes ``probe``
and the verify phase finds the placing face by touch); otherwise it fails with the estimator's code.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from estimators.types import Observation
from estimators.types import Status as EstStatus
from estimators.window import window_estimate
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.config import BLACKBOARD_PARAMETERS, CARTESIAN_SPEED_LIMIT, validate_parameter
from place_skill.errors import FailureCode, from_estimate
from place_skill.ports import PROBE, PlaceResult
from place_skill.robot import gripper_pose

MIN_WINDOW_FRAMES = 3


class EstimatePlacingNormal(PhaseBehaviour):
    phase = "estimate"

    def __init__(self, name: str = "EstimatePlacingNormal", **kw):
        super().__init__(name, **kw)  # ``cache``: the loaded estimators, shared with the later phases

    def setup(self, **kwargs) -> None:
        """Also loads the configured estimator now (a model file takes ~1 s to load with torch), so
        the first run does not stall; a failure here is reported again when the phase runs."""
        super().setup(**kwargs)
        name = self.param("estimator")
        if validate_parameter("estimator", name) is None:
            try:
                self.load_estimator(name)
            except Exception as exc:
                self.logger.warning(f"estimator {name!r} could not be loaded at setup: {exc}")

    def _max_descent_speed(self) -> float:
        m = self.robot.kinematics
        return float(m.limits.velocity[m.lift_index]) if m.lift_index is not None else CARTESIAN_SPEED_LIMIT

    def _start(self) -> None:
        self.blackboard.set("result", PlaceResult(estimator=str(self.param("estimator"))))
        for k in ("estimate", "observation", "correction", "contact", "reorientation", "error"):
            self.blackboard.set(k, None)
        self._window: list[Observation] = []
        self._tactile_guard, self._wrench_guard = self.guards()
        self._est = None
        self._waiting = ""
        for k in BLACKBOARD_PARAMETERS:  # every parameter, before anything moves
            if (why := validate_parameter(k, self.param(k), self._max_descent_speed())) is not None:
                self._error = (FailureCode.UNKNOWN_ESTIMATOR if k == "estimator" else FailureCode.BAD_PARAMETER, why)
                return
        if not self.robot.has_wrench and not self.config.tactile_only_contact:
            self._error = (FailureCode.BAD_PARAMETER, "this robot has no wrist F/T sensor, and the table contact by touch "
                                                      "alone is not safe under realistic pads (their free-air creep passes for a "
                                                      "contact: docs/safety.md); set tactile_only_contact to run anyway")
            return
        try:
            self._est = self.load_estimator(self.param("estimator"))
        except Exception as exc:  # e.g. a missing or mismatched model file
            self._error = (FailureCode.INVALID_INPUT, f"estimator {self.param('estimator')!r} could not be created: {exc}")

    def _wait(self, what: str, code: FailureCode = FailureCode.SENSOR_DROPOUT) -> Status:
        """RUNNING while fresh data may still come; a failure after ``sensor_wait`` s."""
        if self.waited() >= self.config.sensor_wait:
            return self.fail(code, f"{what} for {self.waited():.2f} s")
        self.feedback_message = f"waiting for {what.replace('no ', '')}"
        return Status.RUNNING

    def _step(self) -> Status:
        est, now = self._est, self.robot.now()
        q = self.robot.joint_positions()
        if q is None:
            return self._wait("no fresh joint state")
        tactile = self.robot.tactile()  # also kept by estimators that do not need it: the slip check's reference
        refusal = self._tactile_guard.check(tactile, now)
        if refusal is not None and (est.needs_tactile or refusal.code is not FailureCode.SENSOR_DROPOUT):
            return self._wait(refusal.reason) if refusal.code is FailureCode.SENSOR_DROPOUT else self.refuse(refusal)
        wrench = self.robot.wrench() if (est.needs_wrench or self.robot.has_wrench) else None
        if est.needs_wrench or wrench is not None:
            refusal = self._wrench_guard.check(wrench, now)
            if refusal is not None and (est.needs_wrench or refusal.code is not FailureCode.SENSOR_DROPOUT):
                return self._wait(refusal.reason) if refusal.code is FailureCode.SENSOR_DROPOUT else self.refuse(refusal)
        mocap = self.robot.mocap() if est.needs_mocap else None
        if est.needs_mocap and mocap is None:
            return self._wait("no motion-capture data")
        R_WG = gripper_pose(self.robot, q)[:3, :3]
        self._window.append(Observation(tactile, R_WG, wrench, now, mocap, self.robot.pad_layout))
        span = self._window[-1].timestamp - self._window[0].timestamp
        if len(self._window) < MIN_WINDOW_FRAMES or span < self.config.estimate_window - 1e-9:
            self.feedback_message = f"collecting frames ({len(self._window)})"
            return Status.RUNNING
        return self._conclude(window_estimate(est, self._window, self.config.estimate_max_jump))

    def _conclude(self, e) -> Status:
        self.blackboard.set("estimate", e)
        self.blackboard.set("observation", self._window[-1])
        r = self.result()
        r.estimated_at, r.confidence = self.robot.now(), e.confidence
        r.z_p_G = None if e.R_GO is None else e.z_p_G.tolist()
        if e.status is EstStatus.OK:
            self.feedback_message = f"z_p^G = {np.round(e.z_p_G, 3).tolist()}"
            return Status.SUCCESS
        if e.status is EstStatus.LOW_CONFIDENCE and bool(self.param("probe_on_low_confidence")):
            if not self.robot.has_wrench:  # the probe finds the face by pivoting on the wrist's reaction
                return self.fail(from_estimate(e.status), f"{e.reason}; probing needs a wrist F/T sensor to find "
                                                          "the face by touch, and this robot has none")
            r.strategy = PROBE
            self.feedback_message = f"estimate not trusted ({e.reason}): the placing face will be found by touch"
            return Status.SUCCESS
        return self.fail(from_estimate(e.status), e.reason)
