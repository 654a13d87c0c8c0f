"""A probe's landed face: its base or a side (``VerifyAndCorrect``, mixed in; its stages
``weigh_lift``, ``weighing``, ``weigh_lower`` and ``turn_lift``).

The pads cannot see which face of a box larger than they are has landed. The rule, which needs
no object model (docs/safety.md): *a box stands on its smaller face*. Where a pivot landed the
face, the first-touch point P is one end of it, so with the centre of mass c the face is 2|c - P|
long along the table and the object 2 (c's height above the table) tall above it; c comes from
the wrist's free-air wrench at two orientations (``contact_point.weighed_centre``: the free air
before the contact and the lifted landing; where the hand had not turned between them, a face
landed flat at once, also the lifted hand turned by WEIGH_TURN in free air). A side is
turned base down where it can be (``box_faces``, ``behaviours.reorient.TurnBaseDown``), else held
(``wrong_face``). Uses the phase's ``contact``, ``_P0``, ``_n``, ``_table_z``, ``_plan``,
``_moves``, ``_tcp``, ``_o_G``, ``_dload`` and ``_done``.
"""

from __future__ import annotations

import numpy as np
from py_trees.common import Status

from estimators.types import Estimate, frame_from_normal
from estimators.types import Status as EstStatus
from motion.descent import cartesian_line, descent_plan, retreat_plan
from motion.errors import MotionError
from motion.pivot import pivot_path
from motion.rotation import Z
from place_skill.behaviours.reorient import SOURCE as SIDE_LANDING
from place_skill.box_faces import base_normal, turning_radius
from place_skill.contact_point import weighed_centre
from place_skill.errors import FailureCode, from_exception
from place_skill.ports import PROBE
from place_skill.robot import MotionState

LIFT_OFF = 0.3  # N: a load this close to the free-air one means the object has left the table
LAND_FORCE = 2.0  # N of table force at least, for a frame to count as landed (the centre is a torque
# over a force: at 0.7 N the read noise alone moved it 9.5 mm and a tabasco tilted 20 deg was taken
# for flat, measured; the pivot regulates the force near MEASURE_FORCE)
WEIGH_LIFT = 0.01  # m a probe lifts the landed object to weigh it in free air (which face landed?)
WEIGH_SPEED = 0.02  # m/s of that lift and of the way back down (which stops at LAND_FORCE of table load)
WEIGH_RETURN = 0.01  # m the way back may go below where the lift began
WEIGH_SETTLE = 0.1  # s after the lift before the wrench is read
WEIGH_FRAMES = 10  # frames of free-air wrench averaged
WEIGH_SINGULAR = 0.03  # of the weight: the weighing's smallest singular value below this (the hand turned
# less than ~2.4 deg since the free-air reading before the contact) leaves the centre's height unknown
WEIGH_AGREE = 0.05  # of the weight the two weighings' forces may differ (measured at the probe landings: <= 1 %)
WEIGH_RESIDUAL = 0.005  # N m of torque the weighed centre may leave unexplained (measured: 0.3-1.4 mN m; a wrench
# offset of 0.1 N m leaves ~50 mN m: a fault campaign's wrench spike during a weighing gave a "143 cm" face)
WEIGH_TURN = np.radians(10.0)  # rad the hand turns in free air for a second weighing where it had turned too little
WEIGH_TURN_RISE = 0.02  # m G rises during that turn (the lowering side of a face up to ~17 cm long stays off the table)
MIN_FACE = 0.02  # m: a landed face shorter than this (the centre of mass above the corner) is no base
TURN_CLEARANCE = 0.03  # m the turning box keeps above the table (TurnBaseDown: lifted before the turn)
MAX_TURN_LIFT = 0.25  # m a side landing is lifted at most to be turned base down
TURN_LOAD = 3 * LIFT_OFF  # N the lifted side landing's load may differ from its free-air weight (still held as before)


