"""Phase 4: verify at table contact that the placing face lies flat, and lay it flat if it does not.

The descent located the contact point P from the wrist wrench while it pressed
(``place_skill.contact_point``). Where P lies says nothing about the tilt: the lowest point of a
tilted face can be anywhere under the gripper (a cylinder tilted 16 deg touched 3 mm from G,
measured). What tells an edge from a face is how the contact answers a turn about P: a face
pressed flat pushes back at once (its support moves towards the side that goes down), an edge lets
the object turn freely until the rest of its face lands. So the phase pivots the object about P
(``motion.pivot``) about the horizontal grasp axis y_G (an estimate's error is a turn about
y_G) at ``pivot_speed``, first bringing G's side down, and watches the reaction's
centre: when it moves from P by more than ``flat_shift`` towards the side going down, or when the
table force jumps within one frame from its regulated level past ``SLAP_LOAD`` (a rigid face lands
faster than its centre can be located), a face carries the load. The turn so far is the measured tilt (``result.contact_tilts``; ~0 for a face
that was flat already) and the face is flat (``residual_tilt`` 0). If ``max_pivot`` passes without
a landing, or the next chunk would bring the hand (``kinematics.hand_points``) within
HAND_CLEARANCE of the table, or the arm cannot turn on that way, the face lies the other way: the
pivot turns back and as far the other way. A pivot
that lifts the object off the table lowers it again slowly, and one that presses it down with more
than RELOCATE_LOAD stops; either locates the contact anew against the table's height found first and
turns on the same way (``max_corrections`` contacts located in all); no landing either way fails with ``tilt_uncorrected``. Without F/T
there is no contact point: the contact is passed on unverified (``residual_tilt`` None). With
``verify_contact`` off (and the estimate strategy) the phase succeeds at once.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from py_trees.common import Status

from motion.descent import cartesian_line, descent_plan, retreat_plan
from motion.errors import MotionError
from motion.hand_geometry import lowest_point
from motion.pivot import pivot_path, pivot_pose
from motion.rotation import Z, cross3, rotation_angle, rotation_to_axis_angle
from place_skill.behaviours.base import PhaseBehaviour
from place_skill.behaviours.landed_face import LAND_FORCE, LIFT_OFF, LandedFace
from place_skill.contact_point import MIN_FORCE, ContactFit, LaggedFit, reaction
from place_skill.errors import FailureCode, from_exception
from place_skill.ports import PROBE
from place_skill.robot import MotionState

MEASURE_FORCE = 4.0  # N of table force at which the contact point is measured and the pivot runs
PRESS_SPEED = 0.003  # m/s
PRESS_TRAVEL = 0.006  # m at most
LANDED_FRAMES = 2  # consecutive frames the reaction's centre must have moved
BASELINE_FRAMES = 2  # the first frames of a pivot about a located contact: where its reaction's centre
# sits before the turn moves it (a contact located ~2 cm off after a slip read a 21 mm shift at 0 deg
# and was taken for a flat face at 19.8 deg of tilt: a fall, measured)
BASELINE_NOISE = 0.002  # m: a baseline within this is read noise and ignored (measured first frames: a flat
# cylinder -0.3, 0.6 mm; a tabasco on its edge 0.1, -1.9 mm)
SLAP_LOAD = 2.0 * MEASURE_FORCE  # N of table force, risen by more than SLAP_RISE N within one frame
SLAP_RISE = 3.0  # from below SLAP_LOAD: a rigid face slapped flat (a slowly rising force is not one)
SLAP_HOLD = (MEASURE_FORCE + SLAP_LOAD) / 2  # N the table still carries the frame after, the robot stopped:
# a face keeps its load, a one-frame glitch of the wrench falls back to the regulated ~4.5 N
RELOCATE_LOAD = 11.0  # N of table force, risen over several frames while pivoting: locate the contact
# again (an edge rolling under regulation swings up to ~8 N: relocating from SLAP_LOAD on used up a
# cuboid's corrections, measured; the force limit's 15 N fails the run)
PIVOT_DEPTH = 0.08  # m below G: the contact point's height prior until the table's height is known
TABLE_PRIOR_WEIGHT = 5.0  # of the known table height in a later contact fit (the forces' rows weigh ~4 per frame)
RELOWER_TRAVEL = 0.02  # m the object is lowered again when a pivot lifted it off
GUIDE_RADIUS = 0.005  # m: closer than this to the contact point, G gives no pivot direction
WIGGLE = 0.003  # m G slides each way along the pad plane before the contact is located
WIGGLE_SPEED = 0.01  # m/s
PIVOT_CHUNK = np.radians(2.0)  # rad turned between two force corrections
PIVOT_COMPLIANCE = 1e-4  # m the pivot point rises per N of table force above MEASURE_FORCE
MAX_RISE = 0.0015  # m of correction per chunk at most
PROBE_SLIP = np.radians(8.0)  # rad a held object may lag the hand over a probe's long way back (_max_pivot;
# a shampoo turned 44 deg while the hand turned 50, measured)
FINGER_TOUCH = 0.012  # m: a wrist-only contact located less far below the hand's lowest point may be the fingertips
HAND_CLEARANCE = 0.004  # m the hand's lowest point keeps above the located contact while pivoting:
# past it the palm or a finger would touch, which the wrist reads as the face landing (measured:
# a palm corner met the table at 16.6 and 22.5 deg of a turn the wrong way, both read as landings)


class VerifyAndCorrect(LandedFace, PhaseBehaviour):
    phase = "verify"

    def __init__(self, name: str = "VerifyAndCorrect", **kw):
        super().__init__(name, **kw)

    def _start(self) -> None:
        self._stage, self._pressing, self._landed, self._lifted, self._wiggled = "measure", False, 0, 0, False
        self._last_load: float | None = None  # the table force of the previous pivot frame (N)
        self._slap: tuple[float, float] | None = None  # (turn in rad, table force in N) at a slap, until confirmed
        self._table_z: float | None = None  # m (W z) of the table, from the first located contact
        self._resume: tuple[int, float] | None = None  # (sense, rad left) of a pivot that lifted off or overloaded
        self._eased = False  # the press was eased once since the last chunk
        self._slide_back: np.ndarray | None = None  # the contact slide's way back, until it starts
        self._reactions = _reaction_log()  # the reaction frames of the press (and its slides)
        self._first_cut: str | None = None  # why G's side was given up short of its budget (hand, arm)
        self._back = 0.0  # rad the way back may turn past the start (_max_pivot), set when it starts
        self._why_unverified = ""  # the reason a contact is passed on unverified after turning back
        self._start_landed_face()
        self._tactile_guard, self._wrench_guard = self.guards()
        self._frame: tuple[np.ndarray | None, np.ndarray | None] = (None, None)  # the tick's (q, wrench)
        self._tick_poses: list[np.ndarray | None] = [None, None]  # T_WG, T_W,wrist at the tick's q (_pose)
        self.contact = self.get("contact")
        self._skip = not bool(self.param("verify_contact")) and self.result().strategy != PROBE
        if not self._skip and self.contact is None:
            self._error = (FailureCode.INVALID_INPUT, "no table contact on the blackboard to verify")

    # -- helpers ------------------------------------------------------------------------------
    def _wrench(self, now: float):
        """(q, wrench) validated; a Status on failure."""
        q = self.robot.joint_positions()
        if q is None:
            return self.fail(FailureCode.SENSOR_DROPOUT, "joint states lost while verifying the contact")
        if (refusal := self._tactile_guard.check(self.robot.tactile(), now)) is not None:
            return self.refuse(refusal)
        wrench = self.robot.wrench()
        if (refusal := self._wrench_guard.check(wrench, now)) is not None:
            return self.refuse(refusal)
        return q, np.asarray(wrench, dtype=float)

    def _tcp(self, q: np.ndarray) -> np.ndarray:
        """T_WG at q (read-only). The tick's configuration's pose is computed once: a pivoting
        tick reads it five times (the load, the turn, the reaction, the shift, the refit)."""
        return self._pose(q, 0, self.robot.kinematics.tcp_pose)

    def _wrist(self, q: np.ndarray) -> np.ndarray:
        """T_W,wrist at q (read-only), the tick's computed once (see :meth:`_tcp`)."""
        return self._pose(q, 1, self.robot.kinematics.wrist_pose)

    def _pose(self, q: np.ndarray, slot: int, pose: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """``pose(q)``; for the tick's joint positions (``_frame``) kept in ``_tick_poses[slot]``."""
        if q is not self._frame[0]:
            return pose(q)
        if self._tick_poses[slot] is None:
            self._tick_poses[slot] = _read_only(pose(q))
        return self._tick_poses[slot]

    def _o_G(self, q: np.ndarray) -> np.ndarray:
        """The wrist origin in G (constant: the hand is rigid)."""
        T = self._tcp(q)
        return T[:3, :3].T @ (self._wrist(q)[:3, 3] - T[:3, 3])

    def _reaction(self, q: np.ndarray, wrench: np.ndarray):
        """The table's reaction in G (force, torque about the wrist origin, that origin in G)."""
        return reaction(wrench, self.contact.free_wrench, self._o_G(q))

    def _dload(self, q: np.ndarray, wrench: np.ndarray) -> float:
        """N the wrist's load changed since free air: minus the table force."""
        return self.load(wrench, q, self._tcp(q)[:3, :3]) - (self.contact.weight or 0.0)

    def _press_speed(self) -> float:
        """m/s of every slow vertical move at the contact (press, re-lower, easing)."""
        return min(PRESS_SPEED, float(self.param("descent_speed")))

    def _locate(self, frames: LaggedFit, q: np.ndarray) -> np.ndarray | None:
        """The contact point in W from reaction frames in G. Its height prior: PIVOT_DEPTH below G
        (weakly) at the first contact, then the table's height found there (strongly: the table
        does not move, and a press without the slide leaves the height to the prior; a re-lowered
        cuboid's was 32 mm off with the weak guess, measured, and read as a face already flat)."""
        return self._solve(frames.full(), q, 0.5 if self._table_z is None else TABLE_PRIOR_WEIGHT)

    def _solve(self, fit: ContactFit, q: np.ndarray, weight: float) -> np.ndarray | None:
        T = self._tcp(q)
        below = -PIVOT_DEPTH if self._table_z is None else self._table_z - T[2, 3]
        P_G = fit.solve(below, T[:3, :3].T @ np.array([0.0, 0.0, 1.0]), weight)
        return None if P_G is None else T[:3, :3] @ P_G + T[:3, 3]

    def _done(self, residual: float | None, why: str = "contact not verified (no wrist F/T)") -> Status:
        r = self.result()
        r.residual_tilt = residual
        self.feedback_message = "contact flat" if residual == 0.0 else why
        return Status.SUCCESS

    def _plan(self, plan: Callable, *args, then: Callable, failed: Callable | None = None) -> Status:
        """Plan a move (``PhaseBehaviour.submit_plan``: a pivot chunk or a slide is tens of ms on
        an arm), the arm standing still meanwhile, the streams checked. When it arrives,
        ``then(plan's result, q, wrench)`` of that tick goes on (it starts the move), or
        ``failed(exception, q, wrench)`` for a planning error (re-raised without one: the phase
        fails with its code). With the simulator's inline executor that is at once, in this tick."""
        self.submit_plan(plan, *args, then=then, failed=failed)
        return self._arrived(*self._frame)

    def _arrived(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        """RUNNING while the move of :meth:`_plan` is planned; else what its continuation says."""
        if not self._pending[0].done():
            self.feedback_message = "planning the next move"
            return Status.RUNNING
        return self.deliver_plan(q, wrench)

    def _moves(self, message: str, stage: str | None = None) -> Callable:
        """A continuation of :meth:`_plan` that executes the planned trajectory, enters ``stage``
        (if given) and reports ``message``."""
        def start(trajectory, q, wrench) -> Status:
            self.execute(trajectory)
            if stage is not None:
                self._stage = stage
            self.feedback_message = message
            return Status.RUNNING
        return start

    # -- stages -------------------------------------------------------------------------------
    def _step(self) -> Status:
        if self._skip:
            self.feedback_message = "verification off"
            return Status.SUCCESS
        if not self.robot.has_wrench or self.contact.free_wrench is None:
            return self._done(None)
        got = self._wrench(self.robot.now())
        if isinstance(got, Status):
            return got
        q, wrench = got
        self._frame, self._tick_poses = (q, wrench), [None, None]  # for a plan's continuation (_plan) and _pose
        if self._pending is not None:
            return self._arrived(q, wrench)
        if self._stage == "measure":
            return self._measure(q, wrench)
        if self._stage == "wiggle":
            return self._wiggling(q, wrench)
        if self._stage == "unload":
            return self._unloading(q, wrench)
        if self._stage == "return":
            return self._returning(q, wrench)
        if self._stage in ("weigh_lift", "weighing", "weigh_turn", "weigh_unturn", "weigh_lower"):
            return self._weighing(q, wrench)
        if self._stage == "turn_lift":
            return self._lifting_to_turn(q, wrench)
        return self._pivoting(q, wrench)

    def _wiggling(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        self._reactions.add(self._reaction(q, wrench))
        state, why = self.robot.motion_state()
        if -self._dload(q, wrench) > RELOCATE_LOAD:
            # sliding a face that lies flat can press it down (a cylinder: 6 -> 25 N, measured):
            # end the slide, locate from the frames so far; the pivot eases a press past this
            self.robot.stop()
            state, self._slide_back = MotionState.DONE, None
        if state is MotionState.RUNNING:
            self.feedback_message = "sliding the contact to locate it"
            return Status.RUNNING
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"contact slide {state.value}: {why}")
        if self._slide_back is not None:
            back, self._slide_back = self._slide_back, None
            return self._plan(_slide, q, (back,), (2 * WIGGLE, WIGGLE), then=self._slid_back)
        return self._slid_back(None, q, wrench)

    def _slid_back(self, slide, q: np.ndarray, wrench: np.ndarray) -> Status:
        """Slide back (``slide``: (direction, trajectory)), or measure when there is none (left)."""
        if slide is not None:
            self.execute(slide[1])
            return Status.RUNNING
        self._moving = False
        self._stage = "measure"
        return self._measure(q, wrench)

    def _measure(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        """Press gently to MEASURE_FORCE while collecting the reaction, locate P, start a pivot."""
        self._reactions.add(self._reaction(q, wrench))
        dload = self._dload(q, wrench)
        state, _ = self.robot.motion_state()
        if self._pressing and state is MotionState.DONE and dload > -MEASURE_FORCE / 4:
            return self.fail(FailureCode.NO_TABLE_CONTACT, "lost the table while measuring the contact")
        if dload > -MEASURE_FORCE and (not self._pressing or state is MotionState.RUNNING):
            if not self._pressing:
                self._pressing = True
                return self._plan(descent_plan, q, PRESS_TRAVEL, self._press_speed(),
                                  then=self._moves("pressing to measure the contact"))
            self.feedback_message = "pressing to measure the contact"
            return Status.RUNNING
        self.robot.stop()
        self._moving, self._pressing = False, False
        if -dload > SLAP_LOAD and not self._eased:  # pressed harder than a pivot may start with: its
            # slap rule needs a start below SLAP_LOAD (the end of a slide over a flat face: 6 -> 25 N in
            # one frame; a flat pringles can slid to 8.2 N slapped to 24 N at the first chunk, past
            # force_limit: excessive_force, measured)
            return self._ease(q)
        if not self._wiggled:  # turn the friction round: a short slide each way pins the contact's height
            self._wiggled = True
            T = self._tcp(q)
            x_h = np.cross(T[:3, 1], [0.0, 0.0, 1.0])
            x_h = x_h / max(np.linalg.norm(x_h), 1e-9)
            return self._plan(_slide, q, (x_h, -x_h), (WIGGLE,), then=self._slid_out)
        return self._pressed(q, dload)

    def _slid_out(self, slide, q: np.ndarray, wrench: np.ndarray) -> Status:
        """Start the slide out (``slide``: (direction, trajectory)); without one (neither way can
        the arm slide here) the contact's height rests on the prior alone."""
        if slide is None:
            return self._pressed(q, self._dload(q, wrench))
        self._stage, self._slide_back = "wiggle", -slide[0]
        self.execute(slide[1])
        return Status.RUNNING

    def _fingers_at_table(self, q: np.ndarray) -> str | None:
        """A contact of the wrist's press alone (``Contact.pads_agree`` False) whose located height
        lies within FINGER_TOUCH of the hand's lowest point: the fingertips, not the object, may be
        what stands on the table (the pads' silence says the object did not move in the hand).
        Measured: a fault campaign's glue bottle (episode 197) pressed with its fingertips 0.4 mm
        into the table, the object 4.9 mm above it, was pivoted, weighed and released lying; the
        wrist-only contacts that placed had the table 24-84 mm below the fingertips, located within
        5.3 mm. None without the hand's geometry (the release's loose-grip test still runs)."""
        pts = self.robot.kinematics.hand_points
        if self.contact.pads_agree or not len(pts):
            return None
        above = lowest_point(self._tcp(q), pts) - self._table_z
        if above >= FINGER_TOUCH:
            return None
        return (f"the wrist's press alone, with the hand's lowest point {round(1000 * above, 1) + 0.0} mm above the "
                f"located contact (< {1000 * FINGER_TOUCH:.0f}): the fingertips, not the object, may stand on the table; held")

    def _pressed(self, q: np.ndarray, dload: float) -> Status:
        """The press (and its slides) done: locate P and start (or resume) the pivot."""
        P = self._locate(self._reactions, q)
        # the pivot's refit of P goes on from the press's own frames (_shift); a new press starts afresh
        self._track, self._reactions = self._reactions, _reaction_log()
        if P is None:
            return self.fail(FailureCode.SENSOR_INVALID, "the table force at contact is too weak to locate the contact")
        if self._table_z is None:
            self._table_z = float(P[2])
            if (why := self._fingers_at_table(q)) is not None:
                return self.fail(FailureCode.NOT_SUPPORTED, why)
        r = self.result()
        if r.corrections >= self.config.max_corrections:
            return self.fail(FailureCode.TILT_UNCORRECTED, f"the face did not land flat in {r.corrections} correction(s)")
        if self._resume is not None:  # after a lift-off or an overload: the same pivot goes on about the new P
            sense, budget = self._resume
            self._resume, self._P0, self._last_load = None, P, -dload
            self._new_baseline()
            r.corrections += 1
            rise = self._regulation(dload)
            if budget <= 1e-6:
                return self._sense_spent(q, sense, rise)
            return self._pivot(q, sense, budget, rise)
        T = self._tcp(q)
        # pivot about the horizontal grasp axis through P (an estimate's error is a turn about y_G:
        # the networks and line fits estimate the axis in the pad plane), G's side first
        n = T[:3, 1] - T[2, 1] * Z
        if np.linalg.norm(n) < 0.3:
            return self.fail(FailureCode.TILT_UNCORRECTED, "the grasp axis is not horizontal: no in-plane pivot to correct the tilt")
        n /= np.linalg.norm(n)
        v = np.cross(n, Z)  # turning about +n lowers the +v side
        if (T[:3, 3] - P) @ v < -GUIDE_RADIUS:
            n, v = -n, -v
        self._R0, self._P0, self._n = T[:3, :3], P, n
        pts = self.robot.kinematics.hand_points
        self._hand_floor = min(P[2] + HAND_CLEARANCE, lowest_point(T, pts)) if len(pts) else -np.inf
        self._new_baseline()
        r.corrections += 1
        self._last_load = -dload  # a face flat already slaps back on the first chunk (6 -> 25 N, measured)
        return self._pivot(q, +1, self.config.max_pivot)

    def _pivot(self, q: np.ndarray, sense: int, budget: float, rise: float = 0.0) -> Status:
        """Start one chunk of the pivot (PIVOT_CHUNK rad, raised by ``rise`` m); ``budget`` rad are
        left in this sense after it."""
        self._eased = False
        chunk = min(PIVOT_CHUNK, budget)
        if not self._hand_clears(q, sense, chunk, rise):
            if sense > 0:
                self._first_cut = "the hand"
            return self._sense_spent(q, sense, rise, "the hand would come within "
                                     f"{HAND_CLEARANCE * 1000:.0f} mm of the table")

        def plan(kinematics, q, P, axis):
            return pivot_path(kinematics, q, P, axis, chunk, self.config.pivot_speed,
                              step=chunk / 2, min_angle=chunk / 2, rise=rise)

        def failed(exc: Exception, q: np.ndarray, wrench: np.ndarray) -> Status:
            if isinstance(exc, MotionError):  # the arm cannot turn on this way (joint limits): try the other
                if sense > 0:
                    self._first_cut = "the arm"
                    return self._sense_spent(q, sense, rise, f"the arm could not turn on: {exc}")
                if self._first_cut is not None:
                    return self._return_to_contact(q, f"the arm could not turn on: {exc}")
                return self.fail(from_exception(exc), f"corrective pivot not possible: {exc}")
            if isinstance(exc, ValueError):
                return self.fail(FailureCode.INTERNAL_ERROR, f"corrective pivot not possible: {exc}")
            raise exc

        def started(trajectory, q: np.ndarray, wrench: np.ndarray) -> Status:
            self._P0 = self._P0 + np.array([0.0, 0.0, rise])  # the turn goes on about the raised point
            self._sense, self._budget = sense, budget - chunk
            return self._moves("pivoting about the contact", "pivoting")(trajectory, q, wrench)

        return self._plan(plan, q, self._P0, sense * self._n, then=started, failed=failed)

    def _next_chunk(self, q: np.ndarray, dload: float) -> Status:
        """After a chunk: regulate the table force towards MEASURE_FORCE by raising or lowering the
        pivot point (an error in P's place turns into a vertical push as the object turns: 6 mm
        across 0.3 rad press 1.8 mm into the table, ~18 N, measured), then turn on."""
        rise = self._regulation(dload)
        if self._budget > 1e-6:
            return self._pivot(q, self._sense, self._budget, rise)
        return self._sense_spent(q, self._sense, rise)

    @staticmethod
    def _regulation(dload: float) -> float:
        """m the next chunk raises the pivot point to bring the table force to MEASURE_FORCE."""
        return float(np.clip((-dload - MEASURE_FORCE) * PIVOT_COMPLIANCE, -MAX_RISE, MAX_RISE))

    def _max_pivot(self, turned: float) -> float:
        """rad the pivot may turn the other way (past the start), after G's side turned ``turned``
        rad and found no face (G's side always turns at most ``max_pivot``): ``max_pivot`` after an
        estimate (its error is small); for a probe, whose hand-over tilt can be anything, what a
        box's faces leave: about the pivot's axis they lie 90 deg apart, so if G's side had none
        within ``turned`` the other way has one within 90 deg minus that, plus PROBE_SLIP for the
        object's lag in the grasp. (A Cheez-It touched at 43 deg found no face within 34 deg
        either way; letting G's side turn 50 deg too lost two cuboids whose base lay the other way,
        after a relocation on the long wrong way, measured.)"""
        if self.result().strategy == PROBE:
            return max(self.config.max_pivot, np.pi / 2 - turned + PROBE_SLIP)
        return self.config.max_pivot

    def _sense_spent(self, q: np.ndarray, sense: int, rise: float, why: str | None = None) -> Status:
        """No face landed turning this way (``why``; default: its budget is spent): after G's side,
        turn back past the start and as far the other way; after both, fail."""
        if sense > 0:
            turned = self._turned(q)
            self._back = self._max_pivot(turned)
            return self._pivot(q, -1, turned + self._back, rise)
        why = why or f"pivoted {np.degrees(self._back):.0f} deg"
        if self._first_cut is not None:
            return self._return_to_contact(q, why)
        return self.fail(FailureCode.TILT_UNCORRECTED, f"no face landed turning either way ({why})")

    def _return_to_contact(self, q: np.ndarray, why: str) -> Status:
        """G's side was cut short by the hand or the arm and the other way found no face: the face
        lies G's side, beyond what this grasp can turn to. Turn back about P to the orientation at
        the contact and pass the contact on unverified (``residual_tilt`` None), where the open
        loop would have released it (glue bottles, lipsticks, tabascos flat within 3 deg at the
        contact failed ``tilt_uncorrected`` with G's side cut at once by the hand, measured).
        A probe has no such fallback: its contact's orientation is the hand-over's, whatever the
        tilt (a shampoo touched at 49 deg and released unverified tipped over, measured), so a
        probe fails ``tilt_uncorrected`` where it is, the object held."""
        if self.result().strategy == PROBE:
            return self.fail(FailureCode.TILT_UNCORRECTED, f"no face landed ({why}; G's side cut short by "
                                                           f"{self._first_cut}); a probe has no trusted "
                                                           "orientation to fall back on: held")
        self._why_unverified = (f"no face landed ({why}; G's side cut short by {self._first_cut}): "
                                "passed on unverified at the contact's orientation")
        R = self._tcp(q)[:3, :3] @ self._R0.T
        axis, angle = rotation_to_axis_angle(R)
        if angle < 1e-3:
            return self._done(None, self._why_unverified)

        def plan(kinematics, q, P, axis):
            return pivot_path(kinematics, q, P, axis, angle, self.config.pivot_speed,
                              step=PIVOT_CHUNK / 2, min_angle=angle)

        def failed(exc: Exception, q: np.ndarray, wrench: np.ndarray) -> Status:
            if not isinstance(exc, MotionError):
                raise exc
            return self.fail(from_exception(exc), f"cannot turn back to the contact's orientation: {exc}")

        return self._plan(plan, q, self._P0, -axis, failed=failed,
                          then=self._moves("no face within reach: turning back to the contact's orientation", "return"))

    def _returning(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        dload = self._dload(q, wrench)
        if -dload > RELOCATE_LOAD:
            self.robot.stop()
            self._moving = False
            return self.fail(FailureCode.TILT_UNCORRECTED, f"turning back to the contact's orientation pressed "
                                                           f"{-dload:.1f} N: held")
        state, why = self.robot.motion_state()
        if state is MotionState.RUNNING:
            return Status.RUNNING
        self.robot.stop()
        self._moving = False
        if state is not MotionState.DONE:
            return self.fail(FailureCode.MOTION_FAILED, f"turning back {state.value}: {why}")
        return self._done(None, self._why_unverified)

    def _hand_clears(self, q: np.ndarray, sense: int, chunk: float, rise: float) -> bool:
        """Does the hand stay above its floor through the next chunk (or at least not come lower
        than it is)? The floor is HAND_CLEARANCE above the contact, or the hand's height at the
        contact if that was lower (turning back towards the start is always allowed). The hand is
        rigid in G; its lowest point is checked at the chunk's end, the turn being short."""
        pts = self.robot.kinematics.hand_points
        if not len(pts):
            return True
        T = self._tcp(q)
        T_end = pivot_pose(T, self._P0, sense * self._n, chunk)
        T_end[2, 3] += rise
        low = lowest_point(T_end, pts)
        return low >= self._hand_floor - 1e-4 or low >= lowest_point(T, pts)

    def _turned(self, q: np.ndarray) -> float:
        """rad between G now and G at the contact."""
        return rotation_angle(self._R0.T @ self._tcp(q)[:3, :3])

    def _shift(self, q: np.ndarray, wrench: np.ndarray) -> float | None:
        """How far (m) the reaction's centre lies from P towards the side the pivot lowers: its
        torque about P over the vertical force, along the pivot axis. None for a weak force.

        P is refitted from every frame so far but the newest ``LANDED_FRAMES`` + 1 (while an edge
        carries the load all of them pass through it, and the friction that the pivot changes
        pins P's height, which the press alone leaves uncertain: a 1 cm height error turns a
        friction of half the normal force into a 5 mm false shift, measured)."""
        frame = self._reaction(q, wrench)
        self._track.add(frame)
        T = self._tcp(q)
        R = T[:3, :3]
        dF, dtau, o = (R @ v for v in frame)  # in W axes, o relative to G
        if abs(dF[2]) < MIN_FORCE:
            return None
        fit = self._solve(self._track.fit, q, 0.05) if self._track.count > 2 * (LANDED_FRAMES + 1) else None
        P = (self._P0 if fit is None else fit) - T[:3, 3]  # relative to G, W axes
        tau_P = dtau - cross3(P - o, dF)
        # a vertical push -f z at P + s v gives tau_P = s f (z x v) = s f n; along n (= y_G) the
        # contact may slide freely: only the component about n counts
        return self._sense * float(tau_P @ self._n) / -dF[2]

    def _moved(self, shift: float | None) -> float | None:
        """How far (m) the reaction's centre has moved towards the side going down since the pivot
        about this P began: ``shift`` less where it sat in the first BASELINE_FRAMES frames, if that
        was more than BASELINE_NOISE beyond P on the side going down (a centre behind P does not make
        a landing easier). None while the baseline is read or for a weak force."""
        if shift is None:
            return None
        if len(self._baseline) < BASELINE_FRAMES:
            self._baseline.append(self._sense * shift)
            if len(self._baseline) == BASELINE_FRAMES:
                self._baseline_mean = float(np.mean(self._baseline))
            return None
        base = self._sense * self._baseline_mean
        return shift - base if base > BASELINE_NOISE else shift

    def _new_baseline(self) -> None:
        """A pivot about a new P: its shifts' baseline starts again (the refit of P, ``_track``, is
        the press's frames and every pivoting frame since; see _shift)."""
        self._baseline: list[float] = []  # the first BASELINE_FRAMES shifts (about +n, m) about this P

    def _pivoting(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        dload = self._dload(q, wrench)
        if self._slap is not None:
            return self._confirm_slap(q, -dload)
        turned = self._turned(q)
        past_start = self._sense > 0 or turned > 1e-3 and self._passed_start(q)
        # a rigid face that lands while the force is regulated near MEASURE_FORCE hits the table in
        # one frame (measured: 4.7 N, then 18.9 N at the wrist 10 ms later, 9.4 N at the table):
        # stop at once, and take it for a landing only if the next frame still carries the load
        last, self._last_load = self._last_load, -dload
        if past_start and last is not None and last < SLAP_LOAD < -dload and -dload - last > SLAP_RISE:
            self.robot.stop()
            self._moving, self._slap = False, (float(turned), -dload)
            self.feedback_message = "a face slapped onto the table: confirming its load"
            return Status.RUNNING
        if dload < -self.config.force_limit:
            return self.fail(FailureCode.EXCESSIVE_FORCE, f"the wrist's load changed by {dload:.1f} N while pivoting")
        if -dload > RELOCATE_LOAD:  # risen over several frames: the turn is about the wrong point now
            self.robot.stop()  # (a cuboid turned 34 deg the wrong way and back pressed 15 N, measured)
            self._moving = False
            return self._relocate(q)
        moved = self._moved(self._shift(q, wrench))
        self._landed = self._landed + 1 if (moved is not None and moved > self.config.flat_shift and past_start
                                            and -dload >= LAND_FORCE) else 0
        landed = self._landed >= LANDED_FRAMES
        self._lifted = self._lifted + 1 if dload > -LIFT_OFF else 0
        lifted = self._lifted >= LANDED_FRAMES
        state, why = self.robot.motion_state()
        if not (landed or lifted) and state is MotionState.RUNNING:
            self.feedback_message = f"pivoting ({np.degrees(turned):.1f} deg)"
            return Status.RUNNING
        self.robot.stop()
        self._moving = False
        if landed:
            self.result().contact_tilts.append(float(turned))
            return self._landed_face(q)
        if lifted:  # back to the table, slowly, against the same free-air references; then turn on
            def relowering(trajectory, q: np.ndarray, wrench: np.ndarray) -> Status:
                self._pressing, self._resume = True, (self._sense, self._budget)
                return self._moves("lowering the object onto the table again", "measure")(trajectory, q, wrench)

            return self._plan(descent_plan, q, RELOWER_TRAVEL, self._press_speed(), then=relowering)
        if state is MotionState.DONE:
            return self._next_chunk(q, dload)
        return self.fail(FailureCode.MOTION_FAILED, f"pivot {state.value}: {why}")

    def _relocate(self, q: np.ndarray) -> Status:
        """Ease the press back to MEASURE_FORCE, locate the contact again (the forces' lines at the
        table's known height) and turn on the same way."""
        self._resume, self._reactions = (self._sense, self._budget), _reaction_log()
        return self._ease(q)

    def _ease(self, q: np.ndarray) -> Status:
        """Raise G slowly until the table force is back at MEASURE_FORCE, then measure."""
        self._eased = True
        return self._plan(retreat_plan, q, PRESS_TRAVEL, self._press_speed(),
                          then=self._moves("easing the press to locate the contact", "unload"))

    def _unloading(self, q: np.ndarray, wrench: np.ndarray) -> Status:
        self._reactions.add(self._reaction(q, wrench))
        dload = self._dload(q, wrench)
        state, why = self.robot.motion_state()
        if dload < -MEASURE_FORCE and state is MotionState.RUNNING:
            return Status.RUNNING
        if state not in (MotionState.RUNNING, MotionState.DONE):
            return self.fail(FailureCode.MOTION_FAILED, f"easing the press {state.value}: {why}")
        self.robot.stop()
        self._moving, self._stage, self._pressing = False, "measure", False
        return self._measure(q, wrench)

    def _confirm_slap(self, q: np.ndarray, load: float) -> Status:
        """The frame after a slap, the robot stopped: a face that landed keeps the table's load. (Not
        held to ``force_limit``: the wrist still reads the jolt, 17-18 N for a cylinder whose table
        force was 9.4 N, measured; the robot has stopped and the release unloads the table next.)"""
        turned, slap_load = self._slap
        if load < SLAP_HOLD:
            return self.fail(FailureCode.SENSOR_INVALID, f"the wrist's load jumped to {slap_load:.1f} N for one frame and fell "
                                                         f"back to {load:.1f} N while pivoting: no landing to trust")
        self.result().contact_tilts.append(turned)
        return self._landed_face(q)

    def _passed_start(self, q: np.ndarray) -> bool:
        """On the way back: has G turned past its orientation at the contact (about -n)?"""
        R = self._tcp(q)[:3, :3] @ self._R0.T
        axis, angle = rotation_to_axis_angle(R)
        return bool(angle > 1e-3 and axis @ -self._n > 0)


def _reaction_log() -> LaggedFit:
    """A press's reaction frames, the newest LANDED_FRAMES + 1 held back from the fit (see _shift)."""
    return LaggedFit(LANDED_FRAMES + 1)


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a``, made read-only (a pose shared by a tick's readers must not be changed by one)."""
    a.flags.writeable = False
    return a


def _slide(kinematics, q: np.ndarray, directions: tuple[np.ndarray, ...], lengths: tuple[float, ...]):
    """(direction, trajectory) of the first contact slide along one of ``directions`` (W, unit) by
    one of ``lengths`` (m) that the arm can make, or None (a slide is only there to turn the
    friction round: an arm pose where its IK does not converge fails nothing; without a slide,
    cuboid trial 7 failed ik_failed, measured)."""
    for direction in directions:
        for length in lengths:
            try:
                return direction, cartesian_line(kinematics, q, direction, length, WIGGLE_SPEED)
            except MotionError:
                continue
    return None
