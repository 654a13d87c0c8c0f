"""Phase 5: release only an object that rests on the table, and leave only when it stayed.

Forces are the wrist's carried load (``place_skill.robot.carried_load``): W while the gripper
carries an object of weight W (measured before the contact), 0 once the table carries it, -P
while the gripper presses it down by P.

1. **Unload**: the descent stops only once the table pushes back, so the object is pressed onto it
   (opening then would let that stored force kick a light object over). G rises slowly until the
   press is gone (load at least ``-PRESS_MARGIN``; without F/T: the pads back near their
   free-air reference), at most ``unload_travel``.
2. **Supported?** (Over ROS, where a stop takes effect late, once G stands still: ``_halted``.) The
   table must carry ``support_fraction`` of W. If it does not (the unloading rose too far: an
   arm's Cartesian motion stops later than a torso), G goes down again at the unloading speed,
   at most ``unload_travel``, until it does or the press exceeds ``RESEAT_PRESS``;
   still not carried: ``not_supported``, the grip stays closed. Without F/T the accepted contact
   (touch that persisted while holding) counts.
3. **Loose-grip test** (robots with ``loosen_grip`` and a known W; a contact of the wrist's press
   alone, ``Contact.pads_agree`` False, is released only after it): for ``LOOSE_FRAMES`` frames
   the fingers stay where they are but squeeze with a force whose friction can carry at most
   ``LOOSE_SHARE`` of W. An object that stands on the table does not move; one that hangs in the
   fingers (their tips, not the object, stand on the table) starts to fall, and the wrist loses
   more than ``drop_fraction`` of W in every frame: the grasp force is restored at once (the
   object has slid a few mm) and the phase fails with ``not_supported``. The opening below sees
   the same fall only once the fingers have left the object, 1-3 cm later (docs/safety.md).
4. **Open** while watching the wrist: if the table stops carrying ``support_fraction`` of W (the
   gripper takes the load back: the support gave way), or the load drops by more than
   ``drop_fraction`` of W (the object tips against a finger and pushes it up), the gripper
   re-closes and the phase fails with ``object_dropped``.
5. **Stayed?** After opening, for ``STAY_TIME`` s, nothing may push on the open gripper (a wrist
   force beyond ``LEAN_FORCE`` or a third of W: the object tipping against a finger), else it
   re-closes and fails with ``object_dropped``.
6. **Re-touch** (``retouch``, on by default): the fingers close again. They must stop within
   ``RETOUCH_TOLERANCE`` of where they held the object (else ``object_moved``), and the run's
   estimator re-estimates the re-gripped object: no trusted estimate -> ``placement_unconfirmed``;
   its placing axis (sign-free: with the table under it the estimators cannot tell up from down)
   more than ``stay_tilt`` from vertical -> ``object_moved`` (both: the object is held again).
   Then the gripper opens again and G retreats by ``retreat_distance``; success only after the
   retreat is done.
7. **Step clear** (``behaviours/step_clear.py``): where an open finger still props the standing
   object (it rocked back towards its base against the finger), wait for the push to fade, else
   step G sideways off it, at most ``SIDESTEP_MAX``; an object that follows the finger fails
   ``gripper_not_clear``, one that pushes harder ``object_dropped``.
8. **Clear?** While G retreats, nothing may push on the open gripper: a wrist force beyond
   ``LEAN_FORCE`` for ``ALARM_FRAMES`` frames means a finger still touches the object (a tall
   object: the fingers are still beside it after the retreat) and drags it; the arm stops there
   and the phase fails with ``gripper_not_clear``. Known gap (docs/safety.md): a box that tips over *in the plane of the pads*
   keeps the closing width and can be re-estimated as standing.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from motion.descent import descent_plan, retreat_plan
from motion.errors import MotionError
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.behaviours.retouch import Retouch
from place_skill.behaviours.step_clear import StepClear
from place_skill.config import validate_parameter
from place_skill.errors import FailureCode, from_exception
from place_skill.robot import MotionState

PRESS_MARGIN = 0.3  # N of remaining press force at which the unloading stops
RESEAT_PRESS = 1.0  # N of press at which going down again to re-seat the object stops
STAY_TIME = 0.6  # s the open gripper must feel nothing after opening
LEAN_FORCE = 0.3  # N
MIN_WEIGHT = 0.15  # N: lighter loads are below the wrist's resolution; tactile evidence decides
TACTILE_STAGES = ("unloading", "halting", "checking", "retouch")  # the stages that act on the pads (opening and staying watch the wrist)
ALARM_FRAMES = 3  # frames a release alarm must hold (the object settling as the fingers let go jolts the wrist for ~1)
LOOSE_SHARE = 0.5  # of W that the loose grip's friction can carry at most (the rest must come from the table)
LOOSE_FRICTION = 1.0  # highest pad-object friction coefficient assumed when sizing the loose grip
LOOSE_FRAMES = 2  # frames of the loose-grip test; a falling object shows in both, a standing one in neither (measured)
HALT_WINDOW = 0.03  # s: after a stop, G's height must stay within HALT_MOTION over this long before the support is judged
HALT_MOTION = 1e-5  # m: "not moving" over HALT_WINDOW (the unloading rises 6e-5 m in it)
HALT_MAX = 0.5  # s: judge the support after this long even if G still creeps


class ReleaseAndRetract(Retouch, StepClear, PhaseBehaviour):
    phase = "release"

    def __init__(self, name: str = "ReleaseAndRetract", unload_travel: float = 0.006, unload_speed: float = 0.002, **kw):
        super().__init__(name, **kw)
        self.unload_travel, self.unload_speed = unload_travel, unload_speed

    def setup(self, **kwargs) -> None:
        """Also loads the re-touch's pads-only judge now (``pads_judge``, if this robot has one),
        so a run whose estimator reads the wrench does not load it mid-release."""
        super().setup(**kwargs)
        self.pads_judge()

    def _start(self) -> None:
        self._stage = "unloading"
        self._tactile_guard, self._wrench_guard = self.guards()
        self._open_force = None
        self._reseated = False
        self._open_done_at = None
        self._alarms = self._pushes = 0
        self._force = None
        self._held_frames = []  # the held object before the release, for a probing run's re-touch (Retouch)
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
        if (refusal := self._tactile_guard.check(tactile, now)) is not None and self._stage in TACTILE_STAGES:
            return self.refuse(refusal)
        wrench = r.wrench() if r.has_wrench else None
        if r.has_wrench and (refusal := self._wrench_guard.check(wrench, now)) is not None:
            return self.refuse(refusal)
        self._force = None if wrench is None else np.asarray(wrench[:3], dtype=float)
        return q, tactile, self.load(wrench, q)

    def _step(self) -> Status:
        """The release's stage machine (unloading, reseating, halting, checking, loosening, opening, staying, retouch,
        reopening, clearing, sidestepping, leaving, retracting), one stage after the other. (Long: the stages read top-down.)"""
        got = self._read()
        if isinstance(got, Status):
            return got
        q, tactile, f = got
        try:  # a move still being planned (on a robot's planning thread): hold, the streams checked
            if not self.planned():
                self.feedback_message = "planning the next move"
                return Status.RUNNING
        except MotionError as exc:
            return self.fail(from_exception(exc), f"{self._planning}: {exc}")
        if self._stage == "unloading" and not self._stop_when(self._unloaded(tactile, f)):
            self.feedback_message = "unloading the table contact"
            return Status.RUNNING
        if self._stage == "reseating" and not self._stop_when(self._not_supported(f) is None or f < -RESEAT_PRESS):
            self.feedback_message = "re-seating the object on the table"
            return Status.RUNNING
        if self._stage == "halting" and not self._halted(q):
            self.feedback_message = "waiting for the arm to stand still"
            return Status.RUNNING
        if self._stage == "checking":
            if (why := self._not_supported(f)) is not None:
                if self.weight is not None and not self._reseated:
                    self._reseated, self._stage = True, "reseating"
                    return self._reseat(q)
                return self.fail(FailureCode.NOT_SUPPORTED, why)
            if not self._hold_reference(tactile):
                self.feedback_message = "reading the held object before the release"
                return Status.RUNNING
            self._closed_at, self._open_force = self.robot.gripper_opening(), f
            if self._loosen():
                return Status.RUNNING
            if not self.contact.pads_agree:
                return self.fail(FailureCode.NOT_SUPPORTED, "the contact rests on the wrist's press alone and the loose-grip "
                                                            "test cannot run: the fingertips may stand on the table, the "
                                                            "gripper stays closed")
            self._start_opening()
        if self._stage == "loosening" and (status := self._loose_test(f)) is not None:
            return status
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
                self._begin_retouch()
            else:
                self._begin_clearing()
        if self._stage == "retouch":
            return self._retouch(tactile)
        if self._stage == "reopening":
            if not self.robot.gripper_is_open():
                self.feedback_message = "opening the gripper again"
                return Status.RUNNING
            self._begin_clearing()
        if self._stage in ("clearing", "sidestepping"):
            if (status := self._clear(q, self._lean_limit(), LEAN_FORCE, ALARM_FRAMES)) is not None:
                return status
            self._stage = "leaving"
        if self._stage == "leaving":
            dist = float(self.param("retreat_distance"))
            if dist > 0 and not self._retreat(q, dist, self.config.retreat_speed):
                return self.fail(*self._error)
            self._stage = "retracting"
            if self._pending is not None:  # planned on a robot's planning thread: it has not started yet
                self.feedback_message = "planning the next move"
                return Status.RUNNING
        if self._stage == "retracting" and (why := self._not_clear()) is not None:
            return self.fail(FailureCode.GRIPPER_NOT_CLEAR, why)
        if self._moving:
            if (waiting := self.await_motion("retracting", "retreat")) is not None:
                return waiting
        self.result().success = True
        self.feedback_message = "released and retracted"
        return Status.SUCCESS

    def _start_opening(self) -> None:
        self.robot.open_gripper()
        self._stage = "opening"

    def _loosen(self) -> bool:
        """Start the loose-grip test (step 3) where it can run; True if it started. Its reference
        is the load before it, ``_open_force``."""
        loosen = getattr(self.robot, "loosen_grip", None)
        if loosen is None or self._open_force is None or self.weight is None:
            return False
        self._loose_force = LOOSE_SHARE * self.weight / (2.0 * LOOSE_FRICTION)  # two pads
        if not loosen(self._loose_force):
            return False
        self._loose_loads, self._stage = [], "loosening"
        self.feedback_message = "testing the support with a loose grip"
        return True

    def _loose_test(self, f) -> Status | None:
        """One frame of the loose grip: RUNNING until LOOSE_FRAMES frames are in; a failure if
        every one lost more than ``drop_fraction`` of W (the object falls in the fingers); else the
        opening starts and None lets the opening's checks run on this frame."""
        self._loose_loads.append(f)
        if len(self._loose_loads) < LOOSE_FRAMES:
            return Status.RUNNING
        lost = min(self._open_force - x for x in self._loose_loads)
        if lost > self.config.drop_fraction * self.weight:  # fail() gives the grip its force back
            return self.fail(FailureCode.NOT_SUPPORTED,
                             f"with the grip loosened to {self._loose_force:.2f} N the wrist lost {lost:.2f} N of the object's "
                             f"{self.weight:.2f} N: it falls in the fingers, so the fingers, not the object, stand on the "
                             "table; gripper re-closed")
        self._start_opening()
        return None

    def fail(self, code: FailureCode, message: str) -> Status:
        """Also ends a loose grip: whatever stops the phase mid-test (the test itself, an invalid
        stream, an exception) must not leave the object in a squeeze that cannot hold it."""
        self._restore_grip()
        return super().fail(code, message)

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:  # preempted or timed out mid-test
            self._restore_grip()
        super().terminate(new_status)

    def _restore_grip(self) -> None:
        if getattr(self, "_stage", None) == "loosening" and self.robot is not None:
            self.robot.close_gripper()
            self._stage = "checking"

    def _retreat(self, q, distance: float, speed: float) -> bool:
        """Start moving G up; False (with ``_error`` set) when no such motion can be planned."""
        try:
            self._planning = "no upward motion from here"
            self.execute_planned(retreat_plan, q, distance, speed)
            return True
        except MotionError as exc:
            self._error = (from_exception(exc), f"no upward motion from here: {exc}")
            return False

    def _stop_when(self, done: bool) -> bool:
        """During a slow move of the unloading or re-seating: once ``done`` (or the move ended),
        stop and go on to the support check, on a robot that ``stops_late`` once G stands still
        (``_halted``); True then."""
        if not done and self.robot.motion_state()[0] is MotionState.RUNNING:
            return False
        self.robot.stop()
        self._moving = False
        if getattr(self.robot, "stops_late", False):
            self._stage, self._halt = "halting", (self.robot.now(), [])
        else:  # the stop has taken effect: judge on this frame
            self._stage = "checking"
        return True

    def _halted(self, q) -> bool:
        """Has G's height stayed within HALT_MOTION over HALT_WINDOW of joint states that arrived
        after the stop (or has HALT_MAX passed)? Then the support check runs on this frame.

        A stop takes effect a few states late over ROS: the unloading rose 0.04 mm further, enough
        to lift a 1 N object off the table (the contact is stiff: ~37 N/mm), and the check on the
        frame of the stop had passed on the still pressed reading (measured: 4 of 6 runs of the
        ROS test ended object_dropped while the object stood upright). Judged on the halted arm
        the lift shows and the re-seat puts it back. Only states that arrived after the stop
        count (a late tick sees an old state twice: no motion, yet not halted). G's height, not
        every joint: a held wrist creeps ~1e-4 rad for 0.4 s without moving G up or down. Not
        in the in-process simulator, whose stop is immediate: there the hold's 3 um sag presses
        fingertips standing on the table 0.46 N harder within one frame, and the loose-grip
        test, measured against the stop frame's load, then misses a hanging lipstick
        (docs/design.md 24)."""
        now = self.robot.now()
        t_stop, samples = self._halt
        arrived = now - (self.robot.age("joints") or 0.0)
        if arrived > t_stop and (not samples or arrived > samples[-1][0]):
            samples.append((arrived, float(self.robot.kinematics.tcp_pose(q)[2, 3])))
        still = False
        if samples:
            last = samples[-1][0]
            recent = [z for t, z in samples if t >= last - HALT_WINDOW]
            still = last - samples[0][0] >= HALT_WINDOW - 1e-9 and max(recent) - min(recent) <= HALT_MOTION
        if still or now - t_stop >= HALT_MAX:
            self._stage = "checking"
            return True
        return False

    def _reseat(self, q) -> Status:
        """Start going down again by at most ``unload_travel`` at the unloading speed."""
        try:
            speed = min(self.unload_speed, self.config.retreat_speed)
            self._planning = "cannot go down again to re-seat the object"
            self.execute_planned(descent_plan, q, self.unload_travel, speed)
        except MotionError as exc:
            return self.fail(from_exception(exc), f"cannot go down again to re-seat the object: {exc}")
        self.feedback_message = "re-seating the object on the table"
        return Status.RUNNING

    def _unloaded(self, tactile, f) -> bool:
        if f is not None and self.weight is not None:
            return f >= -PRESS_MARGIN
        return bool(np.all(self._pad_change(tactile) < 0.5 * float(self.param("contact_threshold"))))

    def _not_staying(self, f) -> str | None:
        """While and after opening: is the object still resting on the table?"""
        if f is None or self.weight is None:
            return None
        if self._stage == "staying" and self._force is not None:
            lean = float(np.linalg.norm(self._force))  # tared: the open gripper holding nothing reads 0
            if lean > self._lean_limit():
                return f"the object pushes on the open gripper with {lean:.2f} N: it is tipping"
        if self.weight - f < self.config.support_fraction * self.weight:
            return f"the wrist took {f:.2f} N of the object's {self.weight:.2f} N back while releasing: its support gave way"
        if self._open_force - f > self.config.drop_fraction * self.weight:
            return f"the object pushed the gripper up by {self._open_force - f:.2f} N while releasing: it is tipping"
        return None

    def _lean_limit(self) -> float:
        """N the open gripper may feel while the object stays (the staying check and the step clear):
        LEAN_FORCE, or a third of W for a heavier object."""
        return max(LEAN_FORCE, (self.weight or 0.0) / 3)

    def _not_clear(self) -> str | None:
        """While retreating: does something push on the open gripper (for ALARM_FRAMES frames)?
        Measured (docs/safety.md): 0.01-0.14 N on clean retreats, 0.36-0.98 N where a finger dragged
        a box up its side. Needs the wrist (tared: the open gripper holding nothing reads 0)."""
        if self._force is None:
            return None
        push = float(np.linalg.norm(self._force))
        self._pushes = self._pushes + 1 if push > LEAN_FORCE else 0
        if self._pushes < ALARM_FRAMES:
            return None
        return (f"the open gripper still feels {push:.2f} N while retreating: a finger touches the object and would "
                "drag it; the arm stopped")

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

