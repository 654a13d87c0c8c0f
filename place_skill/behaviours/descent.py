"""Phase 3, and the descent the verify phase reuses: move G down until a plausible table contact.

:class:`Descent` plans the move (the lift joint, or a Cartesian line), starts it and, per tick,
validates the streams and feeds the contact detector (``place_skill.contact``) with tactile, the
wrist's carried load and the tracking error of the descent (how far G lags behind its command).
At the first frame of force evidence (without F/T: of touch evidence) it stops, then presses on
gently (``PRESS_SPEED``, at most ``PRESS_TRAVEL``) and accepts the contact as soon as the other
evidence agrees (the pads judged against their images just before the stop:
``ContactDetector.freeze``). When the load has dropped by ``PRESS_FORCE`` without the pads
agreeing (a thin object slides along its axis in the grasp and leaves their images alone), the
press is accepted as a contact of the wrist alone (``Contact.pads_agree`` False) if asked to
(``wrist_only_contact``, off by default) and the robot can loosen its grip: the release's
loose-grip test then tells the object standing on the table from the fingertips standing on it.
Otherwise it is refused as implausible. A suspected contact whose force vanishes (a glitch) resumes the
descent, at most ``MAX_RESUMES`` times. It stops the robot on every outcome but "keep going".
With the realistic pads a 1 N object's contact moves them little until the table carries a few
newtons (measured: left pad -0.4 sigma, right +4.4 sigma at 0.7 N): hence the press.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from estimators.base import Estimator
from motion.descent import descent_plan
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.behaviours.slip_watch import SlipWatch
from place_skill.contact import ContactConfig, ContactDetector
from place_skill.contact_point import contact_point, reaction
from place_skill.errors import FailureCode
from place_skill.ports import Contact
from place_skill.robot import MotionState

PRESS_SPEED = 0.005  # m/s of the confirming press
PRESS_TRAVEL = 0.006  # m at most
PRESS_FORCE = 8.0  # N of load drop at which a contact the pads do not confirm is implausible
PIVOT_DEPTH = 0.08  # m below G: the height prior of the contact point (a typical grasp-to-face distance)
GONE_FRAMES = 3  # frames without force evidence after which a suspected contact was a glitch
MAX_RESUMES = 3  # suspected contacts that vanished, after which the streams are not trusted


@dataclass
class Outcome:
    """A descent's end: a contact, or a failure (code, message)."""

    contact: Contact | None = None
    code: FailureCode | None = None
    message: str = ""


