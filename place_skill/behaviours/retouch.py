"""The release's re-touch (``ReleaseAndRetract``, step 6): after the stay time the fingers close
on the object again; where they stop and what the run's estimator says of the re-gripped object
decide whether it stood still (``_stay_estimator`` says which estimator asks). Where the run's
estimator could not read the object (its first estimate was refused: a probe, or a box turned
base down after a probe's side landing, ``TurnBaseDown``) its answer for the re-gripped object is
compared with its answer for the same object held on the table just before the release
(``_hold_reference``), not with the vertical: standing Cheez-Its came back 0.76-1.28 rad "from
vertical" and 0.0004-0.12 rad from where they were held (measured). Mixed into :class:`~place_skill.behaviours.release.ReleaseAndRetract`,
whose state (``contact``, ``_closed_at``, ``_stage``) and ``run_estimator`` it uses."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from estimators.types import Observation
from estimators.window import window_estimate
from motion.rotation import Z
from place_skill.errors import FailureCode
from place_skill.ports import UNREAD

RETOUCH_TIMEOUT = 1.5  # s the re-closing fingers have to find the object again (they close from open in ~0.9 s)
RETOUCH_SETTLE = 0.2  # s the fingers must have stood still (or the pads touched) before the verdict
RETOUCH_TOLERANCE = 0.003  # m the re-closed fingers may stop narrower than they held the object
STAY_FRAMES = 10  # frames of the re-gripped object the re-estimate takes its median over
TOUCH_CHANGE = 0.01  # mean normalised load above the free-air reference that counts as touching (no opening reported)


class Retouch:
    def _hold_reference(self, tactile) -> bool:
        """Before the release, the object held with the table carrying it: collect STAY_FRAMES
        frames for the re-touch's relative judgement, where it applies (an UNREAD strategy, a
        re-touch and a stay estimator). True once collected or not needed."""
        if self.result().strategy not in UNREAD or not self.config.retouch or (est := self._stay_estimator()) is None:
            return True
        self._held_frames.append(self._observation(est, tactile))
        return len(self._held_frames) >= STAY_FRAMES

    def _observation(self, est, tactile) -> Observation:
        q = self.robot.joint_positions()
        R_WG = self.robot.kinematics.tcp_pose(q)[:3, :3]
        mocap = self.robot.mocap() if est.needs_mocap else None
        return Observation(np.asarray(tactile, dtype=float), R_WG, self.contact.free_wrench if est.needs_wrench else None,
                           self.robot.now(), mocap, self.robot.pad_layout)

    def _begin_retouch(self) -> None:
        """Close the fingers again and start watching where they stop."""
        self.robot.close_gripper()
        self._stage, self._retouch_at, self._touching_since = "retouch", self.robot.now(), None
        self._openings: list[tuple[float, float | None]] = []  # (time, opening) while closing
        self._regrip: list[Observation] = []  # frames of the re-gripped object for the re-estimate

    def _retouch(self, tactile) -> Status:
        """Close the fingers on the object again once it had time to tip: they must stop where they
        held it before opening (within RETOUCH_TOLERANCE), else it moved or fell: fail, holding
        whatever they caught. A gripper that reports no opening is judged by the pads' touch."""
        now = self.robot.now()
        opening = self.robot.gripper_opening()
        self._openings.append((now, opening))
        if opening is None or self._closed_at is None:
            touching = self._touching(tactile)
            settled = touching and (self._touching_since is not None and now - self._touching_since >= RETOUCH_SETTLE)
            self._touching_since = (self._touching_since or now) if touching else None
        else:
            old = [o for t, o in self._openings if now - t >= RETOUCH_SETTLE]
            settled = bool(old) and abs(old[-1] - opening) < 2e-4
        if not settled:
            if now - self._retouch_at > RETOUCH_TIMEOUT:
                return self.fail(FailureCode.OBJECT_MOVED, "the re-closing fingers found nothing where the object "
                                                           "stood: it fell after the release")
            self.feedback_message = "re-touching the object"
            return Status.RUNNING
        if opening is not None and self._closed_at is not None:
            moved = self._closed_at - opening
            self.result().retouch_offset = float(moved)
            if moved > RETOUCH_TOLERANCE:
                return self.fail(FailureCode.OBJECT_MOVED, f"the re-closing fingers stopped {1000 * moved:.1f} mm "
                                                           "narrower than they held the object: it moved or fell "
                                                           "after the release")
        elif not self._touching(tactile):
            return self.fail(FailureCode.OBJECT_MOVED, "the re-closing pads found nothing: the object fell after the release")
        if (est := self._stay_estimator()) is not None:
            self._regrip.append(self._observation(est, tactile))
            if len(self._regrip) < STAY_FRAMES:
                self.feedback_message = "re-estimating the standing object"
                return Status.RUNNING
            again = window_estimate(est, self._regrip, self.config.estimate_max_jump)
            if not again.ok:  # no trusted estimate of the re-gripped object: standing is not shown
                return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"the re-estimate of the re-gripped object came back "
                                                                    f"{again.status.value} ({again.reason}): cannot confirm "
                                                                    "that it stands; it is held again")
            # the axis, not the direction: with the table carrying the object, gravity no longer tells
            # the estimators which end is down (a standing cuboid came back 2.50 rad "from vertical");
            # a fall turns the axis by ~90 deg, which this still sees
            axis = self._regrip[-1].R_WG @ again.z_p_G
            reference, against = Z, "from vertical"
            if self._held_frames:
                before = window_estimate(est, self._held_frames, self.config.estimate_max_jump)
                if not before.ok:
                    return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"the estimate of the object held before the release "
                                                                        f"came back {before.status.value} ({before.reason}): "
                                                                        "nothing to compare the re-gripped one with; it is held again")
                reference, against = self._held_frames[-1].R_WG @ before.z_p_G, "from where it was held before the release"
            tilt = float(np.arccos(np.clip(abs(axis @ reference), 0.0, 1.0)))
            self.result().stay_tilt = tilt
            if tilt > self.config.stay_tilt:
                return self.fail(FailureCode.OBJECT_MOVED, f"re-estimated after the release, the placing axis is "
                                                           f"{tilt:.2f} rad {against} (> {self.config.stay_tilt}): "
                                                           "the object fell over; it is held again")
        self.robot.open_gripper()
        self._stage = "reopening"
        self.feedback_message = "the object stood still: opening again"
        return Status.RUNNING

    def _stay_estimator(self):
        """The estimator that judges the re-gripped object, in its coarse form (standing or fallen is
        a question of ~0.7 rad, see ``Estimator.coarse``); None if there is none. The run's own, if
        it reads the pads or the motion capture (an F/T-only one cannot: the table carries the
        object). One that reads the pads *and* the wrench is replaced by the robot's pads-only
        network (``pads_judge``) where that loads: with the table carrying the object the wrench
        says nothing about it, and the free-air wrench stored at the contact is a reading of
        another moment (docs/design.md 20e). Asked even when the run's first estimate was refused
        (a probing run): standing is then shown by its coarse answer or not at all
        (``placement_unconfirmed``), never by the fingers' width alone, which an object that fell in
        the plane of the pads keeps (docs/safety.md)."""
        est = self.run_estimator()
        if est is None or not (est.needs_tactile or est.needs_mocap):
            return None
        if est.needs_tactile and est.needs_wrench and (pads := self.pads_judge()) is not None:
            return pads.coarse()
        return est.coarse()

    def _pad_change(self, tactile) -> np.ndarray:
        """Each pad's mean reading above its free-air reference at the contact (2,)."""
        return np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1) - np.asarray(self.contact.reference)

    def _touching(self, tactile) -> bool:
        """Both pads loaded beyond their free-air reference (no opening reported)."""
        return bool(np.all(self._pad_change(tactile) > TOUCH_CHANGE))
