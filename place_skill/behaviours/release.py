"""Phase 5: release only an object that rests on the table, and leave only when it stayed.

Forces are the wrist's carried load (``place_skill.robot.carried_load``): W while the gripper
carries an object of weight W (measured before the contact), 0 once the table carries it, -P
while the gripper presses it down by P.

1. **Unload**: the descent stops only once the table pushes back, so the object is pressed onto it
   (opening then would let that stored force kick a light object over). G rises slowly until the
   press is gone (load at least ``-PRESS_MARGIN``; without F/T: the pads back near their
   free-air reference), at most ``unload_travel``.
2. **Supported?** The table must carry ``support_fraction`` of W. If it does not (the unloading
   rose too far: an arm's Cartesian motion stops later than a torso), G goes down again at the
   unloading speed, at most ``unload_travel``, until it does or the press exceeds ``RESEAT_PRESS``;
   still not carried: ``not_supported``, the grip stays closed. Without F/T the accepted contact
   (touch that persisted while holding) counts.
3. **Open** while watching the wrist: if the table stops carrying ``support_fraction`` of W (the
   gripper takes the load back: the support gave way), or the load drops by more than
   ``drop_fraction`` of W (the object tips against a finger and pushes it up), the gripper
   re-closes and the phase fails with ``object_dropped``.
4. **Stayed?** After opening, for ``STAY_TIME`` s, nothing may push on the open gripper (a wrist
   force beyond ``LEAN_FORCE`` or a third of W: the object tipping against a finger), else it
   re-closes and fails with ``object_dropped``; then G retreats by ``retreat_distance``; success
   only after the retreat is done. A tilted object that tips when let go reaches a finger within
   that time (the open fingers stand 2-3 cm from it): success is reported only for one that stood.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from estimators.types import Observation
from estimators.window import window_estimate
from motion.descent import descent_plan, retreat_plan
from motion.errors import MotionError
from motion.rotation import Z
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.config import validate_parameter
from place_skill.errors import FailureCode, from_exception
from place_skill.robot import MotionState

PRESS_MARGIN = 0.3  # N of remaining press force at which the unloading stops
RESEAT_PRESS = 1.0  # N of press at which going down again to re-seat the object stops
STAY_TIME = 0.6  # s the open gripper must feel nothing after opening
LEAN_FORCE = 0.3  # N
MIN_WEIGHT = 0.15  # N: lighter loads are below the wrist's resolution; tactile evidence decides
ALARM_FRAMES = 3  # frames a release alarm must hold (the object settling as the fingers let go jolts the wrist for ~1)
RETOUCH_TIMEOUT = 1.5  # s the re-closing fingers have to find the object again (they close from open in ~0.9 s)
RETOUCH_SETTLE = 0.2  # s the fingers must have stood still (or the pads touched) before the verdict
RETOUCH_TOLERANCE = 0.003  # m the re-closed fingers may stop narrower than they held the object
STAY_FRAMES = 10  # frames of the re-gripped object the re-estimate takes its median over
TOUCH_CHANGE = 0.01  # mean normalised load above the free-air reference that counts as touching (no opening reported)


class ReleaseAndRetract(PhaseBehaviour):
    phase = "release"

    def __init__(self, name: str = "ReleaseAndRetract", unload_travel: float = 0.006, unload_speed: float = 0.002,
                 cache: dict | None = None, **kw):
        super().__init__(name, **kw)
        self.unload_travel, self.unload_speed = unload_travel, unload_speed
        self._cache = {} if cache is None else cache  # the estimators EstimatePlacingNormal loaded

    def _start(self) -> None:
        self._stage = "unloading"
        self._tactile_guard, self._wrench_guard = self.guards()
        self._open_force = None
        self._reseated = False
        self._open_done_at = None
        self._alarms = 0
        self._force = None
        if (why := validate_parameter("retreat_distance", self.param("retreat_distance"))) is not None:
            self._error = (FailureCode.BAD_PARAMETER, why)
            return
        self.contact = self.get("contact")
        q = self.robot.joint_positions()
        if self.contact is None:
            self._error = (FailureCode.NOT_SUPPORTED, "no table contact on the blackboard: nothing says the table carries the object")
            return
        if q is None:
            self._error = (FailureCode.SENSOR_DROPOUT, "no joint state")
            return
        self.weight = self.contact.weight if (self.contact.weight or 0.0) >= MIN_WEIGHT else None
        speed = min(self.unload_speed, self.config.retreat_speed)
        self._retreat(q, self.unload_travel, speed)

    def _read(self):
        """(q, tactile, force_up) with the streams validated; a Status on failure."""
        r, now = self.robot, self.robot.now()
        q = r.joint_positions()
        if q is None:
            return self.fail(FailureCode.SENSOR_DROPOUT, "joint states lost during the release")
        tactile = r.tactile()
        if (refusal := self._tactile_guard.check(tactile, now)) is not None and self._stage in ("unloading", "checking"):
            return self.refuse(refusal)
        wrench = r.wrench() if r.has_wrench else None
        if r.has_wrench and (refusal := self._wrench_guard.check(wrench, now)) is not None:
            return self.refuse(refusal)
        self._force = None if wrench is None else np.asarray(wrench[:3], dtype=float)
        return q, tactile, self.load(wrench, q)

    def _step(self) -> Status:
        got = self._read()
        if isinstance(got, Status):
            return got
        q, tactile, f = got
        if self._stage == "unloading":
            state, _ = self.robot.motion_state()
            if self._unloaded(tactile, f) or state is not MotionState.RUNNING:
                self.robot.stop()
                self._moving = False
                self._stage = "checking"
            else:
                self.feedback_message = "unloading the table contact"
                return Status.RUNNING
        if self._stage == "reseating":
            state, _ = self.robot.motion_state()
            if self._not_supported(f) is None or f < -RESEAT_PRESS or state is not MotionState.RUNNING:
                self.robot.stop()
                self._moving = False
                self._stage = "checking"
            else:
                self.feedback_message = "re-seating the object on the table"
                return Status.RUNNING
        if self._stage == "checking":
            if (why := self._not_supported(f)) is not None:
                if self.weight is not None and not self._reseated:
                    self._reseated, self._stage = True, "reseating"
                    return self._reseat(q)
                return self.fail(FailureCode.NOT_SUPPORTED, why)
            self._closed_at = self.robot.gripper_opening()
            self.robot.open_gripper()
            self._open_force, self._stage = f, "opening"
        if self._stage in ("opening", "staying"):
            why = self._not_staying(f)
            self._alarms = self._alarms + 1 if why is not None else 0
            if self._alarms >= ALARM_FRAMES:  # persistent, not the settling jolt of the release
                if self._stage == "opening":
                    self.robot.close_gripper()
                    why += "; gripper re-closed"
                return self.fail(FailureCode.OBJECT_DROPPED, why)
        if self._stage == "opening":
            if not self.robot.gripper_is_open():
                self.feedback_message = "opening the gripper"
                return Status.RUNNING
            self._open_done_at, self._stage = self.robot.now(), "staying"
        if self._stage == "staying":
            if self.robot.now() - self._open_done_at < STAY_TIME:
                self.feedback_message = "checking that the object stays"
                return Status.RUNNING
            if self.config.retouch:
                self.robot.close_gripper()
                self._stage, self._retouch_at, self._touching_since, self._openings = "retouch", self.robot.now(), None, []
                self._regrip = []
            else:
                self._stage = "leaving"
        if self._stage == "retouch":
            return self._retouch(tactile)
        if self._stage == "reopening":
            if not self.robot.gripper_is_open():
                self.feedback_message = "opening the gripper again"
                return Status.RUNNING
            self._stage = "leaving"
        if self._stage == "leaving":
            dist = float(self.param("retreat_distance"))
            if dist > 0 and not self._retreat(q, dist, self.config.retreat_speed):
                return self.fail(*self._error)
            self._stage = "retracting"
        if self._moving:
            state, why = self.robot.motion_state()
            if state is MotionState.RUNNING:
                self.feedback_message = "retracting"
                return Status.RUNNING
            self._moving = False
            if state is not MotionState.DONE:
                return self.fail(FailureCode.MOTION_FAILED, f"retreat {state.value}: {why}")
        self.result().success = True
        self.feedback_message = "released and retracted"
        return Status.SUCCESS

    def _retreat(self, q, distance: float, speed: float) -> bool:
        """Start moving G up; False (with ``_error`` set) when no such motion can be planned."""
        try:
            self.execute(retreat_plan(self.robot.kinematics, q, distance, speed))
            return True
        except MotionError as exc:
            self._error = (from_exception(exc), f"no upward motion from here: {exc}")
            return False

    def _reseat(self, q) -> Status:
        """Start going down again by at most ``unload_travel`` at the unloading speed."""
        try:
            speed = min(self.unload_speed, self.config.retreat_speed)
            self.execute(descent_plan(self.robot.kinematics, q, self.unload_travel, speed))
        except MotionError as exc:
            return self.fail(from_exception(exc), f"cannot go down again to re-seat the object: {exc}")
        self.feedback_message = "re-seating the object on the table"
        return Status.RUNNING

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
            q = self.robot.joint_positions()
            R_WG = self.robot.kinematics.tcp_pose(q)[:3, :3]
            mocap = self.robot.mocap() if est.needs_mocap else None
            self._regrip.append(Observation(np.asarray(tactile, dtype=float), R_WG, self.contact.free_wrench if est.needs_wrench else None, now, mocap,
                                            self.robot.pad_layout))
            if len(self._regrip) < STAY_FRAMES:
                self.feedback_message = "re-estimating the standing object"
                return Status.RUNNING
            again = window_estimate(est, self._regrip, self.config.estimate_max_jump)
            if again.ok:
                tilt = float(np.arccos(np.clip((R_WG @ again.z_p_G) @ Z, -1.0, 1.0)))
                self.result().stay_tilt = tilt
                if tilt > self.config.stay_tilt:
                    return self.fail(FailureCode.OBJECT_MOVED, f"re-estimated after the release, the placing normal is "
                                                               f"{tilt:.2f} rad from vertical (> {self.config.stay_tilt}): "
                                                               "the object fell over; it is held again")
        self.robot.open_gripper()
        self._stage = "reopening"
        self.feedback_message = "the object stood still: opening again"
        return Status.RUNNING

    def _stay_estimator(self):
        """The run's estimator if it can judge a re-gripped object (it reads the pads or the
        motion capture; an F/T-only one cannot: the table carries the object), else None."""
        e = self.get("estimate")
        if e is None or not e.ok:
            return None
        est = next((v for v in self._cache.values() if v.name == e.estimator), None)
        if est is None or not (est.needs_tactile or est.needs_mocap):
            return None
        return est

    def _touching(self, tactile) -> bool:
        """Both pads loaded beyond their free-air reference (no opening reported)."""
        change = np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1) - np.asarray(self.contact.reference)
        return bool(np.all(change > TOUCH_CHANGE))

    def _unloaded(self, tactile, f) -> bool:
        if f is not None and self.weight is not None:
            return f >= -PRESS_MARGIN
        change = np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1) - np.asarray(self.contact.reference)
        return bool(np.all(change < 0.5 * float(self.param("contact_threshold"))))

    def _not_staying(self, f) -> str | None:
        """While and after opening: is the object still resting on the table?"""
        if f is None or self.weight is None:
            return None
        if self._stage == "staying" and self._force is not None:
            lean = float(np.linalg.norm(self._force))  # tared: the open gripper holding nothing reads 0
            if lean > max(LEAN_FORCE, self.weight / 3):
                return f"the object pushes on the open gripper with {lean:.2f} N: it is tipping"
        if self.weight - f < self.config.support_fraction * self.weight:
            return f"the wrist took {f:.2f} N of the object's {self.weight:.2f} N back while releasing: its support gave way"
        if self._open_force - f > self.config.drop_fraction * self.weight:
            return f"the object pushed the gripper up by {self._open_force - f:.2f} N while releasing: it is tipping"
        return None

    def _not_supported(self, f) -> str | None:
        if f is not None and self.weight is not None:
            carried = self.weight - f  # by the table: 0 in free air, W when resting
            if carried < self.config.support_fraction * self.weight:
                return (f"the table carries {carried:.2f} N of the object's {self.weight:.2f} N "
                        f"(< {100 * self.config.support_fraction:.0f} %): not resting, the gripper stays closed")
            return None
        if self.contact.force_change is None:
            return None  # no F/T: the accepted contact (touch that persisted) is all the evidence there is
        return f"the object's weight ({self.contact.weight} N) is below what the wrist resolves: support cannot be checked"