class Descent:
    """One descent of at most ``travel`` m at ``speed`` m/s, driven by the owning phase's ticks.
    ``slip_estimator``: the run's estimator, to watch for a slip in free air (None: no watch)."""

    def __init__(self, phase: PhaseBehaviour, threshold: float, speed: float, travel: float,
                 slip_estimator: Estimator | None = None):
        self.phase, self.robot, cfg = phase, phase.robot, phase.config
        self.detector = ContactDetector(
            ContactConfig(threshold, force=cfg.contact_force, calibration_samples=cfg.contact_calibration_samples,
                          force_limit=cfg.force_limit),
            has_force=self.robot.has_wrench,
        )
        self.tactile_guard, self.wrench_guard = phase.guards()
        self.travel, self.speed = travel, speed
        q = self.robot.joint_positions()
        if q is None:
            raise _NoJoints
        self.z_start = float(self.robot.kinematics.tcp_pose(q)[2, 3])
        self._confirming_since: float | None = None
        self._gone = 0
        self.resumes = 0
        self.free_wrench: np.ndarray | None = None
        self.reactions: list = []  # (dF_W, dtau_W, o_W) while pressing: locate the contact
        self.slip_watch = None if slip_estimator is None else SlipWatch(slip_estimator, cfg.slip_threshold, cfg.estimate_max_jump,
                                                                        self.robot.pad_layout)
        self._go(q, travel, self.speed)

    def _go(self, q: np.ndarray, travel: float, speed: float) -> None:
        self.traj = descent_plan(self.robot.kinematics, q, travel, speed)
        self.phase.execute(self.traj)
        self.t_start = self.robot.now()

    def _tracking_error(self, q: np.ndarray) -> float:
        """m by which G is above where the descent commands it now (0 when on track or holding)."""
        if self._confirming_since is not None:
            return 0.0
        q_cmd, _ = self.traj.sample(self.robot.now() - self.t_start)
        m = self.robot.kinematics
        return max(0.0, float(m.tcp_pose(q)[2, 3] - m.tcp_pose(q_cmd)[2, 3]))

    def step(self) -> Outcome | None:
        """None while descending; an Outcome (robot stopped) when done."""
        r, now = self.robot, self.robot.now()
        q = r.joint_positions()
        if q is None:
            return self._end(code=FailureCode.SENSOR_DROPOUT, message="joint states lost during the descent")
        tactile = r.tactile()
        if (refusal := self.tactile_guard.check(tactile, now)) is not None:
            return self._end(code=refusal.code, message=f"{refusal.reason} during the descent")
        wrench = r.wrench() if r.has_wrench else None
        if r.has_wrench and (refusal := self.wrench_guard.check(wrench, now)) is not None:
            return self._end(code=refusal.code, message=f"{refusal.reason} during the descent")
        lag = self._tracking_error(q)
        ev = self.detector.update(tactile, now, self.phase.load(wrench, q), lag)
        if wrench is not None and self._confirming_since is None and not ev.force:
            w = np.asarray(wrench, dtype=float)
            self.free_wrench = w if self.free_wrench is None else self.free_wrench + 0.2 * (w - self.free_wrench)
        d = self.detector
        if ev.overload:
            return self._end(code=FailureCode.EXCESSIVE_FORCE, message=f"{d.describe()} (limit {self.phase.config.force_limit} N)")
        if ev.slip:
            return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{d.describe()}: a pad lost its reading without a table contact: the object slipped in the grasp")
        if self._confirming_since is not None:
            return self._confirm(ev, q, now, wrench)
        suspect = ev.force if r.has_wrench else ev.touch
        if suspect:
            r.stop()
            self._confirming_since, self._lag_at_stop, self._gone = now, lag, 0
            d.freeze()
            self._go(q, PRESS_TRAVEL, min(PRESS_SPEED, self.speed))
            return None
        if (moved := self._slipped(q, tactile, wrench, now)) is not None:
            return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"the re-estimated placing normal jumped by {moved:.2f} rad "
                                                                      f"while lowering (> {self.phase.config.slip_threshold}): the "
                                                                      "object slipped in the hand, or the estimate is not stable")
        if lag > max(0.02, 5 * d.config.stall_error):
            return self._end(code=FailureCode.MOTION_FAILED, message=f"descent blocked {1000 * lag:.0f} mm behind its command without a plausible contact")
        state, why = r.motion_state()
        if state is MotionState.DONE:
            went = self.z_start - float(r.kinematics.tcp_pose(q)[2, 3])
            limit = "max_travel" if went >= self.travel - 2e-3 else "the arm's reach"
            return self._end(code=FailureCode.NO_TABLE_CONTACT,
                             message=f"no table contact within {went:.3f} m of descent (limit: {limit})")
        if state is not MotionState.RUNNING:
            return self._end(code=FailureCode.MOTION_FAILED, message=f"descent {state.value}: {why}")
        return None

    def _confirm(self, ev, q: np.ndarray, now: float, wrench: np.ndarray | None = None) -> Outcome | None:
        """Pressing gently after a suspected contact: agree, resume, or give up."""
        r, d = self.robot, self.detector
        if wrench is not None and self.free_wrench is not None:
            m = r.kinematics
            T = m.tcp_pose(q)
            self.reactions.append(reaction(wrench, self.free_wrench, T[:3, :3].T @ (m.wrist_pose(q)[:3, 3] - T[:3, 3])))
        second = ev.force if r.has_wrench else ev.pressed and (ev.stall or r.motion_state()[0] is not MotionState.RUNNING)
        if ev.touch and second:
            return self._end(contact=self._contact(q))
        dF = d.last_force_change
        if r.has_wrench and dF is not None and dF < -PRESS_FORCE:
            if self._gone == 0 and self.phase.config.wrist_only_contact and callable(getattr(r, "loosen_grip", None)):
                return self._end(contact=self._contact(q, pads_agree=False))
            return self._end(code=FailureCode.SENSOR_INVALID,
                             message=f"implausible contact: the wrist's load dropped by {-dF:.1f} N but the pads did not agree "
                                     f"({d.describe()}): the fingers, not the object, may stand on the table")
        self._gone = self._gone + 1 if not (ev.force if r.has_wrench else ev.touch) else 0
        state, _ = r.motion_state()
        if self._gone < GONE_FRAMES and state is MotionState.RUNNING:
            return None
        if self._gone < GONE_FRAMES:  # pressed the whole way: the table is there, the pads stay silent
            return self._end(code=FailureCode.SENSOR_INVALID,
                             message=f"implausible contact: pressed {1000 * PRESS_TRAVEL:.0f} mm on a contact the pads did not confirm ({d.describe()})")
        self.resumes += 1
        self.reactions = []
        if self.slip_watch is not None:
            self.slip_watch.restart_window()
        if self.resumes > MAX_RESUMES:
            return self._end(code=FailureCode.SENSOR_INVALID, message=f"{self.resumes} suspected contacts vanished: the streams are not trustworthy")
        left = self.travel - (self.z_start - float(r.kinematics.tcp_pose(q)[2, 3]))
        self._confirming_since = None
        d.unfreeze()
        if left <= 1e-3:
            return self._end(code=FailureCode.NO_TABLE_CONTACT, message=f"no table contact within {self.travel:.3f} m of descent")
        self._go(q, left, self.speed)
        return None

    def _slipped(self, q: np.ndarray, tactile, wrench, now: float) -> float | None:
        """Feed the slip watch a free-air frame; the angle the object turned by, once beyond the threshold."""
        w = self.slip_watch
        if w is None:
            return None

        def pose():
            return self.robot.kinematics.tcp_pose(q)[:3, :3], self.robot.mocap() if w.estimator.needs_mocap else None

        return w.update(np.asarray(tactile, dtype=float), None if wrench is None else np.asarray(wrench, dtype=float), now, pose)

    def _contact(self, q: np.ndarray, pads_agree: bool = True) -> Contact:
        d = self.detector
        weight = d.force_reference  # the load the wrist carried in free air
        fw = None if self.free_wrench is None else self.free_wrench.tolist()
        T = self.robot.kinematics.tcp_pose(q)
        z_tcp = float(T[2, 3])
        P_G = contact_point(self.reactions, -PIVOT_DEPTH, T[:3, :3].T @ np.array([0.0, 0.0, 1.0])) if self.reactions else None
        P = None if P_G is None else T[:3, :3] @ P_G + T[:3, 3]
        evidence = d.describe() if pads_agree else f"the wrist's press alone ({d.describe()})"
        return Contact(self.robot.now(), q.tolist(), z_tcp, d.last_change.tolist(), d.last_force_change, self._lag_at_stop,
                       d.reference.tolist(), evidence, weight, fw, None if P is None else P.tolist(), pads_agree)

    def _end(self, contact: Contact | None = None, code: FailureCode | None = None, message: str = "") -> Outcome:
        self.robot.stop()
        self.phase._moving = False
        return Outcome(contact, code, message)


class _NoJoints(Exception):
    pass


class LowerUntilContact(PhaseBehaviour):
    phase = "lower"

    def __init__(self, name: str = "LowerUntilContact", **kw):
        super().__init__(name, **kw)
        self.descent: Descent | None = None

    def _start(self) -> None:
        self.descent = None
        try:
            self.descent = Descent(self, float(self.param("contact_threshold")), float(self.param("descent_speed")),
                                   float(self.param("max_travel")), self.trusted_estimator())
        except _NoJoints:
            self._error = (FailureCode.SENSOR_DROPOUT, "no joint state")

    def _step(self) -> Status:
        out = self.descent.step()
        if out is None:
            self.feedback_message = "lowering" if self.descent.detector.calibrated else "lowering (calibrating contact reference)"
            return Status.RUNNING
        if out.contact is None:
            return self.fail(out.code, out.message)
        self.blackboard.set("contact", out.contact)
        r = self.result()
        r.contact_height, r.touched_table = out.contact.tcp_height, True
        self.feedback_message = f"contact at TCP height {out.contact.tcp_height:.3f} m ({out.contact.evidence})"
        return Status.SUCCESS
