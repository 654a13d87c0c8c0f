"""Phase 2: turn the object upright. Corrective rotation, feasibility check, 20-seed IK,
kept-in-place path, TOPP-RA (planned on the executor, polled), execution, settling, checks.

During the motion every tactile and wrench frame is validated, and a wrist force change beyond
``force_limit`` (the object hit something) stops the arm. After settling, the same estimator runs
again on the frames of the settling window: the object does not move in the hand during a good
alignment, so its placing normal in G must be where it was; a change beyond ``slip_threshold`` rad
means it slipped, and the phase fails with ``object_slipped`` instead of descending on a stale
estimate. (Comparing the raw pads' patterns instead does not work with the realistic pads: the
sparse pattern of a flat face moves with the direction of gravity; measured on 40 alignments
without a slip, 1 - correlation reached 0.56 at the 99th percentile, against a median of 0.37 for
a 0.15 rad slip.) A re-estimate that is not ``ok`` leaves the check undecided, not failed. With the
``probe`` strategy there is nothing to align yet: the phase succeeds at once.
"""

from __future__ import annotations

from concurrent.futures import Future

import numpy as np
from py_trees.common import Status

from estimators.types import Observation
from estimators.window import window_estimate
from motion.alignment import AlignmentOptions, plan_alignment
from motion.rotation import Z
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.errors import FailureCode, from_exception
from place_skill.ports import PROBE, Correction
from place_skill.robot import gripper_pose


class AlignObject(PhaseBehaviour):
    phase = "align"

    def __init__(self, name: str = "AlignObject", placing_configurations=(), **kw):
        super().__init__(name, **kw)
        self.placing_configurations = tuple(placing_configurations)

    def setup(self, **kwargs) -> None:
        """Also imports TOPP-RA now, so the first alignment plan does not wait ~1.5 s for it."""
        super().setup(**kwargs)
        from motion.trajectory import load_toppra

        load_toppra()

    def _start(self) -> None:
        self._future: Future | None = None
        self._executing, self._plan, self._done_at, self._skip = False, None, None, False
        self._after: list[Observation] = []
        self._tactile_guard, self._wrench_guard = self.guards()
        self._force_ref: float | None = None
        if self.result().strategy == PROBE:
            self._skip = True
            return
        e = self.get("estimate")
        if e is None or not e.ok:
            self._error = (FailureCode.INVALID_INPUT, "no trusted estimate on the blackboard")
            return
        q = self.robot.joint_positions()
        if q is None:
            self._error = (FailureCode.SENSOR_DROPOUT, "no joint state")
            return
        self._z_p_G = e.z_p_G
        self._estimator = est = self.trusted_estimator()
        self._needs_mocap = bool(est is not None and est.needs_mocap)
        self._future = self.submit(plan_alignment, q, e.z_p_G, self._options(), self.placing_configurations)

    def _options(self) -> AlignmentOptions:
        reach = min(self.config.descent_reach, float(self.param("max_travel")))
        return AlignmentOptions(path=self.config.path, descent_reach=reach)

    def _watch(self) -> Status | None:
        """Validate the streams while moving; stop on a collision force."""
        now, q = self.robot.now(), self.robot.joint_positions()
        tactile = self.robot.tactile()
        if (refusal := self._tactile_guard.check(tactile, now)) is not None:
            return self.refuse(refusal)
        if self.robot.has_wrench:
            wrench = self.robot.wrench()
            if (refusal := self._wrench_guard.check(wrench, now)) is not None:
                return self.refuse(refusal)
            f = self.load(wrench, q)
            if f is not None:
                self._force_ref = f if self._force_ref is None else self._force_ref
                if abs(f - self._force_ref) > self.config.force_limit:
                    return self.fail(FailureCode.EXCESSIVE_FORCE, f"the wrist's load changed by {f - self._force_ref:.1f} N while aligning")
        if self._done_at is not None and q is not None:
            R_WG = self.robot.kinematics.tcp_pose(q)[:3, :3]
            wrench = self.robot.wrench() if self.robot.has_wrench else None
            mocap = self.robot.mocap() if self._needs_mocap else None
            self._after.append(Observation(tactile, R_WG, wrench, now, mocap, self.robot.pad_layout))
        return None

    def _step(self) -> Status:
        if self._skip:
            self.feedback_message = "probe strategy: nothing to align before the first touch"
            return Status.SUCCESS
        if not self._executing:
            if not self._future.done():
                self.feedback_message = "planning"
                return Status.RUNNING
            exc = self._future.exception()
            if exc is not None:
                return self.fail(from_exception(exc), f"{type(exc).__name__}: {exc}")
            self._plan = p = self._future.result()
            self.blackboard.set("correction", Correction(p.R_GG, p.angle, p.path_kind, p.trajectory.duration))
            self.result().correction_angle = p.angle
            self.execute(p.trajectory)
            self._executing = True
        if (failed := self._watch()) is not None:
            return failed
        if (waiting := self.await_motion("turning the object upright", "alignment trajectory")) is not None:
            return waiting
        if self._done_at is None:
            self._done_at = self.robot.now()
        if self.robot.now() - self._done_at < self.config.settle_time or not self._after:
            self.feedback_message = "settling"
            return Status.RUNNING
        T = gripper_pose(self.robot)
        err = float(np.arccos(np.clip((T[:3, :3] @ self._z_p_G) @ Z, -1, 1)))
        if err > self.config.alignment_tolerance:
            return self.fail(FailureCode.MOTION_FAILED, f"reached orientation is {err:.3f} rad off the target")
        return self._check_slip()

    def _check_slip(self) -> Status:
        """Re-estimate on the settling window; a moved placing normal (in G) is a slip."""
        e = self.get("estimate")
        est = self._estimator
        self.slip_angle = None
        usable = [o for o in self._after if est is None or not est.needs_mocap or o.mocap_R_WO is not None]
        if est is not None and len(usable) >= 3:
            again = window_estimate(est, usable, self.config.estimate_max_jump)
            if again.ok:
                self.slip_angle = float(np.arccos(np.clip(again.z_p_G @ e.z_p_G, -1.0, 1.0)))
                if self.slip_angle > self.config.slip_threshold:
                    return self.fail(FailureCode.OBJECT_SLIPPED,
                                     f"the placing normal moved by {self.slip_angle:.2f} rad in the hand during the alignment (> {self.config.slip_threshold})")
        self.feedback_message = f"aligned ({self._plan.angle:.3f} rad turn)"
        return Status.SUCCESS
