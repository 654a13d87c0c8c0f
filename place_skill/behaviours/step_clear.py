"""The release's last step before the retreat (``ReleaseAndRetract``, step 7): the open fingers
must be clear of the object, and where a finger still props it, G steps sideways off it first.

A box that stands but was held a few degrees off its resting pose (the verify phase's residual,
or the re-touch gripping it back to the hand's tilt) rocks back towards its base as the fingers
let go, and the open finger on that side can be in its way: the box then leans on the finger's
edge, tilted a degree or two off its base. Measured on TIAGo (probed Cheez-Its 11, 14, 16 and
19, final tilt 0.01-0.03 rad): 0.35-0.51 N on one finger, steady for over 0.6 s; a box of weight
W, half-thickness a and height h propped at that tilt pushes about W a / h (0.49 N for the
Cheez-It). Retreating straight up drags the finger along the box's side: the retreat's
clear-check stops the arm (``gripper_not_clear``), the box standing and the skill failed.

So before the retreat: while the open gripper feels a push above ``LEAN_FORCE``, wait at most
``SETTLE_TIME`` for it to fade (the box rocking back as the fingers let go); if it stays, move
G horizontally away from the push (the wrist reads the load the finger carries, so the push on
the finger points along its horizontal part reversed), at ``SIDESTEP_SPEED``, at most
``SIDESTEP_MAX`` (and ``SIDESTEP_MARGIN`` less than the open fingers' clearance of the object,
so the other finger does not reach it; a step shorter than ``SIDESTEP_MIN`` is not tried), and
stop once the push has been below ``LEAN_FORCE`` for ``ALARM_FRAMES`` frames. A propped box then
rocks back onto its base. A box that leans on the finger because it is falling
over follows the finger and keeps pushing (harder, as it tips further): the step ends with the
push still there and the phase fails ``gripper_not_clear``, the arm stopped; a push that grows
above the staying limit fails ``object_dropped`` as in the staying check. A push that is not
horizontal (a finger resting on the object's top) is not stepped off: ``gripper_not_clear``.

Mixed into :class:`~place_skill.behaviours.release.ReleaseAndRetract`, whose ``_force`` (the
tared wrist force in G), ``weight`` and stage machine it uses."""

from __future__ import annotations

from functools import partial

import numpy as np
from py_trees.common import Status

from motion.descent import cartesian_line
from motion.errors import MotionError
from place_skill.errors import FailureCode, from_exception

SETTLE_TIME = 0.6  # s the open gripper waits for a push to fade before stepping off it
SIDESTEP_MAX = 0.01  # m: G's sideways step at most (the open TIAGo gripper clears a 6 cm box by 15 mm each side)
SIDESTEP_MARGIN = 0.003  # m the other finger keeps from the object at the step's end (the step stays this short of the clearance)
SIDESTEP_MIN = 0.005  # m: a shorter step is not tried (TOPP-RA found no timing of a 3 mm line, measured)
SIDESTEP_SPEED = 0.01  # m/s
MIN_HORIZONTAL = 0.7  # share of the push that must be horizontal for a sidestep to make sense


class StepClear:
    def _begin_clearing(self) -> None:
        """Called once the gripper is open for the last time: the next ticks clear the fingers."""
        self._stage, self._clear_since, self._quiet, self._leans, self._pushed = "clearing", self.robot.now(), 0, 0, False

    def _push_W(self, q) -> np.ndarray | None:
        """The tared wrist force in W (N): the load the fingers carry; None without a wrench."""
        if self._force is None:
            return None
        return self.robot.kinematics.tcp_pose(q)[:3, :3] @ self._force

    def _clear(self, q, lean_limit: float, lean_force: float, alarm_frames: int) -> Status | None:
        """One frame of the clearing: None once the fingers are clear (the retreat may start),
        RUNNING while waiting or stepping, a FAILURE when the push stays or grows."""
        push = self._push_W(q)
        if push is None:
            return None  # no wrench: the retreat goes as before (nothing to read a push from)
        size = float(np.linalg.norm(push))
        self._quiet = self._quiet + 1 if size <= lean_force else 0
        self._pushed = self._pushed or size > lean_force
        if self._quiet >= (1 if not self._pushed else alarm_frames):
            if self._stage == "clearing":
                return None  # nothing pushes (a clean release leaves at once), or the push faded
            self.robot.stop()
            self._moving = False
            stepped = float(np.linalg.norm(self.robot.kinematics.tcp_pose(q)[:3, 3] - self._step_from))
            self.logger.info(f"stepped {1000 * stepped:.1f} mm off the object before the retreat")
            return None
        self._leans = self._leans + 1 if size > lean_limit else 0
        if self._leans >= alarm_frames:
            return self.fail(FailureCode.OBJECT_DROPPED, f"the object pushes on the open gripper with {size:.2f} N "
                                                         f"(> {lean_limit:.2f} N) as it clears: it is tipping")
        if self._stage == "clearing":
            if self.robot.now() - self._clear_since < SETTLE_TIME:
                self.feedback_message = "waiting for the object to settle off the fingers"
                return Status.RUNNING
            return self._start_sidestep(q, push, size)
        state = self.await_motion("stepping off the object", "the sideways step")
        if state is not None:
            return state
        return self.fail(FailureCode.GRIPPER_NOT_CLEAR, f"the open gripper still feels {size:.2f} N after stepping "
                                                        f"{1000 * self._step_cap:.0f} mm off it: the object leans on a "
                                                        "finger; the arm stopped")

    def _step_length(self) -> float:
        """m G may step sideways: SIDESTEP_MAX, or less where the open fingers clear the object by less
        (half of the opening now minus the width they held it at, less SIDESTEP_MARGIN); 0 when the
        gripper reports no opening (the clearance is unknown)."""
        now, held = self.robot.gripper_opening(), self._closed_at
        if now is None or held is None:
            return 0.0
        return float(min(SIDESTEP_MAX, 0.5 * (now - held) - SIDESTEP_MARGIN))

    def _start_sidestep(self, q, push: np.ndarray, size: float) -> Status:
        horizontal = np.array([push[0], push[1], 0.0])
        if np.linalg.norm(horizontal) < MIN_HORIZONTAL * size:
            return self.fail(FailureCode.GRIPPER_NOT_CLEAR, f"the open gripper feels {size:.2f} N, not sideways "
                                                            f"({push[2]:+.2f} N vertical): a finger rests on the "
                                                            "object; the arm stopped")
        step = self._step_length()
        if step < SIDESTEP_MIN:
            return self.fail(FailureCode.GRIPPER_NOT_CLEAR, f"the open gripper feels {size:.2f} N and its fingers clear the "
                                                            "object too little to step off it; the arm stopped")
        direction = -horizontal / np.linalg.norm(horizontal)  # the finger is pushed along -load
        try:
            self._planning = "no sideways step off the object from here"
            self.execute_planned(partial(cartesian_line, lock_lift=False), q, direction, step, SIDESTEP_SPEED)
        except MotionError as exc:
            return self.fail(from_exception(exc), f"no sideways step off the object from here: {exc}")
        self._stage, self._quiet, self._step_cap = "sidestepping", 0, step
        self._step_from = self.robot.kinematics.tcp_pose(q)[:3, 3].copy()
        self.feedback_message = f"stepping off the object ({size:.2f} N on a finger)"
        return Status.RUNNING
