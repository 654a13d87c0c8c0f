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
Where the run may probe (``probe_on_low_confidence``), an accepted estimate's unconfirmed press
makes the run a probe from that contact (``_demote``: its landed face is weighed, a side turned
base down). Otherwise it is refused as implausible. A suspected contact whose force vanishes (a glitch) resumes the
descent, at most ``MAX_RESUMES`` times. A pad that loses its reading without a table contact
(``Evidence.slip``) stops the descent and the object is estimated again, held still (SLIP_WINDOW
frames, at least the detector's calibration samples): an estimate that is trusted and within
``slip_threshold`` of the one the alignment used means the grasp only settled (the realistic pads
lose 30 % of a reading when a held box turns by 0.2 deg, measured), and the descent goes on with a
contact reference calibrated on those frames, at most ``RECHECKS`` times; a pad left with less than
KEPT_READING of its reading, an estimate that moved, or a load change while held fails
``object_slipped``. It stops the robot on every outcome but "keep going".
With the realistic pads a 1 N object's contact moves them little until the table carries a few
newtons (measured: left pad -0.4 sigma, right +4.4 sigma at 0.7 N): hence the press.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from estimators.base import Estimator
from estimators.types import Observation
from estimators.window import window_estimate
from motion.descent import descent_plan
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.behaviours.slip_watch import SLIP_WINDOW, SlipWatch
from place_skill.contact import ContactConfig, ContactDetector
from place_skill.contact_point import contact_point, reaction
from place_skill.errors import FailureCode
from place_skill.ports import PROBE, UNREAD, Contact
from place_skill.robot import MotionState

PRESS_SPEED = 0.005  # m/s of the confirming press
PRESS_TRAVEL = 0.006  # m at most
PRESS_FORCE = 8.0  # N of load drop at which a contact the pads do not confirm is implausible
PIVOT_DEPTH = 0.08  # m below G: the height prior of the contact point (a typical grasp-to-face distance)
GONE_FRAMES = 3  # frames without force evidence after which a suspected contact was a glitch
MAX_RESUMES = 3  # suspected contacts that vanished, after which the streams are not trusted
RECHECKS = 2  # pad losses a fresh estimate may clear; the next one fails object_slipped
# a pad left with less than this share of the reading it had when the descent began has lost the
# grasp: no recheck (a settling grasp cost the realistic pads 30-42 % of one pad's reading, measured)
KEPT_READING = 0.5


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
        self._contact_config = ContactConfig(threshold, force=cfg.contact_force, calibration_samples=cfg.contact_calibration_samples,
                                             force_limit=cfg.force_limit)
        self.detector = ContactDetector(self._contact_config, has_force=self.robot.has_wrench)
        self.tactile_guard, self.wrench_guard = phase.guards()
        self.travel, self.speed = travel, speed
        q = self.robot.joint_positions()
        if q is None:
            raise _NoJoints
        self.z_start = float(self.robot.kinematics.tcp_pose(q)[2, 3])
        self._confirming_since: float | None = None
        self._gone = 0
        self.resumes = 0
        self.rechecks = 0  # pad losses cleared by a fresh estimate
        self._recheck: list[Observation] | None = None  # frames held still after a pad lost its reading
        self._held: list[float | None] = []  # the wrist's carried load (N) at those frames
        self._lost = ""  # what the detector saw when it did
        self._initial: np.ndarray | None = None  # each pad's mean reading when the descent began (calibrated)
        self.free_wrench: np.ndarray | None = None
        self.reactions: list = []  # (dF_W, dtau_W, o_W) while pressing: locate the contact
        self.slip_watch = None if slip_estimator is None else SlipWatch(slip_estimator, cfg.slip_threshold, cfg.estimate_max_jump,
                                                                        self.robot.pad_layout, phase.executor)
        self._go(q, travel, self.speed)

    def _go(self, q: np.ndarray, travel: float, speed: float) -> None:
        """Plan the move on the phase's executor and start it once planned
        (``PhaseBehaviour.execute_planned``): at once with the simulator's inline executor; on a
        robot's planning thread a Cartesian line (an arm without a lift joint) takes 50-230 ms,
        which must not hold up the tick (bench/bench_phase_ticks.py)."""
        self.phase.execute_planned(descent_plan, q, travel, speed, then=self._started)

    def _started(self, traj) -> None:
        """The planned move runs: the tracking error follows it from now."""
        self.traj, self.t_start = traj, self.robot.now()

    def _tracking_error(self, T_WG: np.ndarray) -> float:
        """m by which G (at ``T_WG`` now) is above where the descent commands it now (0 when on
        track or holding)."""
        if self._confirming_since is not None:
            return 0.0
        q_cmd = self.traj.position(self.robot.now() - self.t_start)
        return max(0.0, float(T_WG[2, 3] - self.robot.kinematics.tcp_pose(q_cmd)[2, 3]))

    def step(self) -> Outcome | None:
        """None while descending; an Outcome (robot stopped) when done."""
        r, now = self.robot, self.robot.now()
        q = r.joint_positions()
        if q is None:
            return self._end(code=FailureCode.SENSOR_DROPOUT, message="joint states lost during the descent")
        tactile = r.tactile()
        if (refusal := self.tactile_guard.check(tactile, now)) is not None:
            return self._end(code=refusal.code, message=f"{refusal.reason} during the descent")
        tactile = np.asarray(tactile, dtype=float)  # converted once for every reader of the frame
        wrench = r.wrench() if r.has_wrench else None
        if r.has_wrench and (refusal := self.wrench_guard.check(wrench, now)) is not None:
            return self._end(code=refusal.code, message=f"{refusal.reason} during the descent")
        if not self.phase.planned():
            return None  # held still while the next move is planned: the streams are checked, nothing else
        if wrench is not None:
            wrench = np.asarray(wrench, dtype=float)
        T_WG = r.kinematics.tcp_pose(q)
        lag = self._tracking_error(T_WG)
        ev = self.detector.update(tactile, now, self.phase.load(wrench, q, T_WG[:3, :3]), lag)
        if wrench is not None and self._confirming_since is None and not ev.force:
            self.free_wrench = wrench if self.free_wrench is None else self.free_wrench + 0.2 * (wrench - self.free_wrench)
        d = self.detector
        if ev.overload:
            return self._end(code=FailureCode.EXCESSIVE_FORCE, message=f"{d.describe()} (limit {self.phase.config.force_limit} N)")
        if self._recheck is not None:
            return self._rechecking(ev, q, tactile, wrench, now)
        if self._initial is None and d.calibrated:
            self._initial = np.maximum(np.asarray(d.reference, dtype=float), 1e-9)
        if ev.slip:
            lost = f"{d.describe()}: a pad lost its reading without a table contact"
            kept = np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1) / self._initial
            if kept.min() < KEPT_READING:
                return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{lost} (it keeps {100 * kept.min():.0f} % of "
                                                                          "its reading): the object slipped in the grasp")
            if self.slip_watch is None or self._confirming_since is not None or self.rechecks >= RECHECKS:
                again = f" again, after {self.rechecks} that a fresh estimate cleared" if self.rechecks else ""
                return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{lost}{again}: the object slipped in the grasp")
            r.stop()  # hold still and estimate again: a slip, or a grasp that settled?
            self.phase._moving = False
            self._recheck, self._held, self._lost = [], [], lost
            return None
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
            if self._gone == 0 and callable(getattr(r, "loosen_grip", None)) and (self._wrist_only() or self._demote()):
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
        self._confirming_since = None
        d.unfreeze()
        return self._go_on(q)

    def _wrist_only(self) -> bool:
        """May a press the pads do not confirm be a contact (released only after the loose-grip
        test)? With ``wrist_only_contact``, and always for a run without a trusted estimate of
        its own: a probe, whose landed face is then weighed (base or side), and a box turned base
        down after a side landing (``TurnBaseDown``). What made the wrist's press alone unsafe were
        side landings of wrong estimates, which these do not have (a Cheez-It turned base down
        touched with the pads at +2.7 / +3.1 sigma, a probed shampoo at +1.8 / +0.4, measured)."""
        return bool(self.phase.config.wrist_only_contact) or self.phase.result().strategy in UNREAD

    def _demote(self) -> bool:
        """A trusted estimate whose press the pads do not confirm: where the run may probe
        (``probe_on_low_confidence``), the estimate is no longer trusted and the run goes on as a
        probe from this contact (True; ``PlaceResult.strategy`` becomes ``probe``): verify pivots
        until a face lands flat and weighs it (base or side), a side is turned base down, the
        release runs the loose-grip test first. Taking such a press as a contact of the accepted
        estimate placed more but left boxes lying on a side with SUCCESS (Panda Cheez-It 1 and 7:
        estimates 1.16-2.0 rad off met the table with a side, which verify found flat; docs/design.md
        "A press the pads feel weakly"): the probe's weighing is what tells that side from the base.
        Asked only after :meth:`_wrist_only` said no (so the run is not an UNREAD one already)."""
        phase = self.phase
        if not bool(phase.param("probe_on_low_confidence")):
            return False
        phase.result().strategy = PROBE
        phase.logger.info("the pads did not confirm the press: the estimate is no longer trusted, the face is found by touch")
        return True

    def _go_on(self, q: np.ndarray) -> Outcome | None:
        """Resume the descent for the rest of its travel from ``q`` (none left: no table contact)."""
        left = self.travel - (self.z_start - float(self.robot.kinematics.tcp_pose(q)[2, 3]))
        if left <= 1e-3:
            return self._end(code=FailureCode.NO_TABLE_CONTACT, message=f"no table contact within {self.travel:.3f} m of descent")
        self._go(q, left, self.speed)
        return None

    def _rechecking(self, ev, q: np.ndarray, tactile, wrench, now: float) -> Outcome | None:
        """Held still after a pad lost its reading: collect SLIP_WINDOW frames, estimate again and
        go on only if the estimate is trusted and the placing normal (in G) stayed within
        ``slip_threshold`` of the estimate the alignment used; a load change meanwhile fails (an
        overload is :meth:`step`'s, checked before this)."""
        d, cfg, est = self.detector, self.phase.config, self.slip_watch.estimator
        if ev.force:
            return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{self._lost}, then the wrist's load changed while "
                                                                      f"holding still ({d.describe()}): the object slipped")
        R_WG = self.robot.kinematics.tcp_pose(q)[:3, :3]
        mocap = self.robot.mocap() if est.needs_mocap else None
        self._recheck.append(Observation(np.asarray(tactile, dtype=float), R_WG,
                                         None if wrench is None else np.asarray(wrench, dtype=float), now, mocap,
                                         self.robot.pad_layout))
        self._held.append(self.phase.load(wrench, q))
        if len(self._recheck) < max(SLIP_WINDOW, self._contact_config.calibration_samples):
            return None
        again, first = window_estimate(est, self._recheck, cfg.estimate_max_jump), self.phase.get("estimate")
        if not again.ok or first is None or first.R_GO is None:
            why = f"{again.status.value}: {again.reason}" if not again.ok else "no estimate to compare with"
            return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{self._lost}, and the object estimated again held "
                                                                      f"still is not trusted ({why}): it may have slipped")
        moved = float(np.arccos(np.clip(again.z_p_G @ first.z_p_G, -1.0, 1.0)))
        if moved > cfg.slip_threshold:
            return self._end(code=FailureCode.OBJECT_SLIPPED, message=f"{self._lost}, and the placing normal estimated again "
                                                                      f"moved by {moved:.2f} rad (> {cfg.slip_threshold}): "
                                                                      "the object slipped in the grasp")
        self.rechecks += 1
        self.detector = ContactDetector(self._contact_config, has_force=self.robot.has_wrench)
        for o, load in zip(self._recheck, self._held, strict=True):  # its references: the frames held still
            self.detector.update(o.tactile, o.timestamp, load)
        self._recheck = None
        self.slip_watch.restart_window()
        return self._go_on(q)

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