class LandedFace:
    """The weighing and the turn base down of :class:`~place_skill.behaviours.verify.VerifyAndCorrect`."""

    def _start_landed_face(self) -> None:
        """Per-run state (from the phase's ``_start``)."""
        self._T_land: np.ndarray | None = None  # T_WG where a probe's face landed (_landed_face)
        self._weighs: list[np.ndarray] = []  # the free-air wrenches of a probe's weighing
        self._weighed: list[np.ndarray] = []  # their means: lifted at the landing's orientation (and turned, WEIGH_TURN)
        self._weigh_t0 = 0.0  # s: when the weighing's lift ended
        self._turn: tuple[Estimate, str] | None = None  # (base-down estimate, why) while lifting a side to turn it
        self._turn_height = np.inf  # m (W z) G must reach before the side landing can turn

    def _landed_face(self, q: np.ndarray) -> Status:
        """A face landed flat. With a trusted estimate it is the placing face; a probe's could be a
        side. The rule (docs/safety.md): *a box stands on its smaller face*. Where a pivot landed it,
        the first-touch point P is one end of the face, so the face is 2|c - P| long along the table
        and the object 2 (c's height above the table) across it, with c the centre of mass: the probe
        lifts the object WEIGH_LIFT, weighs it (c from the wrench at this orientation and at the
        free-air one before the contact), lowers it back, and goes on only if the face is the base."""
        if self.result().strategy != PROBE:
            return self._done(0.0)
        self._T_land, self._weighs, self._weighed = self._tcp(q).copy(), [], []
        return self._plan(retreat_plan, q, WEIGH_LIFT, WEIGH_SPEED,
                          then=self._moves("lifting the landed object to weigh it", "weigh_lift"))

    def _weighing(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        dload = self._dload(q, wrench)
        if dload < -self.config.force_limit:
            return self.fail(FailureCode.EXCESSIVE_FORCE, f"the wrist's load changed by {dload:.1f} N while weighing")
        if self._stage in ("weigh_turn", "weigh_unturn") and -dload > LIFT_OFF:
            return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"the object touched the table ({-dload:.2f} N) while the "
                                                                "hand turned it in free air to weigh it; held")
        if self._stage != "weighing":
            state, why = self.robot.motion_state()
            if self._stage == "weigh_lower" and -dload >= LAND_FORCE:  # back on its face (the object may have
                self.robot.stop()  # shifted in the hand while lifted: going back by the lift alone pressed 22 N)
                self._moving = False
                return self._face_verdict(q)
            if state is MotionState.RUNNING:
                return Status.RUNNING
            self._moving = False
            if state is not MotionState.DONE:
                return self.fail(FailureCode.MOTION_FAILED, f"weighing move {state.value}: {why}")
            if self._stage == "weigh_lower":
                return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, "the weighed object did not meet the table again "
                                                                    f"within {100 * (WEIGH_LIFT + WEIGH_RETURN):.1f} cm; held")
            if self._stage == "weigh_unturn":
                return self._lower_weighed(q)
            self._stage, self._weigh_t0, self._weighs = "weighing", self.robot.now(), []
        if self.robot.now() - self._weigh_t0 < WEIGH_SETTLE:
            self.feedback_message = "weighing the object in free air"
            return Status.RUNNING
        if dload < -LIFT_OFF:
            return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"the table still carries {-dload:.2f} N of the lifted "
                                                                "object: it cannot be weighed to tell its base from a side; held")
        self._weighs.append(np.asarray(wrench, dtype=float))
        if len(self._weighs) < WEIGH_FRAMES:
            return Status.RUNNING
        self._weighed.append(np.mean(self._weighs, axis=0))
        if len(self._weighed) == 1 and self._weighing_fit(q)[1] < WEIGH_SINGULAR * self._weight():
            return self._turn_to_weigh(q, +1)
        if len(self._weighed) == 2:
            return self._turn_to_weigh(q, -1)
        return self._lower_weighed(q)

    def _lower_weighed(self, q: np.ndarray) -> Status:
        return self._plan(descent_plan, q, WEIGH_LIFT + WEIGH_RETURN, WEIGH_SPEED,
                          then=self._moves("lowering the weighed object back onto its face", "weigh_lower"))

    def _weight(self) -> float:
        return float(np.linalg.norm(self._weighed[0][:3]))

    def _weighing_fit(self, q: np.ndarray) -> tuple[np.ndarray, float, float]:
        """``weighed_centre`` of the free-air wrench before the contact and the weighings so far."""
        o_G, free = self._o_G(q), np.asarray(self.contact.free_wrench, dtype=float)
        return weighed_centre([(w[:3], w[3:], o_G) for w in [free, *self._weighed]])

    def _turn_to_weigh(self, q: np.ndarray, sense: int) -> Status:
        """The hand turned too little since the free-air reading (the face landed flat at once): turn
        it WEIGH_TURN about the pivot's horizontal axis through the lifted P, the landed face's far
        side going up (every point of the object stays above P's height, the hand rising
        WEIGH_TURN_RISE), weigh again there, and turn back (``sense`` -1) before lowering."""
        axis = -self._sense * self._n  # turning about +n lowers the +v side; the face lies on the lowered side
        P = self._P0 + (WEIGH_LIFT if sense > 0 else WEIGH_LIFT + WEIGH_TURN_RISE) * Z

        def plan(kinematics, q, P, axis):
            return pivot_path(kinematics, q, P, axis, sense * WEIGH_TURN, self.config.pivot_speed,
                              min_angle=WEIGH_TURN, rise=sense * WEIGH_TURN_RISE)

        def failed(exc: Exception, q: np.ndarray, wrench: np.ndarray) -> Status:
            if not isinstance(exc, MotionError):
                raise exc
            if sense > 0:
                return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, "the hand turned too little between the two weighings "
                                                                    "to locate the centre of mass, and cannot turn it in free "
                                                                    f"air ({type(exc).__name__}: {exc}); held")
            return self.fail(from_exception(exc), f"cannot turn the weighed object back ({exc}); held")

        stage, what = ("weigh_turn", "turning the lifted object to weigh it again") if sense > 0 else \
            ("weigh_unturn", "turning the weighed object back")
        return self._plan(plan, q, P, axis, then=self._moves(what, stage), failed=failed)

    def _face_verdict(self, q: np.ndarray) -> Status:
        """Base or side, from the two lengths (:meth:`_landed_face`); held where it cannot tell. A
        side is turned base down where it can be (:meth:`_turn_base_down`)."""
        c_G, s, left = self._weighing_fit(q)
        weight = self._weight()
        before = float(np.linalg.norm(np.asarray(self.contact.free_wrench, dtype=float)[:3]))
        if any(abs(float(np.linalg.norm(w[:3])) - before) > WEIGH_AGREE * before for w in self._weighed) or left > WEIGH_RESIDUAL:
            return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"the two weighings are not one object at rest ({weight:.2f} "
                                                                f"against {before:.2f} N, {1000 * left:.1f} mN m of torque "
                                                                "unexplained): cannot tell the landed face from a side; held")
        if s < WEIGH_SINGULAR * weight:
            return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, "the hand turned too little between the two weighings "
                                                                "to locate the centre of mass: cannot tell the landed face "
                                                                "from a side; held")
        T = self._T_land
        c = T[:3, :3] @ c_G + T[:3, 3]
        d = c - self._P0
        across = 2.0 * float(c[2] - self._table_z)
        along = 2.0 * float(np.linalg.norm(d - d[2] * Z - (d @ self._n) * self._n))
        self.result().face_lengths = [along, across]
        if along < MIN_FACE or along > across:
            side = f"the landed face is {100 * along:.1f} cm long and the object {100 * across:.1f} cm tall above it: a side, not the base"
            if along < MIN_FACE:  # the centre of mass above a corner: no side of a box
                return self.fail(FailureCode.WRONG_FACE, f"{side}; held")
            return self._turn_base_down(q, c_G, along, across, side)
        return self._done(0.0)

    def _turn_base_down(self, q: np.ndarray, c_G: np.ndarray, along: float, across: float, side: str) -> Status:
        """A box on a side: its base is the face pair normal to the pads and to that side
        (``box_faces.base_normal``). Lift it until it can turn about the grasp axis clear of the
        table; :meth:`_lifting_to_turn` then hands the base-down estimate to ``TurnBaseDown``.
        Held where the side is not normal to the pads, no turn is left, or the lift is too high."""
        if self.result().reorientations >= self.config.max_reorientations:
            return self.fail(FailureCode.WRONG_FACE, f"{side}; held ({self.result().reorientations} reorientation(s) spent)")
        T = self._tcp(q)
        z_p = base_normal(T[:3, :3].T @ Z, c_G)
        if z_p is None:
            return self.fail(FailureCode.WRONG_FACE, f"{side}, and not normal to the pads: no base to turn down; held")
        lift = max(WEIGH_LIFT, self._table_z + turning_radius(c_G, along, across) + TURN_CLEARANCE - float(T[2, 3]))
        if lift > MAX_TURN_LIFT:
            return self.fail(FailureCode.WRONG_FACE, f"{side}; turning it base down needs a {100 * lift:.0f} cm lift "
                                                     f"(> {100 * MAX_TURN_LIFT:.0f}): held")
        e = self.get("estimate")
        self._turn = (Estimate(EstStatus.OK, frame_from_normal(z_p), None, f"base normal from a side landing ({side})",
                               e.estimator if e is not None else "", {"source": SIDE_LANDING}), side)

        def failed(exc: Exception, q: np.ndarray, wrench: np.ndarray) -> Status:
            if not isinstance(exc, MotionError):
                raise exc  # a bug: the phase's exception boundary reports it (internal_error)
            return self.fail(FailureCode.WRONG_FACE, f"{side}; cannot lift it {100 * lift:.0f} cm to turn it "
                                                     f"({type(exc).__name__}: {exc}): held")
        self._turn_height = float(T[2, 3]) + lift - 1e-3  # m (W z) G must reach
        return self._plan(_turn_lift, q, lift, self.config.retreat_speed,
                          then=self._moves("lifting the object to turn its base down", "turn_lift"), failed=failed)

    def _lifting_to_turn(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        """Lifting a side landing (:meth:`_turn_base_down`): once up and carrying the object's whole
        weight again, leave the base-down estimate on ``reorientation`` and fail ``wrong_face``."""
        dload = self._dload(q, wrench)
        if dload < -self.config.force_limit:
            return self.fail(FailureCode.EXCESSIVE_FORCE, f"the wrist's load changed by {dload:.1f} N while lifting a side landing")
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            return Status.RUNNING
        self._moving = False
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"lifting a side landing {state.value}: {why}")
        turned, side = self._turn
        if (z := float(self._tcp(q)[2, 3])) < self._turn_height:
            return self.fail(FailureCode.WRONG_FACE, f"{side}; the arm lifted it only to {100 * (z - self._table_z):.0f} cm "
                                                     f"above the table, {100 * (self._turn_height - z):.0f} cm short of turning it: held")
        if abs(dload) > TURN_LOAD:
            return self.fail(FailureCode.PLACEMENT_UNCONFIRMED, f"{side}; lifted to turn it, the wrist's load is {dload:+.2f} N "
                                                                "off the object's weight: not held as before; held")
        self.blackboard.set("reorientation", turned)
        return self.fail(FailureCode.WRONG_FACE, f"{side}; lifted to turn its base down")


def _turn_lift(kinematics, q: np.ndarray, lift: float, speed: float):
    """G straight up by ``lift`` m with the arm (the lift joint of a robot with one is often near its
    top after a short descent: a lift-joint move is clipped there), else with the lift joint (on a
    robot without one that would be the same Cartesian line again: its error is raised)."""
    try:
        return cartesian_line(kinematics, q, Z, lift, speed)
    except MotionError:
        if kinematics.lift_index is None:
            raise
        return retreat_plan(kinematics, q, lift, speed)
