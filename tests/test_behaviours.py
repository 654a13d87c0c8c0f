"""Behaviour tests with a fake robot, ticked by hand: ports, failures, safety rules."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest
from fakes import FakeRobot, line_image, tick_into_descent, tick_until_done
from py_trees.common import Status

from motion.errors import IKNotConvergedError
from place_skill.executor import InlineExecutor
from place_skill.ports import PORTS, PlaceResult, read, read_result
from place_skill.robot import MotionState
from trees import create_place_by_touch

NS = "/place_by_touch"
BB = py_trees.blackboard.Blackboard
CONTACT = 0.84  # TCP height (m) at which the fake object meets the table (Q_PLACE is ~0.95)


def build(robot, **cfg):
    cfg.setdefault("estimator", "pca")
    root = create_place_by_touch(namespace=NS, **cfg)
    py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())
    return root


def error():
    return read(NS, "error")


def result() -> PlaceResult:
    return read_result(NS)


class _Regripped(FakeRobot):
    """Sets ``est.regripped`` when the fingers close again (the release's re-touch), so a test
    estimator can answer differently for the re-gripped object."""

    def __init__(self, est, **kw):
        super().__init__(**kw)
        self.est = est

    def close_gripper(self):
        super().close_gripper()
        self.est.regripped = True


def test_full_success_path_checks_what_it_reports():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT)
    root = build(robot)
    assert tick_until_done(root, robot) is Status.SUCCESS
    r = result()
    assert r.success and r.failure_code is None and r.touched_table and r.strategy == "estimate"
    assert set(r.phase_times) == {"estimate", "align", "lower", "verify", "release"}
    # verify_contact is on by default: the face was flat at the contact (measured tilt ~0)
    assert r.residual_tilt == 0.0 and len(r.contact_tilts) == 1 and abs(r.contact_tilts[0]) < 0.02
    assert robot.opened_at is not None and robot.closed == 1  # released, re-touched, released again
    assert r.retouch_offset == pytest.approx(0.0)
    # after the alignment the estimated placing normal pointed up (in the pose before the pivot)
    est = read(NS, "estimate")
    R_WG = robot.kinematics.tcp_pose(np.array(read(NS, "contact").q))[:3, :3]
    assert (R_WG @ est.z_p_G)[2] > np.cos(0.05)
    c = read(NS, "contact")
    assert c.tcp_height == pytest.approx(r.contact_height) and c.force_change < -0.5 and c.weight == pytest.approx(1.0, abs=0.1)


def test_each_phase_registers_only_its_declared_ports():
    root = create_place_by_touch(namespace=NS)
    for b in root.iterate():
        if hasattr(b, "phase") and b.phase in PORTS:
            reads, writes = PORTS[b.phase]
            keys = {k.split("/")[-1] for k in b.blackboard.remappings}
            assert keys == set(reads) | set(writes), b.name


@pytest.mark.parametrize(
    "image, code",
    [
        (np.full((2, 16, 16), np.nan, np.float32), "sensor_invalid"),
        (np.zeros((2, 16, 16), np.float32), "no_contact"),
        (line_image(0.3) * 3, "sensor_invalid"),
        (np.zeros((2, 8, 8), np.float32), "sensor_invalid"),
    ],
)
def test_bad_images_at_estimation_never_move_the_robot(image, code):
    robot = FakeRobot()
    robot.image = image
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == code and error().phase == "estimate" and error().message
    assert result().failure_code == code and not result().success
    assert robot.executed == []


def test_low_confidence_fails_without_probing_and_probes_with_it():
    robot = FakeRobot()
    robot.image = np.full((2, 16, 16), 0.3, np.float32)  # pad-filling patch: no axis
    root = build(robot, probe_on_low_confidence=False)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "low_confidence" and robot.executed == []
    BB.clear()
    robot = FakeRobot(contact_height=CONTACT)
    robot.image = np.full((2, 16, 16), 0.3, np.float32)
    root = build(robot, probe_on_low_confidence=True)
    tick_until_done(root, robot)
    assert result().strategy == "probe" and result().phase_times.get("align") is not None


def test_every_parameter_is_validated_before_any_motion():
    for key, bad in (("descent_speed", 2.0), ("max_travel", -1.0), ("contact_threshold", 0.0), ("retreat_distance", 5.0),
                     ("verify_contact", "yes"), ("probe_on_low_confidence", 3)):
        BB.clear()
        robot = FakeRobot(contact_height=CONTACT)
        root = build(robot)
        BB.set(f"{NS}/{key}", bad)
        assert tick_until_done(root, robot) is Status.FAILURE, key
        assert error().code.value == "bad_parameter" and key in error().message and error().phase == "estimate"
        assert robot.executed == [], key


def test_descent_speed_beyond_the_robots_lift_limit_is_refused():
    robot = FakeRobot(contact_height=CONTACT)
    root = build(robot)
    BB.set(f"{NS}/descent_speed", 0.2)  # allowed in general (Cartesian), not for TIAGo's torso (0.07 m/s)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "bad_parameter" and "this robot's limit" in error().message and robot.executed == []


def test_sensor_wait_gives_a_late_stream_time_then_fails_with_dropout():
    robot = FakeRobot(contact_height=CONTACT)
    robot.tactile_on = False
    root = build(robot, sensor_wait=0.3)
    for _ in range(10):  # 0.1 s: still waiting, not failed
        root.tick_once()
        robot.advance(0.01)
    assert root.status is Status.RUNNING and "waiting" in root.tip().feedback_message
    robot.tactile_on = True
    assert tick_until_done(root, robot) is Status.SUCCESS
    BB.clear()
    robot = FakeRobot()
    robot.tactile_on = False
    root = build(robot, sensor_wait=0.3)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "sensor_dropout" and robot.executed == []


def test_infeasible_alignment_fails_before_motion():
    robot = FakeRobot()
    R_WG = robot.kinematics.tcp_pose(robot.q)[:3, :3]
    robot.mocap_value = R_WG  # placing normal = +z_G: the object would end above the wrist
    root = build(robot, estimator="mocap")
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "infeasible_alignment" and robot.executed == []


def test_ik_failure_is_reported_with_its_code(monkeypatch):
    import place_skill.behaviours.align as align

    def boom(*a, **k):
        raise IKNotConvergedError("no seed converged", 0.4)

    monkeypatch.setattr(align, "plan_alignment", boom)
    robot = FakeRobot()
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "ik_failed" and "0.4" in error().message and robot.executed == []


def test_the_fault_campaigns_planner_fault_fails_the_motion_plans_not_the_window_estimates():
    """The campaign's ``ik_failure`` fault fails every plan submitted with the robot's kinematics
    (the tree then fails ``ik_failed`` at its first plan, held); the slip watch's window
    estimates, which share the phase's executor, still run."""
    from sim_harness.faults import _FailingExecutor

    robot = FakeRobot(theta=0.5)
    plan = _FailingExecutor().submit(lambda kinematics, q: q, robot.kinematics.with_own_data(), robot.q)
    assert isinstance(plan.exception(), IKNotConvergedError)
    assert _FailingExecutor().submit(lambda frames: len(frames), [1, 2, 3]).result() == 3
    root = build(robot)
    for node in root.iterate():
        if hasattr(node, "phase") and hasattr(node, "executor"):
            node.executor = _FailingExecutor()
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "ik_failed" and error().phase == "align" and robot.executed == []


def test_a_preempted_alignment_withdraws_its_plan_and_frees_the_planning_thread(monkeypatch):
    """On a robot the plan runs on one planning thread shared by every run; a plan still running
    when its phase is preempted must not hold up the next run's plans (it used to finish: up to
    ~1 s of 20-seed IK nobody waited for)."""
    import threading
    import time
    from concurrent.futures import ThreadPoolExecutor

    import place_skill.behaviours.align as align
    from motion.errors import PlanningCancelled

    started, outcome = threading.Event(), []

    def long_plan(kinematics, *args):  # a plan that runs until withdrawn (at most 10 s)
        started.set()
        t0 = time.monotonic()
        try:
            while time.monotonic() - t0 < 10.0:
                kinematics.check_cancelled()
                time.sleep(0.001)
        except PlanningCancelled:
            outcome.append(time.monotonic())
            raise
        outcome.append(None)

    monkeypatch.setattr(align, "plan_alignment", long_plan)
    robot = FakeRobot(theta=0.5)
    root = create_place_by_touch(namespace=NS, estimator="pca")
    with ThreadPoolExecutor(max_workers=1) as planner:
        py_trees.trees.setup(root, robot=robot, executor=planner)
        for _ in range(200):
            root.tick_once()
            robot.advance(0.01)
            if started.is_set():
                break
        assert started.wait(5.0) and root.status is Status.RUNNING and robot.executed == []
        t_stop = time.monotonic()
        root.stop(Status.INVALID)
        assert planner.submit(lambda: "next run's plan").result(timeout=2.0) == "next run's plan"
        assert outcome and outcome[0] is not None and outcome[0] - t_stop < 0.5
    assert robot.executed == []


def test_no_table_contact_within_max_travel_stops_and_never_releases():
    robot = FakeRobot(contact_height=None)
    root = build(robot, max_travel=0.05)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "no_table_contact" and error().phase == "lower"
    assert robot.stops >= 1 and robot.opened_at is None


def test_timeout_fails_and_stops_the_motion():
    robot = FakeRobot(contact_height=None)
    root = build(robot, lower_timeout=0.5, descent_speed=0.01)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "timeout" and result().failure_code == "timeout"
    assert robot.stops >= 1 and robot.traj is None


def test_preemption_mid_descent_stops_the_motion():
    robot = FakeRobot(contact_height=None)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.5)
    assert robot.state.value == "running"
    stops = robot.stops
    root.stop(Status.INVALID)
    assert robot.stops == stops + 1 and robot.state.value == "stopped"


@pytest.mark.parametrize("turn, slipped", [(0.4, True), (0.05, False)])
def test_a_slip_while_lowering_stops_the_descent_before_the_table(turn, slipped):
    """The object turns in the hand mid-descent: re-estimated in free air, the placing normal has
    moved beyond slip_threshold: stop, object_slipped, the gripper stays closed. A small turn
    within the threshold is placed."""
    robot = FakeRobot(theta=0.5, contact_height=CONTACT)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.6)
    robot.theta += turn
    status = tick_until_done(root, robot)
    if slipped:
        assert status is Status.FAILURE and error().code == "object_slipped" and "while lowering" in error().message
        assert robot.opened_at is None and robot.state.value == "stopped" and not result().touched_table
    else:
        assert status is Status.SUCCESS, error()


@pytest.mark.parametrize("fault, code", [("dropout", "sensor_dropout"), ("nan", "sensor_invalid"), ("frozen", "sensor_invalid"),
                                         ("range", "sensor_invalid"), ("wrench_nan", "sensor_invalid"), ("wrench_lost", "sensor_dropout")])
def test_an_invalid_stream_during_the_descent_stops_the_robot(fault, code):
    robot = FakeRobot(contact_height=None)
    root = build(robot, frozen_time=0.2)
    assert tick_into_descent(root, robot, 0.4)
    if fault == "dropout":
        robot.tactile_on = False
    elif fault == "nan":
        robot.image = np.where(line_image(robot.theta) > 0.3, np.nan, line_image(robot.theta)).astype(np.float32)
    elif fault == "frozen":
        robot.image = robot.tactile()
    elif fault == "range":
        robot.image = line_image(robot.theta) * 2.5
    elif fault == "wrench_nan":
        robot.wrench_value = [0, 0, np.nan, 0, 0, 0]
    else:
        robot.wrench_on = False
    stops = robot.stops
    assert tick_until_done(root, robot, max_ticks=100) is Status.FAILURE
    assert error().code.value == code and error().phase == "lower", error()
    assert robot.stops > stops and robot.traj is None and robot.opened_at is None


class _Deferred(InlineExecutor):
    """A planning thread that finishes only when the test says so (``finish()``)."""

    def __init__(self):
        self.pending = []

    def submit(self, fn, /, *args, **kwargs):
        from concurrent.futures import Future

        f = Future()
        self.pending.append((f, fn, args, kwargs))
        return f

    def finish(self):
        for f, fn, args, kwargs in self.pending:
            try:
                f.set_result(fn(*args, **kwargs))
            except Exception as exc:
                f.set_exception(exc)
        self.pending = []


def _deferred_phase(phase: str, monkeypatch, module: str, planner: str, message: str):
    """A placing tree whose ``phase`` plans on a _Deferred executor; ``planner`` of ``module``
    raises an IK error when ``message`` is given. (tree, robot, the phase, its executor)"""
    robot = FakeRobot(contact_height=CONTACT)
    root = build(robot)
    node = next(n for n in root.iterate() if n.name == phase)
    node.executor = deferred = _Deferred()
    if message:  # module and planner only matter then
        import importlib

        def fails(*a, **k):
            raise IKNotConvergedError(message, 0.02)
        monkeypatch.setattr(importlib.import_module(module), planner, fails)
    return root, robot, node, deferred


def _a_tick_late(node):
    """Make ``node``'s plans arrive one tick after they were asked for (on a _Deferred executor,
    given one unless it has one). Returns (waits, on_tick): ``on_tick`` finishes the plans of the
    tick before and appends to ``waits``, per tick that ``node`` spent waiting for a plan, whether
    the robot held still."""
    if not isinstance(node.executor, _Deferred):
        node.executor = _Deferred()
    deferred, held, waits = node.executor, [], []

    def on_tick(_):
        if held:
            deferred.finish()
        held[:] = list(deferred.pending)
        if held and node.feedback_message == "planning the next move":
            waits.append(node.robot.traj is None or node.robot.state is not MotionState.RUNNING)
    return waits, on_tick


def _verify_plans_a_tick_late(root):
    """:func:`_a_tick_late` for the tree's VerifyAndCorrect."""
    return _a_tick_late(next(n for n in root.iterate() if n.name == "VerifyAndCorrect"))


@pytest.mark.parametrize("plan_fails", [False, True])
def test_the_descent_is_planned_off_the_tick_and_starts_when_planned(plan_fails, monkeypatch):
    """On a robot the descent's plan (a Cartesian line on an arm: 50-230 ms) runs on the planning
    thread: meanwhile the phase keeps ticking and checking the streams with the arm still; the move
    starts at the first tick after the plan arrives; a planning error then fails with its code."""
    fails = "no IK for the descent line" if plan_fails else ""
    root, robot, lower, deferred = _deferred_phase("LowerUntilContact", monkeypatch, "place_skill.behaviours.descent",
                                                   "descent_plan", fails)
    for _ in range(400):
        root.tick_once()
        robot.advance(0.01)
        if deferred.pending:
            break
    assert deferred.pending and len(robot.executed) == 1  # the alignment ran; the descent waits for its plan
    for _ in range(5):
        root.tick_once()
        robot.advance(0.01)
    assert root.status is Status.RUNNING and len(robot.executed) == 1 and lower.status is Status.RUNNING
    robot.tactile_on = False  # the streams are checked while waiting
    root.tick_once()
    assert root.status is Status.FAILURE and error().code == "sensor_dropout" and error().phase == "lower"
    robot.tactile_on = True
    BB.clear()
    root, robot, lower, deferred = _deferred_phase("LowerUntilContact", monkeypatch, "place_skill.behaviours.descent",
                                                   "descent_plan", fails)
    while not deferred.pending:
        root.tick_once()
        robot.advance(0.01)
    root.tick_once()
    deferred.finish()
    if plan_fails:
        assert tick_until_done(root, robot, max_ticks=5) is Status.FAILURE
        assert error().code == "ik_failed" and error().phase == "lower" and len(robot.executed) == 1
    else:
        root.tick_once()
        assert len(robot.executed) == 2  # planned: the descent starts on this tick
        # every later plan (the confirming press) arrives a tick after it was asked for
        assert tick_until_done(root, robot, on_tick=lambda _: deferred.finish()) is Status.SUCCESS, error()


def test_the_slip_watch_judges_its_window_off_the_tick(monkeypatch):
    """The slip watch's window estimate (~6 ms) runs on the planning thread: its answer comes a
    tick later and still stops a slip in the air."""
    root, robot, lower, deferred = _deferred_phase("LowerUntilContact", monkeypatch, "", "", "")
    checks = []
    robot.theta = 0.5
    for _ in range(400):
        root.tick_once()
        robot.advance(0.01)
        checks += [p for p in deferred.pending if p[1].__name__ == "window_estimate"]
        deferred.finish()
        if len(robot.executed) == 2 and robot.t - robot.t0 >= 0.6:
            break
    assert checks, "no window estimate went to the executor"
    robot.theta += 0.4
    status = tick_until_done(root, robot, on_tick=lambda _: deferred.finish())
    assert status is Status.FAILURE and error().code == "object_slipped" and "while lowering" in error().message
    assert robot.opened_at is None and robot.state.value == "stopped"


@pytest.mark.parametrize("plan_fails", [False, True])
def test_the_release_plans_its_moves_off_the_tick(plan_fails, monkeypatch):
    """The release's unloading, re-seat and retreat are planned on the planning thread too: while a
    plan is pending the phase holds (never SUCCESS before its retreat ran); a planning error fails
    with its code, the gripper as it was."""
    root, robot, release, deferred = _deferred_phase("ReleaseAndRetract", monkeypatch, "place_skill.behaviours.release",
                                                     "retreat_plan", "no upward line" if plan_fails else "")
    waits, slow_planner = _a_tick_late(release)  # each plan arrives one tick after it was asked for
    status = tick_until_done(root, robot, on_tick=slow_planner)
    assert all(waits)  # holds still meanwhile
    if plan_fails:
        assert status is Status.FAILURE and error().code == "ik_failed" and error().phase == "release"
        assert "no upward motion from here" in error().message and robot.opened_at is None
    else:
        assert status is Status.SUCCESS, error()
        assert len(waits) >= 2 and len(robot.executed) >= 4  # unloading and retreat waited for their plans


def test_a_tactile_glitch_during_the_descent_is_not_a_contact():
    """Noise and spikes on the pads move no force: no stop, no release, the descent goes on."""
    robot = FakeRobot(contact_height=CONTACT)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.4)
    clean = robot.image
    for k in range(10):  # 0.1 s of sigma 0.02 noise, then a +0.05 spike on both pads
        robot.image = np.clip(line_image(robot.theta) + 0.02 * robot.rng.standard_normal((2, 16, 16)), 0, 1).astype(np.float32)
        if k >= 8:
            robot.image = np.clip(line_image(robot.theta) + 0.05, 0, 1).astype(np.float32)
        root.tick_once()
        robot.advance(0.01)
        assert robot.opened_at is None and root.status is Status.RUNNING and read(NS, "contact") is None
    robot.image = clean
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert result().contact_height == pytest.approx(CONTACT, abs=0.01)


def test_a_force_glitch_the_pads_do_not_confirm_is_not_a_contact():
    robot = FakeRobot(contact_height=None)
    root = build(robot, max_travel=0.1)
    assert tick_into_descent(root, robot, 0.4)
    for _ in range(3):  # the wrist's load drops by 2 N for 30 ms
        robot.wrench_value = None
        w = robot.wrench()
        w[:3] += robot.kinematics.tcp_pose(robot.q)[:3, :3].T @ np.array([0.0, 0.0, -2.0])
        robot.wrench_value = w
        root.tick_once()
        robot.advance(0.01)
    robot.wrench_value = None
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "no_table_contact" and robot.opened_at is None


class _ShiftedInHand(FakeRobot):
    """After ``shift()`` the pads read another pattern (the object shifted in the hand in free
    air). ``fingers_first``: the table then pushes on the fingers, not on the object: the wrist
    unloads, the pads do not change."""

    def __init__(self, fingers_first: bool, **kw):
        super().__init__(**kw)
        self.fingers_first, self.shifted = fingers_first, False

    def shift(self):
        self.shifted = True

    def tactile(self):
        if not self.shifted:
            return super().tactile()
        img = line_image(self.theta, width=0.9, level=0.7)  # the same line: the slip watch sees no turn
        if not self.fingers_first:
            img = img * (1.0 + 0.02 * self.table_force())
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)


@pytest.mark.parametrize("fingers_first", [True, False])
def test_a_pattern_changed_in_free_air_does_not_confirm_a_later_contact(fingers_first):
    """The pads' pattern changes 0.3 s into the descent (the object shifts in the hand) and stays
    changed: that change is no evidence of the table contact that comes later. When the fingertips
    meet the table (the pads see nothing new) the contact is refused with the gripper closed; when
    the object does, it is placed."""
    robot = _ShiftedInHand(fingers_first, contact_height=CONTACT)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.3)
    robot.shift()
    status = tick_until_done(root, robot)
    if fingers_first:
        assert status is Status.FAILURE and error().code.value == "sensor_invalid" and error().phase == "lower", error()
        assert "since the stop" in error().message and robot.opened_at is None and robot.closed == 0
    else:
        assert status is Status.SUCCESS and result().contact_height == pytest.approx(CONTACT, abs=0.01)


class _ShiftedWithoutWrench(_ShiftedInHand):
    has_wrench = False

    def wrench(self):
        return None


def test_without_f_t_the_skill_refuses_before_moving_unless_told_otherwise():
    robot = _ShiftedWithoutWrench(fingers_first=False, contact_height=CONTACT)
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "bad_parameter" and "tactile_only_contact" in error().message and error().phase == "estimate"
    assert robot.executed == [] and robot.opened_at is None


@pytest.mark.parametrize("table", [False, True])
def test_without_f_t_a_pattern_changed_in_free_air_is_not_a_contact(table):
    """Without a wrist F/T sensor touch alone stops the descent: a pattern that changed in free air
    stops it, but pressing on changes nothing more, so no contact is accepted (it was accepted
    once the press ran out, and the gripper opened in the air). Over a table the press loads the
    pads further and the object is placed."""
    robot = _ShiftedWithoutWrench(fingers_first=not table, contact_height=CONTACT if table else None)
    root = build(robot, max_travel=0.1, tactile_only_contact=True)
    assert tick_into_descent(root, robot, 0.3)
    if not table:
        robot.shift()
    status = tick_until_done(root, robot)
    if table:
        assert status is Status.SUCCESS and result().contact_height == pytest.approx(CONTACT, abs=0.01), error()
        return
    assert status is Status.FAILURE and error().code.value == "sensor_invalid" and error().phase == "lower", error()
    assert read(NS, "contact") is None and robot.opened_at is None


def test_release_only_when_the_table_carries_the_object():
    """When the support gives way during the release (a table edge, a falling object), the wrist
    takes the weight back: the gripper ends closed and the run fails with a code."""
    robot = FakeRobot(contact_height=CONTACT)
    root = build(robot, verify_contact=False)
    seen = {"release": False}
    for _ in range(6000):
        root.tick_once()
        tip = root.tip()
        if tip is not None and tip.name == "ReleaseAndRetract" and not seen["release"]:
            seen["release"] = True
            robot.contact_height = None  # the support vanishes (a table edge, a falling object)
        if root.status in (Status.SUCCESS, Status.FAILURE):
            break
        robot.advance(0.01)
    assert root.status is Status.FAILURE and error().code.value in ("not_supported", "object_dropped")
    assert error().phase == "release" and robot.opened_at is None and not result().success


def test_a_late_stop_that_lifts_the_object_is_seen_before_the_gripper_opens():
    """Over ROS a stop reaches the controller a few states late. On a stiff table (37 N/mm, as in
    pybullet) the unloading then rises far enough to lift the object off again: the support is
    judged only once the arm stands still, so the lift shows, the object is re-seated and placed.
    Judged at once (a robot that does not say it ``stops_late``: the check on the frame of the
    stop, before the late stop's motion) the stop-frame reading says supported, the gripper opens
    on a lifted object and the wrist takes its weight back (object_dropped)."""

    def run(stops_late: bool):
        robot = FakeRobot(contact_height=CONTACT, table_stiffness=37000.0, stop_lag=0.04)
        robot.stops_late = stops_late
        root = build(robot, verify_contact=False)
        messages = set()
        status = tick_until_done(root, robot, on_tick=lambda r: messages.add(r.tip().feedback_message if r.tip() else ""))
        return status, messages

    status, messages = run(stops_late=True)
    assert status is Status.SUCCESS and result().success, error()
    assert "re-seating the object on the table" in messages and "waiting for the arm to stand still" in messages
    status, _ = run(stops_late=False)
    assert status is Status.FAILURE and error().code.value == "object_dropped", error()


def test_estimator_parameter_switches_the_estimator():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT)
    root = build(robot, estimator="pca")
    BB.set(f"{NS}/estimator", "hough")
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert read(NS, "estimate").estimator == "hough" and result().estimator == "hough"


def test_unknown_estimator_fails_before_any_motion():
    with pytest.raises(ValueError, match="unknown estimator 'crystal_ball'"):
        create_place_by_touch(estimator="crystal_ball")
    robot = FakeRobot()
    root = build(robot)
    BB.set(f"{NS}/estimator", "crystal_ball")
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "unknown_estimator" and "available" in error().message
    assert robot.executed == []


def test_namespace_remap_and_embedding():
    robot = FakeRobot(theta=0.2, contact_height=CONTACT)
    sub = create_place_by_touch(name="Place", namespace="/task/place", estimator="pca")
    root = py_trees.composites.Sequence("Task", memory=True, children=[sub])
    py_trees.trees.setup(root, robot=robot, executor=InlineExecutor())
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert read_result("/task/place").success and read_result(NS) is None


def test_exceptions_never_escape_into_the_tree(monkeypatch):
    import place_skill.behaviours.descent as d

    monkeypatch.setattr(d, "descent_plan", lambda *a, **k: 1 / 0)
    robot = FakeRobot()
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "internal_error" and "ZeroDivisionError" in error().message


def test_tree_builds_and_renders_without_robot_or_ros(tmp_path):
    from trees.render import render_tree

    root = create_place_by_touch()
    paths = render_tree(root, tmp_path, "pbt")
    assert any(p.endswith((".dot", ".png")) for p in paths.values())
    names = [n.name for n in root.iterate()]
    order = ["EstimatePlacingNormal", "AlignObject", "LowerUntilContact", "VerifyAndCorrect", "ReleaseAndRetract"]
    assert [names.index(n) for n in order] == sorted(names.index(n) for n in order)
    assert root.memory


def test_a_slip_during_the_descent_fails_and_stops():
    robot = FakeRobot(contact_height=None)
    root = build(robot)
    assert tick_into_descent(root, robot, 0.5)  # calibrated, descending
    robot.image = np.clip(line_image(robot.theta) * 0.3, 0, 1)  # the pads lose most of their load, no force change
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "object_slipped" and error().phase == "lower"
    assert robot.stops >= 1 and robot.opened_at is None


class _PadGain(FakeRobot):
    """``gain`` (2,) scales each pad's image: a settling grasp that shifts the load between the
    pads (the realistic pads: one pad -30 % for a box turning by 0.2 deg in the hand)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self.gain = np.ones(2)

    def tactile(self):
        img = super().tactile()
        return None if img is None else (img * self.gain[:, None, None]).astype(np.float32)


def _descend_with(robot: _PadGain, root, disturb) -> Status:
    """Tick to the end; ``disturb(robot, seconds since the descent began)`` runs every tick of it."""
    for _ in range(8000):
        root.tick_once()
        if root.status is not Status.RUNNING:
            return root.status
        if len(robot.executed) >= 2 and read(NS, "contact") is None:
            disturb(robot, robot.t - robot.executed_at[1])
        robot.advance(0.01)
    return root.status


@pytest.fixture
def executed_at(monkeypatch):
    """FakeRobot records when each trajectory started (``executed_at``)."""
    real = FakeRobot.execute

    def execute(self, traj):
        self.__dict__.setdefault("executed_at", []).append(self.t)
        real(self, traj)

    monkeypatch.setattr(FakeRobot, "execute", execute)


@pytest.mark.usefixtures("executed_at")
def test_a_pad_that_loses_part_of_its_reading_is_rechecked_and_the_descent_goes_on():
    """The right pad loses 40 % of its reading 1 s into the descent, the object's line unchanged:
    the descent stops, the object is estimated again held still, the estimate agrees, and the
    descent goes on (a fresh trajectory) to the table: placed. (Before, object_slipped.)"""
    robot = _PadGain(theta=0.5, contact_height=CONTACT)
    root = build(robot)

    def settle(r, t):
        if t > 1.0:
            r.gain = np.array([1.0, 0.6])

    assert _descend_with(robot, root, settle) is Status.SUCCESS, error()
    assert result().success and len(robot.executed) >= 4  # alignment, descent, the descent resumed, ...
    resumed = robot.executed_at[2] - robot.executed_at[1]
    assert 1.0 < resumed < 1.5  # after the frames held still


@pytest.mark.usefixtures("executed_at")
@pytest.mark.parametrize("case", ["turned", "most_lost", "again"])
def test_a_pad_loss_fails_when_the_estimate_moved_the_pad_lost_most_or_it_keeps_coming(case, monkeypatch):
    """The same loss with the line turned by 0.5 rad (the placing normal moved: object_slipped);
    a pad left with 30 % of its reading (the grasp is lost: no recheck); losses that keep coming
    (the right pad, then the left: with RECHECKS = 1 the first is cleared, the second fails).
    Robot stopped, gripper closed."""
    import place_skill.behaviours.descent as descent

    monkeypatch.setattr(descent, "RECHECKS", 1)
    robot = _PadGain(theta=0.5, contact_height=None)
    root = build(robot)

    def disturb(r, t):
        if case == "turned" and t > 1.0:
            r.gain, r.theta = np.array([1.0, 0.6]), 1.0
        elif case == "most_lost" and t > 1.0:
            r.gain = np.array([1.0, 0.3])
        elif case == "again" and t > 1.0:
            r.gain = np.array([1.0 if t < 2.0 else 0.6, 0.6])

    assert _descend_with(robot, root, disturb) is Status.FAILURE
    e = error()
    assert e.code.value == "object_slipped" and e.phase == "lower", e
    expect = {"turned": "placing normal estimated again moved by", "most_lost": "keeps 30 % of its reading",
              "again": "again, after 1 that a fresh estimate cleared"}[case]
    assert expect in e.message, e.message
    assert robot.stops >= 1 and robot.opened_at is None and robot.state is not MotionState.RUNNING


@pytest.mark.parametrize("estimator", ["pca", "pca_ft"])
def test_a_slip_during_the_alignment_fails_before_the_descent(estimator, monkeypatch):
    """Also for an estimator that reads the wrench too (pca_ft), with a pads-only judge loaded:
    the slip check asks the run's estimator (docs/design.md 20e)."""
    import estimators.registry as reg
    from estimators.linefit import PCAEstimator
    from place_skill.behaviours.base import PADS_JUDGE

    monkeypatch.setitem(reg._registered, "pca_ft", lambda **kw: _wrench_reading_pca(refuse_regripped=False))
    monkeypatch.setitem(reg._registered, PADS_JUDGE, lambda **kw: PCAEstimator())
    robot = FakeRobot(contact_height=CONTACT)
    root = build(robot, estimator=estimator)
    for _ in range(3000):
        root.tick_once()
        if len(robot.executed) == 1:
            robot.theta += 0.6  # the object turns in the hand while the arm turns it upright
            break
        robot.advance(0.01)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "object_slipped" and error().phase == "align" and len(robot.executed) == 1


def test_verify_measures_a_tilt_and_pivots_it_flat():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.12)
    root = build(robot, verify_contact=True)
    assert tick_until_done(root, robot) is Status.SUCCESS, error()
    r = result()
    assert r.corrections == 1 and r.contact_tilts[0] == pytest.approx(0.12, abs=0.02) and r.residual_tilt == 0.0


def test_verify_takes_a_face_slapping_flat_for_a_landing_not_for_excessive_force():
    """A rigid face lands in one frame: the table force jumps past the force limit while the
    reaction's centre has not moved yet (the pybullet cylinder: 4.7 -> 18.9 N at the wrist), and
    keeps its load the frame after."""
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.12, face_force=14.0, face_shift=0.0)
    root = build(robot, verify_contact=True)
    assert tick_until_done(root, robot) is Status.SUCCESS, error()
    assert result().contact_tilts[0] == pytest.approx(0.12, abs=0.02) and result().residual_tilt == 0.0


def test_verify_takes_a_one_frame_force_spike_while_pivoting_for_a_glitch_not_a_landing():
    """The slap rule must not let one bad wrench frame end the verification as a landing (and the
    release then open): the table force jumps by 12 N for one frame and falls back."""
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    root = build(robot, verify_contact=True)
    verify = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")
    spiked = False
    for _ in range(20000):
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
        if not spiked and verify.status is Status.RUNNING and "pivoting (" in verify.feedback_message \
                and "(0.0 deg)" not in verify.feedback_message:
            robot.contact_height += 0.004  # 12 N more at the table for one frame
            robot.advance(0.01)
            root.tick_once()
            robot.contact_height -= 0.004
            spiked = True
        robot.advance(0.01)
    assert spiked and root.status is Status.FAILURE
    assert error().code.value == "sensor_invalid" and error().phase == "verify" and "one frame" in error().message
    assert robot.opened_at is None and robot.stops >= 1 and result().contact_tilts == []


def test_verify_turns_back_before_the_hand_meets_the_table():
    """The face lies the other way from G's side, and turning G's side down for up to 46 deg
    brings the hand onto the table at ~43 deg, whose reaction the wrist takes for the face
    landing (the pybullet palm at 16-33 deg, docs/safety.md). The pivot must not lower the hand
    within HAND_CLEARANCE of the contact, turn the other way instead and find the face there."""
    from place_skill.behaviours.verify import HAND_CLEARANCE

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3, tilt_sense=-1, edge_depth=0.07)
    root = build(robot, verify_contact=True, pivot_speed=0.6, max_pivot=0.8)
    assert tick_until_done(root, robot) is Status.SUCCESS, error()
    assert result().contact_tilts[0] == pytest.approx(0.3, abs=0.03) and result().residual_tilt == 0.0
    assert HAND_CLEARANCE - 0.002 < robot.hand_low < HAND_CLEARANCE + 0.004  # close to the table, not onto it


@pytest.mark.parametrize("late", [False, True])
def test_verify_turns_the_other_way_when_the_arm_cannot_turn_on(monkeypatch, late):
    """The first way runs the arm into its joint limits after 0.1 rad (pivot IK out of reach, as
    recorded in pybullet at 0.3 rad errors); the face lies the other way and must still be found.
    The second way failing too keeps its motion code."""
    import place_skill.behaviours.verify as verify
    from motion.errors import IKNotConvergedError

    real = verify.pivot_path

    def limited(model, q, P, axis, *a, **kw):
        R0 = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")._R0
        from motion.rotation import rotation_to_axis_angle

        ax, turned = rotation_to_axis_angle(model.tcp_pose(q)[:3, :3] @ R0.T)
        if axis @ R0[:, 1] * (1 if blocked == "first" else -1) > 0 and turned > 0.1:
            raise IKNotConvergedError("pivot: waypoint 1/2 out of reach", 0.01)
        return real(model, q, P, axis, *a, **kw)

    monkeypatch.setattr(verify, "pivot_path", limited)
    blocked = "first"
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3, tilt_sense=-1)
    root = build(robot, verify_contact=True, pivot_speed=0.6)
    on_tick = _verify_plans_a_tick_late(root)[1] if late else None  # the planning error arrives a tick late
    assert tick_until_done(root, robot, on_tick=on_tick) is Status.SUCCESS, error()
    assert result().contact_tilts[0] == pytest.approx(0.3, abs=0.03)
    blocked = "second"  # now the face's way is blocked at 0.1 rad: ik_failed, held, not released
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3, tilt_sense=-1)
    root = build(robot, verify_contact=True, pivot_speed=0.6)
    on_tick = _verify_plans_a_tick_late(root)[1] if late else None
    assert tick_until_done(root, robot, on_tick=on_tick) is Status.FAILURE
    assert error().code.value == "ik_failed" and error().phase == "verify" and robot.opened_at is None


def test_verify_plans_its_moves_off_the_tick_and_pivots_a_tilt_flat():
    """On a robot verify's press, slides and pivot chunks (tens of ms each on an arm: single ticks
    of 31-53 ms before) are planned on the planning thread: the phase holds still meanwhile, the
    streams checked, and measures the same tilt as when every plan is at once."""
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.12)
    root = build(robot, verify_contact=True)
    waits, on_tick = _verify_plans_a_tick_late(root)
    assert tick_until_done(root, robot, on_tick=on_tick) is Status.SUCCESS, error()
    r = result()
    assert r.corrections == 1 and r.contact_tilts[0] == pytest.approx(0.12, abs=0.02) and r.residual_tilt == 0.0
    assert len(waits) >= 5 and all(waits)  # press, two slides, pivot chunks: each waited, the arm still
    BB.clear()
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.12)
    root = build(robot, verify_contact=True)
    waits, on_tick = _verify_plans_a_tick_late(root)
    for _ in range(6000):  # the streams are checked while a plan is pending
        root.tick_once()
        on_tick(root)
        if waits and len(waits) > 3:
            break
        robot.advance(0.01)
    robot.advance(0.01)
    robot.wrench_on = False
    root.tick_once()
    assert root.status is Status.FAILURE and error().phase == "verify" and error().code == "sensor_dropout"
    assert robot.opened_at is None


class _PadFilling(FakeRobot):
    """Pads filled by one patch (no axis: the estimate is refused), live (read noise, and the table
    force presses it), so that the stream guards see a sensor, not a frozen image."""

    def tactile(self):
        img = np.full((2, 16, 16), 0.3) * (1.0 + 0.02 * self.table_force())
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)


def _g_side_cut_short(monkeypatch, turn_back_plannable: bool = True, probe: bool = False):
    """A tree whose verify phase finds the face G's side, 0.3 rad away, where the arm cannot turn
    beyond 0.1 rad (``pivot_path`` raises); the turn back (a pivot path without ``rise``) plans
    unless ``turn_back_plannable`` is False. ``probe``: the estimate is refused (a pad-filling
    patch) and probing is on. Returns (robot, root, the VerifyAndCorrect node)."""
    import place_skill.behaviours.verify as verify
    from motion.errors import IKNotConvergedError
    from motion.rotation import rotation_to_axis_angle

    real = verify.pivot_path

    def limited(model, q, P, axis, *a, **kw):
        R0 = node._R0
        if "rise" not in kw:  # the turn back (the pivots' chunks bound their rise)
            if not turn_back_plannable:
                raise IKNotConvergedError("pivot: waypoint 1/3 out of reach", 0.02)
            return real(model, q, P, axis, *a, **kw)
        ax, turned = rotation_to_axis_angle(model.tcp_pose(q)[:3, :3] @ R0.T)
        signed = turned if ax @ R0[:, 1] > 0 else -turned
        if axis @ R0[:, 1] > 0 and signed > 0.1:
            raise IKNotConvergedError("pivot: waypoint 1/2 out of reach", 0.01)
        return real(model, q, P, axis, *a, **kw)

    monkeypatch.setattr(verify, "pivot_path", limited)
    robot = (_PadFilling if probe else FakeRobot)(theta=0.5, contact_height=CONTACT, tilt=0.3, tilt_sense=1)
    root = build(robot, verify_contact=True, pivot_speed=0.6, probe_on_low_confidence=probe)
    node = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")
    return robot, root, node


def test_verify_passes_the_contact_on_at_its_orientation_when_g_side_is_cut_short(monkeypatch):
    """The face lies G's side, 0.3 rad away, but the arm cannot turn that way beyond 0.1 rad (the
    pybullet glue bottles, lipsticks and tabascos: the hand guard cut G's side at once, their faces
    flat within 3 deg). The other way finds no face. The contact is passed on unverified at the
    orientation it had (``residual_tilt`` None, no measured tilt), where the open loop would have
    released it, instead of failing ``tilt_uncorrected`` (the code before this rule)."""
    from motion.rotation import rotation_to_axis_angle

    robot, root, node = _g_side_cut_short(monkeypatch)
    assert tick_until_done(root, robot) is Status.SUCCESS, error()
    assert result().residual_tilt is None and result().contact_tilts == []
    _, back = rotation_to_axis_angle(robot.kinematics.tcp_pose(robot.q)[:3, :3] @ node._R0.T)
    assert back < np.radians(1.5)  # turned back to the contact's orientation (the release then rose a little)
    assert robot.opened_at is not None


def test_a_probe_whose_face_lies_beyond_reach_is_held_not_released_unverified(monkeypatch):
    """As above, but a probe: its contact's orientation is the hand-over's, not an estimate's, so
    there is nothing to pass on unverified (a shampoo touched at 49 deg was released and tipped
    over, measured): the phase fails ``tilt_uncorrected`` where it stands, the gripper closed."""
    robot, root, node = _g_side_cut_short(monkeypatch, probe=True)
    assert tick_until_done(root, robot) is Status.FAILURE
    e = error()
    assert e.phase == "verify" and e.code.value == "tilt_uncorrected" and "probe" in e.message, e
    assert result().strategy == "probe" and not result().success
    assert robot.opened_at is None and robot.stops >= 1 and robot.traj is None


@pytest.mark.parametrize("probe", [True, False])
def test_the_way_back_turns_as_far_as_a_box_leaves_a_probe(monkeypatch, probe):
    """After G's side turned ``turned`` rad and found no face, a probe's way back may turn past the
    start by what a box's faces leave: they lie 90 deg apart about the pivot's axis, so the other
    way has one within 90 deg less ``turned``, plus PROBE_SLIP for the object's lag in the grasp
    (a shampoo touched at 49 deg and a Cheez-It were held at the 50 deg the way back had before,
    measured; both placed with it). After an estimate the way back keeps ``max_pivot``. (The fake
    arm cannot turn 50 deg the other way at its pose, so the rule is checked on the node.)"""
    from place_skill.behaviours.verify import PROBE_SLIP

    robot, root, node = _g_side_cut_short(monkeypatch, probe=probe)
    tick_until_done(root, robot)
    assert result().strategy == ("probe" if probe else "estimate"), error()
    max_pivot = node.config.max_pivot
    for turned in (0.1, max_pivot):
        expected = max(max_pivot, np.pi / 2 - turned + PROBE_SLIP) if probe else max_pivot
        assert node._max_pivot(turned) == pytest.approx(expected)
    if probe:
        assert node._max_pivot(max_pivot) > np.radians(50.0)  # past the old bound, also after a full G's side


def _centre_in_G(robot: FakeRobot, along: float, above: float) -> np.ndarray:
    """A centre of mass ``above`` m over the corner that first touches the table (``edge_depth``
    below G) and ``along`` m from it across the pivot's axis, at the hand-over pose, in G."""
    T = robot.kinematics.tcp_pose(robot.q)
    n = T[:3, 1] - T[2, 1] * np.array([0.0, 0.0, 1.0])  # the pivot's axis: y_G made horizontal
    v = np.cross(n / np.linalg.norm(n), [0.0, 0.0, 1.0])  # along the table, across that axis
    corner = np.array([0.0, 0.0, -robot.edge_depth])  # where it first touches, relative to G (W axes)
    return T[:3, :3].T @ (corner + along * v + above * np.array([0.0, 0.0, 1.0]))


def _with_weight_torque(robot: FakeRobot, w):
    """The wrist's wrench ``w`` plus the held weight's torque about the wrist, as a real one reads it."""
    if w is None or robot.gripper_is_open():
        return w
    from fakes import WEIGHT

    T = robot.kinematics.tcp_pose(robot.q)
    c = T[:3, :3] @ robot.c_G + T[:3, 3]
    o = robot.kinematics.wrist_pose(robot.q)[:3, 3]
    return w + np.concatenate([np.zeros(3), T[:3, :3].T @ np.cross(c - o, [0.0, 0.0, WEIGHT])])


class _Weighted(_PadFilling):
    """A probed object (pads filled: the estimate is refused) with its centre of mass where
    :func:`_centre_in_G` puts it; the wrist reads its torque, so that the probe can weigh it."""

    def __init__(self, along: float, above: float, **kw):
        super().__init__(**kw)
        self.c_G = _centre_in_G(self, along, above)

    def wrench(self):
        return _with_weight_torque(self, super().wrench())


@pytest.mark.parametrize("along, above, standing", [(0.02, 0.08, True), (0.09, 0.02, False)])
def test_a_probe_weighs_the_landed_object_and_holds_it_when_a_side_landed(along, above, standing):
    """A probe lands some face flat; only the object's own lengths tell its base from a side (docs/
    safety.md: a box stands on its smaller face). Its centre of mass 8 cm above the corner it first
    touched with and 2 cm along the face: the face is the base (2 x 2 cm long, the object 2 x 8 cm
    tall above it), placed. 2 cm above and 9 cm along: a side, held with ``wrong_face`` and never
    released (with the turn base down off: the test below). The probe lifts the object 1 cm to
    weigh it, then lowers it back onto the face."""
    robot = _Weighted(along, above, theta=0.5, contact_height=CONTACT, tilt=0.3)
    root = build(robot, probe_on_low_confidence=True, retouch=False,  # (the pad-filling patch gives a re-touch no axis)
                 max_reorientations=0)
    status = tick_until_done(root, robot)
    r = result()
    assert r.strategy == "probe" and r.face_lengths is not None and len(r.contact_tilts) == 1
    along, across = r.face_lengths
    if standing:
        assert status is Status.SUCCESS, error()
        assert along < across and robot.opened_at is not None
        return
    assert status is Status.FAILURE
    e = error()
    assert e.code.value == "wrong_face" and e.phase == "verify" and along > across, e
    assert robot.opened_at is None and robot.stops >= 1 and not r.success


@pytest.mark.parametrize("along, above, standing", [(0.02, 0.08, True), (0.09, 0.02, False)])
def test_a_face_that_landed_flat_at_once_is_weighed_after_a_turn_in_free_air(along, above, standing):
    """Shampoo 16 and the demoted cuboid 1 on TIAGo (docs/safety.md) landed a face flat at the first
    touch: the hand had not turned since the free-air reading, so one lifted weighing left the centre
    of mass's height unknown (``placement_unconfirmed``, held). Now the lifted hand turns WEIGH_TURN in
    free air, weighs again and turns back: the face's lengths come out as for a pivoted landing."""
    robot = _Weighted(along, above, theta=0.5, contact_height=CONTACT, tilt=0.0)
    root = build(robot, probe_on_low_confidence=True, retouch=False, max_reorientations=0)
    status = tick_until_done(root, robot)
    r = result()
    assert r.strategy == "probe" and r.face_lengths is not None, error()
    measured = np.array(r.face_lengths)  # (the fake presses the corner ~1 cm into its stiff table)
    assert np.allclose(measured, [2 * along, 2 * above], atol=0.02), measured
    assert (measured[0] < measured[1]) == standing
    if standing:
        assert status is Status.SUCCESS, error()
        assert robot.opened_at is not None
    else:
        assert status is Status.FAILURE and error().code.value == "wrong_face" and robot.opened_at is None


@pytest.mark.parametrize("fault", ["turn unplannable", "turn back unplannable", "table touched"])
def test_a_weighing_turn_that_fails_holds_the_object(monkeypatch, fault):
    """The free-air weighing turn of a face that landed flat at once (the test above) fails: its
    turn cannot be planned (``placement_unconfirmed``: one weighing cannot tell base from side),
    the turn back cannot be planned (the planner's code), or the table carries the object during
    the turn (``placement_unconfirmed``). Each holds the object: never released, the arm stopped."""
    import place_skill.behaviours.landed_face as landed_face
    from motion.errors import IKNotConvergedError

    real = landed_face.pivot_path

    def pivot(model, q, P, axis, angle, *a, **kw):
        if (fault == "turn unplannable" and angle > 0) or (fault == "turn back unplannable" and angle < 0):
            raise IKNotConvergedError("pivot: waypoint 1/2 out of reach", 0.01)
        return real(model, q, P, axis, angle, *a, **kw)

    monkeypatch.setattr(landed_face, "pivot_path", pivot)

    class _Touches(_Weighted):
        def wrench(self):
            w = super().wrench()
            if fault == "table touched" and w is not None and getattr(node, "_stage", None) == "weigh_turn":
                w = 0.5 * w  # the table takes half the load as the hand turns
            return w

    robot = _Touches(0.02, 0.08, theta=0.5, contact_height=CONTACT, tilt=0.0)
    root = build(robot, probe_on_low_confidence=True, retouch=False, max_reorientations=0)
    node = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")
    assert tick_until_done(root, robot) is Status.FAILURE
    e = error()
    code, words = {"turn unplannable": ("placement_unconfirmed", "cannot turn it in free air"),
                   "turn back unplannable": ("ik_failed", "cannot turn the weighed object back"),
                   "table touched": ("placement_unconfirmed", "touched the table")}[fault]
    assert e.phase == "verify" and e.code.value == code and words in e.message, e
    assert robot.opened_at is None and robot.stops >= 1 and robot.traj is None and not result().success


def test_a_weighing_that_is_not_one_object_at_rest_is_held():
    """A wrist offset of 0.1 N m during the weighing (a fault campaign's wrench spike gave a "143 cm"
    face): no centre of mass explains both readings, so the landing is not judged, the object
    held (``placement_unconfirmed``), never turned or released on it."""
    class Offset(_Weighted):
        offset = False

        def wrench(self):
            w = super().wrench()
            return w if w is None or not self.offset else w + np.array([0.0, 0.0, 0.0, 0.1, 0.1, 0.1])

    robot = Offset(0.09, 0.02, theta=0.5, contact_height=CONTACT, tilt=0.3)
    root = build(robot, probe_on_low_confidence=True, retouch=False)
    node = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")

    def spike(tree) -> None:
        robot.offset = robot.offset or node.status is Status.RUNNING and node._stage == "weighing"
    assert tick_until_done(root, robot, on_tick=spike) is Status.FAILURE
    e = error()
    assert e.code.value == "placement_unconfirmed" and "not one object at rest" in e.message, e
    assert robot.opened_at is None and result().reorientations == 0


def test_a_side_landing_is_lifted_turned_base_down_and_placed_again():
    """The side landing of the test above with ``max_reorientations`` 1 (the default): verify lifts
    the object clear of the table and hands ``TurnBaseDown`` the base normal (normal to the pads'
    y_G and to the landed side), which the align - lower - verify sequence then places; the
    result says ``reoriented``. Every other failure, and a second side, pass through (next test)."""
    robot = _Weighted(0.09, 0.02, theta=0.5, contact_height=CONTACT, tilt=0.3)
    root = build(robot, probe_on_low_confidence=True, retouch=False)
    heights, phases = [], []

    def watch(tree) -> None:
        heights.append(float(robot.kinematics.tcp_pose(robot.q)[2, 3]))
        tip = tree.tip()
        phases.append(getattr(tip, "phase", "") if tip is not None else "")
    assert tick_until_done(root, robot, on_tick=watch) is Status.SUCCESS, error()
    r = result()
    assert r.strategy == "reoriented" and r.reorientations == 1 and r.success
    z_p = np.asarray(r.z_p_G)
    assert abs(z_p[1]) < 1e-9 and abs(np.linalg.norm(z_p) - 1.0) < 1e-9  # normal to the pads' axis y_G
    first_verify = phases.index("verify")
    turn = phases.index("align")  # the probe skipped its alignment within a tick: this is the turn's
    assert first_verify < turn < phases.index("verify", turn) < phases.index("release")
    assert max(heights[first_verify:turn]) > heights[first_verify] + 0.03  # lifted clear before turning
    assert robot.opened_at is not None
    e = py_trees.blackboard.Blackboard.get("/place_by_touch/estimate")
    assert e.ok and e.extras["source"] == "side_landing"
    align = next(n for n in root.iterate() if n.name == "AlignObject")
    assert align.run_estimator() is not None and align.trusted_estimator() is None  # no slip re-estimates for it


def test_turn_base_down_restarts_only_a_wrong_face_that_left_a_reorientation():
    """The decorator alone: a child failing ``wrong_face`` with a ``reorientation`` on the
    blackboard is run again with it as the estimate, at most ``max_reorientations`` times; one
    failing any other way, or ``wrong_face`` without a reorientation, fails through unchanged."""
    import py_trees

    from estimators.types import Estimate, frame_from_normal
    from estimators.types import Status as EstStatus
    from place_skill.behaviours import TurnBaseDown
    from place_skill.errors import Failure, FailureCode
    from place_skill.ports import PlaceResult

    ns = "/turn_test"
    bb = py_trees.blackboard.Client(name="turn_test", namespace=ns)
    for k in ("error", "reorientation", "estimate", "result"):
        bb.register_key(k, access=py_trees.common.Access.WRITE)

    class Fails(py_trees.behaviour.Behaviour):
        def __init__(self, code, leave):
            super().__init__("Fails")
            self.code, self.leave, self.runs = code, leave, 0

        def initialise(self):
            self.runs += 1

        def update(self):
            bb.error = Failure(self.code, "failed", "verify")
            bb.result.failure_code = self.code.value
            bb.reorientation = Estimate(EstStatus.OK, frame_from_normal(np.array([1.0, 0.0, 0.0]))) if self.leave else None
            return py_trees.common.Status.FAILURE

    for code, leave, most, runs in [(FailureCode.WRONG_FACE, True, 1, 2), (FailureCode.WRONG_FACE, True, 2, 3),
                                    (FailureCode.WRONG_FACE, False, 1, 1), (FailureCode.TILT_UNCORRECTED, True, 1, 1),
                                    (FailureCode.WRONG_FACE, True, 0, 1)]:
        bb.result, bb.estimate, bb.error, bb.reorientation = PlaceResult(estimator="tactile"), None, None, None
        child = Fails(code, leave)
        turn = TurnBaseDown("turn", child, most, ns)
        for _ in range(10):
            turn.tick_once()
            if turn.status is py_trees.common.Status.FAILURE:
                break
        assert turn.status is py_trees.common.Status.FAILURE and child.runs == runs, (code, leave, most, child.runs)
        assert bb.result.failure_code == code.value and bb.result.reorientations == runs - 1
        if runs > 1:
            assert bb.result.strategy == "reoriented" and np.allclose(bb.estimate.z_p_G, [1.0, 0.0, 0.0])
        assert bb.reorientation is None  # consumed (or never left): a later run never reads a stale one


@pytest.mark.parametrize("fell", [False, True])
def test_a_probes_re_touch_judges_the_object_against_how_it_was_held(monkeypatch, fell):
    """A probe's estimator could not read the object (its first estimate was refused); at the
    re-touch it answers, but its axis is 1 rad off the vertical for the standing object (as the
    network's for a standing Cheez-It, 0.76-1.28 rad, measured). The re-touch compares the
    re-gripped object with the same estimator's answer for the object held before the release:
    the same answer is a standing object (SUCCESS, the vertical rule would have said it fell); an
    answer turned by pi/2 after the re-grip is a fall (``object_moved``, held)."""
    import estimators.registry as reg
    from estimators.base import Estimator
    from estimators.types import Estimate
    from estimators.types import Status as EstStatus
    from motion.rotation import axis_angle

    class OddReader(Estimator):
        name = "odd_reader"
        refuse, regripped = True, False

        def _estimate(self, obs):
            R = axis_angle(np.array([1.0, 0.0, 0.0]), 1.0)
            if self.refuse:
                return Estimate(EstStatus.LOW_CONFIDENCE, R, 0.1, "cannot read it", self.name)
            if fell and np.asarray(obs.tactile)[0, 0, 0] > 0.8:  # the re-gripped pads' mark (Probed.tactile)
                R = axis_angle(np.array([1.0, 0.0, 0.0]), 1.0 + np.pi / 2)
            return Estimate(EstStatus.OK, R, 0.9, "", self.name)

    est = OddReader()
    monkeypatch.setitem(reg._registered, "odd_reader", lambda **kw: est)

    class Probed(_Weighted):
        def execute(self, trajectory):  # the first motion (the probe's descent): it answers from now on
            est.refuse = False
            super().execute(trajectory)

        released = False

        def open_gripper(self):
            self.released = True
            super().open_gripper()

        def close_gripper(self):
            est.regripped = est.regripped or self.released  # closing again after the release
            super().close_gripper()

        def tactile(self):
            img = super().tactile()
            if est.regripped:
                img[0, 0, 0] = 0.9  # a mark the estimator sees in the re-gripped frames alone
            return img

    robot = Probed(0.02, 0.08, theta=0.5, contact_height=CONTACT, tilt=0.3)
    root = build(robot, estimator="odd_reader", probe_on_low_confidence=True)
    status = tick_until_done(root, robot)
    r = result()
    assert r.strategy == "probe"
    if fell:
        assert status is Status.FAILURE and error().code.value == "object_moved", error()
        assert "where it was held" in error().message and r.stay_tilt > 1.5 and robot.closed >= 1
    else:
        assert status is Status.SUCCESS, error()
        assert r.stay_tilt < 1e-6 and robot.opened_at is not None


def test_probing_without_a_wrist_sensor_is_refused_before_any_motion():
    """The probe finds the face by pivoting on the wrist's reaction; a robot without F/T (run with
    ``tactile_only_contact``) keeps the refused estimate's ``low_confidence``, saying why."""
    robot = FakeRobot(contact_height=CONTACT)
    robot.has_wrench = False
    robot.image = np.full((2, 16, 16), 0.3, np.float32)
    root = build(robot, probe_on_low_confidence=True, tactile_only_contact=True)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "low_confidence" and "F/T" in error().message and robot.executed == []


@pytest.mark.parametrize("how", ["plan", "motion"])
def test_a_turn_back_that_cannot_be_made_stops_the_robot_and_keeps_the_object(monkeypatch, how):
    """As above (G's side cut short, no face the other way), but the turn back to the contact's
    orientation cannot be planned (the IK fails: ``ik_failed``) or its motion ends other than done
    (the controller aborts it: ``motion_failed``). Either is a FAILURE of the verify phase with the
    robot stopped and the gripper still closed: never released on a contact it could not restore."""
    robot, root, node = _g_side_cut_short(monkeypatch, turn_back_plannable=how != "plan")
    aborted = False
    for _ in range(6000):
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
        if how == "motion" and not aborted and getattr(node, "_stage", "") == "return" and robot.state is MotionState.RUNNING:
            robot.state, robot.traj, aborted = MotionState.FAILED, None, True  # the controller gives up
        robot.advance(0.01)
    assert root.status is Status.FAILURE
    e = error()
    assert e.phase == "verify" and "turn" in e.message and "back" in e.message, e
    assert e.code.value == ("ik_failed" if how == "plan" else "motion_failed"), e
    assert (how == "motion") == aborted
    assert robot.opened_at is None and robot.stops >= 1 and robot.traj is None and not result().success


def _pressed_past_slap(at) -> tuple:
    """A flat face whose press the contact slide drives past SLAP_LOAD: the object slides 1.7 mm
    down in the hand when verify's wiggle begins (+5 N on the ~4 N of the press). Ticks to the end;
    ``at(robot, verify's stage)`` runs every tick. Returns (robot, root, [the press after the slide])."""
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.0, face_force=15.0)
    root = build(robot, verify_contact=True)
    verify = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")
    pressed = []
    for _ in range(6000):
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
        stage = getattr(verify, "_stage", "") if verify.status is Status.RUNNING else ""
        if stage == "wiggle" and not pressed:
            _slide_in_hand(robot, -0.0017)
            pressed.append(robot.table_force())
        at(robot, stage)
        robot.advance(0.01)
    return robot, root, pressed


def test_verify_eases_a_press_past_the_slap_level_before_the_pivot_starts():
    """A face flat already, pressed to ~9 N by the contact slide (pybullet: a pringles can slid to
    8.2 N): its first chunk slaps it onto the table by 15 N more in one frame. Started from 9 N the
    slap rule (which needs a start below SLAP_LOAD) missed it and the force limit failed the run
    (24 N, ``excessive_force``); eased to MEASURE_FORCE first, the slap is a landing."""
    from place_skill.behaviours.verify import SLAP_LOAD

    start = []

    def at(robot, stage):
        if stage == "pivoting" and not start:
            start.append(robot.table_force())

    robot, root, pressed = _pressed_past_slap(at)
    assert pressed and pressed[0] > SLAP_LOAD
    assert root.status is Status.SUCCESS, error()
    assert start[0] < SLAP_LOAD and result().contact_tilts[0] < 0.02 and result().residual_tilt == 0.0


@pytest.mark.parametrize("how", ["plan", "motion"])
def test_an_ease_that_cannot_be_made_stops_the_robot_and_keeps_the_object(monkeypatch, how):
    """The press past the slap level of the test above must be eased before the pivot; the ease
    cannot be planned (``ik_failed``) or its motion ends failed (``motion_failed``): a FAILURE of
    the verify phase, the robot stopped, the gripper closed."""
    import place_skill.behaviours.verify as verify
    from place_skill.behaviours.verify import SLAP_LOAD

    real = verify.retreat_plan

    def blocked(*a, **kw):
        raise IKNotConvergedError("retreat: waypoint 1/2 out of reach", 0.01)

    if how == "plan":
        monkeypatch.setattr(verify, "retreat_plan", blocked)
    aborted = []

    def at(robot, stage):
        if how == "motion" and stage == "unload" and not aborted and robot.state is MotionState.RUNNING:
            robot.state, robot.traj = MotionState.FAILED, None
            aborted.append(True)

    robot, root, pressed = _pressed_past_slap(at)
    aborted = bool(aborted)
    assert pressed and pressed[0] > SLAP_LOAD and verify.retreat_plan is (blocked if how == "plan" else real)
    assert root.status is Status.FAILURE
    e = error()
    assert e.phase == "verify" and e.code.value == ("ik_failed" if how == "plan" else "motion_failed"), e
    assert (how == "motion") == aborted and (how == "plan" or "easing" in e.message)
    assert robot.opened_at is None and robot.stops >= 1 and not result().success


def _pivot_disturbed(robot: FakeRobot, disturb, **config) -> Status:
    """Run the tree with verification; ``disturb(robot, turned)`` runs every tick the pivot turns."""
    root = build(robot, verify_contact=True, **config)
    verify = robot.verify_node = next(n for n in root.iterate() if n.name == "VerifyAndCorrect")
    for _ in range(6000):
        root.tick_once()
        if root.status is not Status.RUNNING:
            break
        if verify.status is Status.RUNNING and getattr(verify, "_stage", "") == "pivoting":
            disturb(robot, verify._turned(robot.q))
        robot.advance(0.01)
    return root.status


def _slide_in_hand(robot: FakeRobot, up: float) -> None:
    """The object moves ``up`` m along +z_W in the hand (its edge rigid in G)."""
    robot._E_G = robot._E_G + robot.kinematics.tcp_pose(robot.q)[:3, :3].T @ np.array([0.0, 0.0, up])


def test_verify_goes_on_with_the_same_turn_after_a_lift_off():
    """After 0.1 rad of a 0.3 rad tilt's pivot the object slips 1 cm up in the hand: it leaves the
    table. The pivot lowers it again, locates the contact against the table's known height, and
    turns on the same way: the measured tilt is the whole turn since the first contact (a restart
    from the new contact measured 0.002 rad: a false flat)."""
    slipped = []

    def slip(robot, turned):
        if not slipped and turned > 0.1:
            _slide_in_hand(robot, 0.01)
            slipped.append(turned)

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    assert _pivot_disturbed(robot, slip, pivot_speed=0.3) is Status.SUCCESS, error()
    assert slipped and result().corrections == 2 and result().contact_tilts[0] == pytest.approx(0.3, abs=0.03)


@pytest.mark.parametrize("side", [1, -1])
def test_verify_does_not_take_a_contact_located_2_cm_off_for_a_flat_face(side):
    """Right after the contact was located the edge moves 2 cm across the pivot axis in the hand
    (pybullet: a pringles can slipped in the hand while its contact was located; the first pivot
    frame read the reaction 21 mm beyond P, taken at once for a flat face at 19.8 deg of tilt:
    released, it fell). A centre that sits off P before any turn is not a landing: the run either
    finds the face (the whole 0.3 rad turned) or fails held, never a flat face after ~0 rad."""
    moved = []

    def slip(robot, turned):
        if not moved:
            v = np.cross(robot.verify_node._n, [0.0, 0.0, 1.0])
            R = robot.kinematics.tcp_pose(robot.q)[:3, :3]
            robot._E_G = robot._E_G + R.T @ (side * 0.02 * v)
            moved.append(turned)

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    status = _pivot_disturbed(robot, slip, pivot_speed=0.3)
    assert moved and moved[0] < 1e-3
    if status is Status.SUCCESS:
        assert result().contact_tilts[-1] == pytest.approx(0.3, abs=0.05)
    else:
        assert error().code.value == "tilt_uncorrected" and robot.opened_at is None


def test_verify_does_not_take_a_torque_glitch_at_a_weak_load_for_a_landing():
    """After 0.05 rad of a 0.3 rad tilt's pivot the table force sags to ~0.7 N (the object nearly
    lifts off) and the wrist's torque about the grasp axis jumps by 20 mN m for three frames: read
    as a centre ~3 cm off (pybullet: 9.5 mm at 0.69 N from a tabasco's noise, taken for a flat
    face at 20 deg of tilt: a false success). Such a weak load does not make a landing."""
    from fakes import TABLE_STIFFNESS

    glitch = []

    def sag(robot, turned):
        if turned > 0.05 and not glitch:
            robot.contact_height -= (robot.table_force() - 0.7) / TABLE_STIFFNESS
            glitch.append(3)
            real = robot.wrench

            def wrench():
                w = real()
                if w is not None and glitch[0] > 0:
                    glitch[0] -= 1
                    w[4] += 0.02
                return w

            robot.wrench = wrench

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    status = _pivot_disturbed(robot, sag, pivot_speed=0.3)
    assert glitch and glitch[0] == 0
    if status is Status.SUCCESS:
        assert result().contact_tilts[-1] == pytest.approx(0.3, abs=0.05)
    else:
        assert error().phase == "verify" and robot.opened_at is None


def test_verify_fails_held_when_the_contacts_it_may_locate_run_out():
    """With ``max_corrections`` 1 the first contact is the only one: a lift-off mid-pivot ends
    ``tilt_uncorrected`` with the robot stopped and the gripper closed."""
    def slip(robot, turned):
        if turned > 0.1 and not getattr(robot, "slipped", False):
            _slide_in_hand(robot, 0.01)
            robot.slipped = True

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    assert _pivot_disturbed(robot, slip, pivot_speed=0.3, max_corrections=1) is Status.FAILURE
    assert error().code.value == "tilt_uncorrected" and "1 correction" in error().message
    assert robot.opened_at is None and robot.stops >= 1 and robot.state is not MotionState.RUNNING


def test_verify_locates_the_contact_again_when_the_table_force_creeps_up():
    """While pivoting the object creeps 5 mm down in the hand over 0.25 s (a turn about a point
    that is no longer the contact presses into the table, like the pybullet cuboid turned back
    from 34 deg, 15 N): past RELOCATE_LOAD the robot stops, eases the press, locates the contact
    again at the table's known height, and the same turn goes on to the face."""
    creep, peak = [], []

    def creep_down(robot, turned):
        peak.append(robot.table_force())
        if turned > 0.1 and len(creep) < 25:
            _slide_in_hand(robot, -2e-4)
            creep.append(turned)

    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=0.3)
    assert _pivot_disturbed(robot, creep_down, pivot_speed=0.3) is Status.SUCCESS, error()
    assert len(creep) == 25 and result().contact_tilts[0] == pytest.approx(0.3, abs=0.03)
    assert result().corrections >= 2 and max(peak) < 14.0  # 5 mm: 15 N more without the relocation


def test_verify_fails_when_no_face_lands_within_the_pivot():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT, tilt=1.0)  # never lands within max_pivot either way
    root = build(robot, max_pivot=0.2, verify_contact=True)
    assert tick_until_done(root, robot) is Status.FAILURE
    assert error().code.value == "tilt_uncorrected" and error().phase == "verify" and robot.opened_at is None


def test_release_refuses_to_open_when_the_table_carries_nothing():
    from place_skill.behaviours import ReleaseAndRetract
    from place_skill.ports import Contact

    robot = FakeRobot(contact_height=None)  # the wrist carries the full weight: nothing below
    rel = ReleaseAndRetract(namespace=NS)
    rel.setup(robot=robot, executor=InlineExecutor())
    w = py_trees.blackboard.Client(name="test", namespace=NS)
    for k in ("contact", "result"):
        w.register_key(k, access=py_trees.common.Access.WRITE)
    w.set("result", PlaceResult("pca"))
    w.set("contact", Contact(0.0, robot.q.tolist(), 0.9, [0.001, 0.001], -1.0, 0.0, [0.05, 0.05], "test", 1.0))
    messages = set()
    for _ in range(1000):
        rel.tick_once()
        messages.add(rel.feedback_message)
        if rel.status is not Status.RUNNING:
            break
        robot.advance(0.01)
    assert rel.status is Status.FAILURE and error().code.value == "not_supported"
    assert "re-seating the object on the table" in messages  # it went down once more, then gave up
    assert robot.opened_at is None and robot.closed == 0


class _LooseGrip(FakeRobot):
    """A gripper that takes a force command (``loosen_grip``). ``hanging``: the object hangs in the
    fingers, whose tips stand on the table, so in a loose grip it falls and stops loading the
    wrist until the grasp force is back."""

    def __init__(self, hanging: bool, nan_when_loose: bool = False, **kw):
        super().__init__(**kw)
        self.hanging, self.nan_when_loose, self.loose, self.loosened_with = hanging, nan_when_loose, None, []

    def loosen_grip(self, force):
        self.loose = force
        self.loosened_with.append(force)
        return True

    def close_gripper(self):
        self.loose = None
        super().close_gripper()

    def wrench(self):
        w = super().wrench()
        if self.nan_when_loose and self.loose is not None:
            return np.full(6, np.nan)
        if self.hanging and self.loose is not None and w is not None:
            from fakes import WEIGHT

            w[:3] -= self.kinematics.tcp_pose(self.q)[:3, :3].T @ np.array([0.0, 0.0, WEIGHT])
        return w


@pytest.mark.parametrize("hanging", [True, False])
def test_a_loose_grip_before_opening_catches_an_object_hanging_in_the_fingers(hanging):
    from fakes import WEIGHT

    robot = _LooseGrip(hanging, theta=0.5, contact_height=CONTACT)
    root = build(robot)
    status = tick_until_done(root, robot)
    assert robot.loosened_with and robot.loosened_with[0] == pytest.approx(0.25 * WEIGHT, rel=0.1)  # friction <= W / 2
    if hanging:  # the table pushing on the fingertips passed the support check; the loose grip shows the fall
        assert status is Status.FAILURE and error().code.value == "not_supported" and "fingers" in error().message
        assert robot.opened_at is None and robot.closed == 1 and robot.loose is None  # never opened, grasp force back
    else:
        assert status is Status.SUCCESS and result().success


def test_an_invalid_wrench_during_the_loose_grip_fails_with_the_grasp_force_back():
    robot = _LooseGrip(hanging=True, nan_when_loose=True, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot), robot) is Status.FAILURE
    assert error().code.value == "sensor_invalid" and robot.loosened_with
    assert robot.loose is None and robot.closed == 1 and robot.opened_at is None  # squeezing again, never opened


class _SilentPads(_LooseGrip):
    """A thin object that slides along its axis in the grasp at the table contact: the wrist feels
    the press, the pads' images do not change."""

    def tactile(self):
        img = line_image(self.theta)
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)


@pytest.mark.parametrize("hanging", [False, True])
def test_a_contact_only_the_wrist_feels_is_released_only_after_the_loose_grip_test(hanging):
    """Opted in, the press the wrist feels but the pads do not is a contact where the grip can be loosened:
    a standing object is placed (the contact says which evidence it rests on), one hanging in the
    fingers whose tips stand on the table is held (never opened)."""
    robot = _SilentPads(hanging, theta=0.5, contact_height=CONTACT)
    status = tick_until_done(build(robot, wrist_only_contact=True), robot)
    assert robot.loosened_with  # the loose-grip test ran
    if hanging:
        assert status is Status.FAILURE and error().code.value == "not_supported" and error().phase == "release"
        assert robot.opened_at is None and robot.loose is None
    else:
        assert status is Status.SUCCESS and result().success
        contact = py_trees.blackboard.Blackboard.get("/place_by_touch/contact")
        assert contact.pads_agree is False and "wrist's press alone" in contact.evidence


class _SilentPadsNoForceCommand(_SilentPads):
    def loosen_grip(self, force):
        super().loosen_grip(force)
        return False  # the gripper refuses the force command: the loose-grip test cannot run


def test_a_contact_only_the_wrist_feels_is_never_opened_on_when_the_loose_grip_cannot_run():
    robot = _SilentPadsNoForceCommand(False, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot, wrist_only_contact=True), robot) is Status.FAILURE
    assert error().code.value == "not_supported" and error().phase == "release" and "press alone" in error().message
    assert robot.opened_at is None and robot.stops > 0


def test_a_contact_only_the_wrist_feels_is_refused_without_the_loose_grip_test():
    """Off (``wrist_only_contact``, the default, and no probing to fall back on), or on a robot that
    cannot loosen its grip (the fingers-first case of the pattern test above), the same press is
    refused before opening."""
    robot = _SilentPads(False, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot, probe_on_low_confidence=False), robot) is Status.FAILURE
    assert error().code.value == "sensor_invalid" and error().phase == "lower" and "did not agree" in error().message
    assert robot.opened_at is None and not robot.loosened_with


class _ProbedSilentPads(_LooseGrip):
    """A probed object (one filled patch: the estimate is refused) that stands on its base (the
    weighing of :class:`_Weighted`) and whose pads do not change at the table contact."""

    def __init__(self, **kw):
        super().__init__(False, **kw)
        self.c_G = _centre_in_G(self, 0.02, 0.08)

    def tactile(self):
        img = np.full((2, 16, 16), 0.3)
        return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)

    def wrench(self):
        return _with_weight_torque(self, super().wrench())


def test_a_probes_contact_only_the_wrist_feels_is_a_contact_released_after_the_loose_grip_test():
    """A probe has no estimate whose side landing the pads' silence would guard against (its landed
    face is weighed), so the wrist's press alone is its contact without ``wrist_only_contact``
    (a probed shampoo's pads moved +1.8 / +0.4 sigma, measured): placed after the loose-grip test."""
    robot = _ProbedSilentPads(theta=0.5, contact_height=CONTACT, tilt=0.3)
    status = tick_until_done(build(robot, probe_on_low_confidence=True, retouch=False), robot)
    assert status is Status.SUCCESS, error()
    contact = py_trees.blackboard.Blackboard.get("/place_by_touch/contact")
    assert result().strategy == "probe" and contact.pads_agree is False and robot.loosened_with


class _EstimatedSilentPads(_ProbedSilentPads):
    """As :class:`_ProbedSilentPads`, but its pads show a line: the estimate is accepted."""

    def tactile(self):
        return _SilentPads.tactile(self)


@pytest.mark.parametrize("tilt", [0.3, 0.0])
def test_an_estimate_whose_press_the_pads_do_not_confirm_goes_on_as_a_probe(tilt):
    """Shampoo 0, 1, 7, 13, 15 on TIAGo (docs/safety.md): accepted estimates whose 8 N press the
    pads did not confirm were refused (``sensor_invalid``). With probing allowed the estimate is no
    longer trusted and the run goes on as a probe from that contact: the landed face is weighed
    (a face that lands flat at once after a turn in free air: the Panda's side landings of wrong
    estimates, docs/design.md "A press the pads feel weakly", were such flat landings), and the
    base is placed after the loose-grip test."""
    robot = _EstimatedSilentPads(theta=0.5, contact_height=CONTACT, tilt=tilt)
    status = tick_until_done(build(robot, retouch=False), robot)
    assert read(NS, "estimate").ok and result().strategy == "probe"  # accepted, then no longer trusted
    assert status is Status.SUCCESS, error()
    assert result().face_lengths is not None  # weighed
    contact = py_trees.blackboard.Blackboard.get("/place_by_touch/contact")
    assert contact.pads_agree is False and robot.loosened_with


@pytest.mark.parametrize("protrudes", [0.002, 0.024])
def test_a_wrist_only_contact_at_the_fingertips_height_is_held(protrudes):
    """Fault campaign episode 197 (docs/safety.md): a glue bottle held with the fingertips below it
    pressed them into the table, the pads silent; probed from that press it was pivoted, weighed
    and released lying, with SUCCESS. A wrist-only contact located less than FINGER_TOUCH below the
    hand's lowest point is now held (``not_supported``) before the pivot; an object that reaches
    24 mm below the fingers is placed as before."""
    from motion.hand_geometry import lowest_point
    from place_skill.behaviours.verify import FINGER_TOUCH

    probe = _EstimatedSilentPads(theta=0.5, contact_height=CONTACT)
    T = probe.kinematics.tcp_pose(probe.q)
    below_G = float(T[2, 3] - lowest_point(T, probe.kinematics.hand_points))  # the fingertips below G, at Q_PLACE
    robot = _EstimatedSilentPads(theta=0.5, contact_height=CONTACT, tilt=0.3, edge_depth=below_G + protrudes)
    status = tick_until_done(build(robot, retouch=False), robot)
    if protrudes > FINGER_TOUCH:
        assert status is Status.SUCCESS, error()
        return
    e = error()
    assert status is Status.FAILURE and e.code.value == "not_supported" and e.phase == "verify" and "fingertips" in e.message, e
    assert robot.opened_at is None and not result().success


def test_example_tree_never_retries_once_the_object_touched_the_table():
    from place_skill.task_behaviours import CanRetry

    bb = py_trees.blackboard.Client(name="t", namespace="/task/place")
    bb.register_key("result", access=py_trees.common.Access.WRITE)
    check = CanRetry(namespace="/task/place")
    bb.set("result", PlaceResult("tactile", failure_code="low_confidence", failed_phase="estimate"))
    assert check.update() is Status.SUCCESS
    bb.set("result", PlaceResult("tactile", failure_code="not_supported", failed_phase="release", touched_table=True))
    assert check.update() is Status.FAILURE
    bb.set("result", PlaceResult("tactile", failure_code="bad_parameter", failed_phase="estimate"))
    assert check.update() is Status.FAILURE


def test_an_object_gone_when_the_fingers_close_again_is_no_success():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT)
    robot.falls_when_released = True
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    e = error()
    assert e.code.value == "object_moved" and e.phase == "release" and "narrower" in e.message
    assert not result().success and robot.closed == 1


def test_without_the_retouch_the_release_ends_after_the_stay_check():
    robot = FakeRobot(theta=0.5, contact_height=CONTACT)
    robot.falls_when_released = True  # unseen: nothing closes on the object again
    root = build(robot, retouch=False)
    assert tick_until_done(root, robot) is Status.SUCCESS
    assert robot.closed == 0 and result().retouch_offset is None


def test_a_re_estimate_that_cannot_be_trusted_is_no_success():
    """The fingers close where they held the object, but the pads now show a patch without an axis
    (PCA refuses it): standing is not shown, so the run fails instead of reporting success."""

    class Regripped(FakeRobot):
        def close_gripper(self):
            super().close_gripper()
            r, c = np.mgrid[0:16, 0:16]
            disc = (((r - 7.5) ** 2 + (c - 7.5) ** 2) < 16).astype(np.float32) * 0.5
            self.image = np.stack([disc, disc])

        def tactile(self):  # a real pad's read noise: a bit-identical stream would be "frozen"
            img = super().tactile()
            if self.image is None or img is None:
                return img
            return np.clip(img + 0.002 * self.rng.standard_normal(img.shape), 0, 1).astype(np.float32)

    robot = Regripped(theta=0.5, contact_height=CONTACT)
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    e = error()
    assert e.code.value == "placement_unconfirmed" and e.phase == "release" and "low_confidence" in e.message, e
    assert not result().success and robot.closed >= 1


@pytest.mark.parametrize("turn, fell", [(np.pi, False), (np.pi / 2, True)])
def test_the_re_estimate_after_the_release_is_judged_by_its_axis(monkeypatch, turn, fell):
    """With the table under the object the estimators cannot tell up from down: a re-estimate
    turned by pi (same axis) is a standing object; one turned by pi/2 (a fall) is not."""
    import dataclasses

    import estimators.registry as reg
    from estimators.linefit import PCAEstimator
    from motion.rotation import axis_angle

    class TurnedAfterRegrip(PCAEstimator):
        regripped = False

        def _estimate(self, obs):
            e = super()._estimate(obs)
            if self.regripped and e.R_GO is not None:
                return dataclasses.replace(e, R_GO=axis_angle(e.R_GO[:, 0], turn) @ e.R_GO)  # about its own x axis
            return e

    est = TurnedAfterRegrip()
    monkeypatch.setitem(reg._registered, "turned_pca", lambda **kw: est)

    robot = _Regripped(est, theta=0.5, contact_height=CONTACT)
    root = build(robot, estimator="turned_pca")
    status = tick_until_done(root, robot)
    if fell:
        assert status is Status.FAILURE and error().code.value == "object_moved" and "placing axis" in error().message
    else:
        assert status is Status.SUCCESS, error()
        assert result().stay_tilt < 0.1


class _FingerAgainstObject(FakeRobot):
    """Once the open gripper has risen ``after`` m above where it last opened (the retreat), a
    finger rubs the object's side: the wrist feels ``push`` N across the grasp for ``frames``
    wrench readings (None: for the rest of the run)."""

    def __init__(self, push: float, frames: int | None = None, after: float = 0.005, **kw):
        super().__init__(**kw)
        self.push, self.frames, self.after = push, frames, after
        self.z_open, self.pushed = None, 0

    def open_gripper(self):
        super().open_gripper()
        self.z_open = float(self.kinematics.tcp_pose(self.q)[2, 3])

    def wrench(self):
        w = super().wrench()
        z = float(self.kinematics.tcp_pose(self.q)[2, 3])
        rising = w is not None and self.gripper_is_open() and self.z_open is not None and z > self.z_open + self.after
        if rising and (self.frames is None or self.pushed < self.frames):
            self.pushed += 1
            w = w + np.array([0.0, self.push, 0.0, 0.0, 0.0, 0.0])
        return w


@pytest.mark.parametrize("push, frames, clear", [(0.5, None, False), (0.2, None, True), (1.0, 2, True)])
def test_the_retreat_stops_when_the_open_gripper_still_touches_the_object(push, frames, clear):
    """Cheez-It, probing trial 14 (docs/safety.md): the box stood, but a finger still rubbed its
    side while G retreated (wrist 0.36-0.98 N; clean retreats 0.01-0.14 N) and SUCCESS was reported.
    A push above LEAN_FORCE for ALARM_FRAMES frames now stops the arm with ``gripper_not_clear``;
    a weaker push or a shorter jolt lets the retreat finish."""
    robot = _FingerAgainstObject(push, frames, theta=0.5, contact_height=CONTACT)
    root = build(robot)
    status = tick_until_done(root, robot)
    rise = float(robot.kinematics.tcp_pose(robot.q)[2, 3]) - robot.z_open
    if clear:
        assert status is Status.SUCCESS, error()
        assert rise > 0.09  # the whole retreat_distance (0.1 m)
        return
    assert status is Status.FAILURE
    e = error()
    assert e.code.value == "gripper_not_clear" and e.phase == "release" and "while retreating" in e.message, e
    assert not result().success
    assert robot.traj is None and robot.state is MotionState.STOPPED  # stopped where it felt the push
    assert 0.005 < rise < 0.02


def test_a_tactile_dropout_while_re_touching_fails_as_a_dropout_holding_the_object():
    """Fault campaign episode 109: the pads' stream stopped while the fingers closed again; the
    re-estimate then read a window with missing frames and raised (internal_error). Now the re-touch
    checks every frame like the stages before it."""

    class Dropping(FakeRobot):
        def close_gripper(self):
            super().close_gripper()
            self.dropped = True

        def tactile(self):
            return None if getattr(self, "dropped", False) else super().tactile()

    robot = Dropping(theta=0.5, contact_height=CONTACT)
    root = build(robot)
    assert tick_until_done(root, robot) is Status.FAILURE
    e = error()
    assert e.code.value == "sensor_dropout" and e.phase == "release", e
    assert not result().success and robot.closed >= 1


def _wrench_reading_pca(refuse_regripped: bool):
    """A PCA that also reads the wrench and, once the fingers closed again, refuses the re-gripped
    object even in its coarse form (as the tactile + F/T network does: the stored free-air wrench
    with the table under the object is unlike its training data)."""
    import dataclasses

    from estimators.linefit import PCAEstimator
    from estimators.types import Status as EstStatus

    class WrenchReading(PCAEstimator):
        needs_wrench = True
        regripped = False

        def _estimate(self, obs):
            e = super()._estimate(obs)
            if refuse_regripped and self.regripped:
                return dataclasses.replace(e, status=EstStatus.LOW_CONFIDENCE, reason="input unlike the training data")
            return e

    return WrenchReading()


def test_a_run_on_tactile_and_wrench_has_the_pads_alone_judge_the_re_gripped_object(monkeypatch):
    """With the table carrying the object the wrench says nothing about it: the re-touch asks the
    pads-only estimator (``PADS_JUDGE``), which sees it standing; fails when the re-touch asks
    the run's estimator (it refuses the re-gripped object: placement_unconfirmed)."""
    import estimators.registry as reg
    from estimators.linefit import PCAEstimator
    from place_skill.behaviours.base import PADS_JUDGE

    est = _wrench_reading_pca(refuse_regripped=True)
    judge = PCAEstimator()
    asked = []
    judge._estimate = lambda obs, f=judge._estimate: asked.append(obs.wrench) or f(obs)
    monkeypatch.setitem(reg._registered, "pca_ft", lambda **kw: est)
    monkeypatch.setitem(reg._registered, PADS_JUDGE, lambda **kw: judge)
    robot = _Regripped(est, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot, estimator="pca_ft"), robot) is Status.SUCCESS, error()
    assert robot.closed == 1 and result().stay_tilt < 0.1
    assert asked and all(w is None for w in asked)  # the judge was asked, and its frames carry no wrench


def test_without_a_pads_only_estimator_the_re_touch_asks_the_runs_own(monkeypatch):
    """No pads-only estimator to load (a robot without a tactile model): the run's estimator
    judges, and its refusal of the re-gripped object is a safe placement_unconfirmed."""
    import estimators.registry as reg
    from place_skill.behaviours.base import PADS_JUDGE

    def missing(**kw):
        raise FileNotFoundError("no tactile model for this robot")

    est = _wrench_reading_pca(refuse_regripped=True)
    monkeypatch.setitem(reg._registered, "pca_ft", lambda **kw: est)
    monkeypatch.setitem(reg._registered, PADS_JUDGE, missing)
    robot = _Regripped(est, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot, estimator="pca_ft"), robot) is Status.FAILURE
    e = error()
    assert e.code.value == "placement_unconfirmed" and e.phase == "release" and "low_confidence" in e.message, e
    assert not result().success and robot.closed == 1 and robot.opened_at is None  # held again


def test_the_re_touch_asks_the_estimators_coarse_form(monkeypatch):
    """A fine check that refuses the re-gripped object (as the network's error head does with the
    table under it) does not stop the re-touch: standing or fallen is asked of ``coarse()``."""
    import copy
    import dataclasses

    import estimators.registry as reg
    from estimators.linefit import PCAEstimator
    from estimators.types import Status as EstStatus

    class Fussy(PCAEstimator):
        regripped = False
        fine = True

        def _estimate(self, obs):
            e = super()._estimate(obs)
            if self.fine and self.regripped:
                return dataclasses.replace(e, status=EstStatus.LOW_CONFIDENCE, reason="fine check refuses")
            return e

        def coarse(self):
            twin = copy.copy(self)
            twin.fine = False
            return twin

    est = Fussy()
    monkeypatch.setitem(reg._registered, "fussy_pca", lambda **kw: est)

    robot = _Regripped(est, theta=0.5, contact_height=CONTACT)
    assert tick_until_done(build(robot, estimator="fussy_pca"), robot) is Status.SUCCESS, error()
    assert robot.closed == 1 and result().stay_tilt < 0.1


def _refusing_until_regripped_pca(refuse_after: bool):
    """A PCA whose first estimate is refused (low_confidence, as for a box larger than the pads), so
    the run probes; once the fingers close again it answers normally, or refuses again."""
    import dataclasses

    from estimators.linefit import PCAEstimator
    from estimators.types import Status as EstStatus

    class Refusing(PCAEstimator):
        regripped = False

        def _estimate(self, obs):
            e = super()._estimate(obs)
            if not self.regripped or refuse_after:
                return dataclasses.replace(e, status=EstStatus.LOW_CONFIDENCE, reason="faces larger than the pads")
            return e

    return Refusing()


@pytest.mark.parametrize("refuse_after", [False, True])
def test_a_probing_run_confirms_standing_by_a_re_estimate_not_by_the_width_alone(monkeypatch, refuse_after):
    """A probing run had no trusted estimate, and its re-touch used to check only the fingers' width,
    which a box that fell in the plane of the pads keeps: 6 of 20 Cheez-It probing trials reported
    SUCCESS lying on their side. Now the run's estimator is asked the coarse question too; a refusal
    is placement_unconfirmed, the object held again."""
    import estimators.registry as reg

    class Weighted(_Regripped):  # a box standing on its base: the probe's weighing lets it go on
        def wrench(self):
            return _with_weight_torque(self, super().wrench())

    est = _refusing_until_regripped_pca(refuse_after)
    monkeypatch.setitem(reg._registered, "refusing_pca", lambda **kw: est)
    robot = Weighted(est, theta=0.5, contact_height=CONTACT, tilt=0.3)  # (a face flat at once: nothing to weigh by)
    robot.c_G = _centre_in_G(robot, 0.02, 0.08)
    status = tick_until_done(build(robot, estimator="refusing_pca", probe_on_low_confidence=True), robot)
    assert result().strategy == "probe"
    if refuse_after:
        assert status is Status.FAILURE and error().code.value == "placement_unconfirmed", error()
        assert not result().success and robot.opened_at is None  # held again
    else:
        assert status is Status.SUCCESS, error()
        assert result().stay_tilt is not None  # the re-estimate was made (the fake's probe leaves 0.35 rad)


def test_the_running_contact_fit_is_the_least_squares_over_its_frames():
    """ContactFit's normal equations give contact_point's least squares: a point recovered from
    frames whose forces turn, and the same answer as numpy's lstsq on the stacked rows."""
    from place_skill.contact_point import MIN_FORCE, ContactFit, contact_point

    def _skew(v):  # [v]x, for the reference rows
        return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])

    rng = np.random.default_rng(3)
    P, o = np.array([0.01, -0.02, -0.08]), np.array([0.0, 0.0, -0.16])
    frames = []
    for _ in range(40):
        F = np.array([*rng.uniform(-2, 2, 2), -4.0])
        frames.append((F, np.cross(P - o, F) + 1e-4 * rng.standard_normal(3), o))
    frames.append((np.array([0.1, 0.0, 0.0]), np.zeros(3), o))  # too weak: ignored
    assert np.linalg.norm(frames[-1][0]) < MIN_FORCE
    fit = ContactFit()
    for f in frames:
        fit.add(f)
    assert fit.frames == 40
    got = fit.solve(-0.08, np.array([0.0, 0.0, 1.0]), 0.5)
    assert np.allclose(got, P, atol=1e-4) and np.allclose(contact_point(frames, -0.08), got)
    A = np.vstack([*(-_skew(F) for F, _, _ in frames[:-1]), 0.5 * np.array([[0.0, 0.0, 1.0]])])
    b = np.concatenate([*(t - _skew(F) @ oo for F, t, oo in frames[:-1]), [0.5 * -0.08]])
    assert np.allclose(np.linalg.lstsq(A, b, rcond=None)[0], got, atol=1e-10)
    assert ContactFit().solve(-0.08) is None


def test_a_lagged_fit_is_the_fit_over_its_frames_bit_for_bit():
    """LaggedFit (verify's press log, which its pivot goes on refitting) holds the newest frames back
    from its fit and gives, at any time, the same sums as a new fit over every frame or over all but
    the newest ``lag``: verify's contact is located without refitting the press in one tick."""
    from place_skill.contact_point import ContactFit, LaggedFit

    rng = np.random.default_rng(4)
    frames = [(np.array([*rng.uniform(-2, 2, 2), -rng.uniform(0, 6)]), rng.standard_normal(3), rng.standard_normal(3))
              for _ in range(60)]
    log = LaggedFit(3)

    def fresh(fs):
        f = ContactFit()
        for fr in fs:
            f.add(fr)
        return f

    for n, frame in enumerate(frames, 1):
        log.add(frame)
        full, ref = log.full(), fresh(frames[:n])
        assert log.count == n and full.frames == ref.frames
        assert full._AtA.tobytes() == ref._AtA.tobytes() and full._Atb.tobytes() == ref._Atb.tobytes()
        lagged = fresh(frames[:max(0, n - 3)])
        assert log.fit._AtA.tobytes() == lagged._AtA.tobytes() and log.fit.frames == lagged.frames
    before = log.fit._AtA.copy()
    log.full().add(frames[0])  # the full fit is a copy
    assert np.array_equal(log.fit._AtA, before)


def test_the_weighed_centre_is_found_from_two_orientations_and_flagged_from_one():
    """tau = (c - o) x f at two orientations turned by gamma fixes c; one orientation leaves c's
    component along the weight free, which the smallest singular value shows (~W sin(gamma/2) sqrt 2);
    a torque offset in one frame is left unexplained."""
    from motion.rotation import axis_angle
    from place_skill.contact_point import weighed_centre

    rng = np.random.default_rng(3)
    c, o, W = np.array([0.01, -0.004, -0.08]), np.array([0.0, 0.0, 0.12]), 2.9
    for gamma in (0.05, 0.3, 1.0):
        frames = []
        for g in (0.0, gamma):
            f = axis_angle(np.array([0.0, 1.0, 0.0]), g).T @ np.array([0.0, 0.0, W])
            frames.append((f, np.cross(c - o, f), o))
        got, s, left = weighed_centre(frames)
        assert np.allclose(got, c, atol=1e-9) and s == pytest.approx(W * np.sin(gamma / 2) * np.sqrt(2), rel=1e-6)
        assert left < 1e-12
        frames[1] = (frames[1][0], frames[1][1] + 0.1, o)  # a torque offset of 0.1 N m per axis in one frame
        assert weighed_centre(frames)[2] > 0.02  # no centre of mass explains it
    f = np.array([0.0, 0.0, W])
    got, s, _ = weighed_centre([(f, np.cross(c - o, f) + 1e-4 * rng.standard_normal(3), o)])
    assert s < 1e-9 and abs(got[0] - c[0]) < 1e-3  # the horizontal part is there, the height is not
    with pytest.raises(ValueError):
        weighed_centre([])


class _PropsTheObject(FakeRobot):
    """After the last opening (the re-touch's), a finger props the standing object: the wrist reads
    ``push`` N of load along ``along_G`` until G has moved ``clears_after`` m horizontally from where
    it opened (None: the object follows the finger, it never clears)."""

    def __init__(self, push: float, clears_after: float | None, along_G=(0.0, 1.0, 0.0), widens: float = 0.03, **kw):
        super().__init__(**kw)
        self.push, self.clears_after, self.along_G = push, clears_after, np.asarray(along_G, dtype=float)
        self.opens, self.p_open, self.widens = 0, None, widens

    def gripper_opening(self):
        return self.opening + (self.widens if self.gripper_is_open() else 0.0)  # the open fingers clear it by widens / 2

    def open_gripper(self):
        super().open_gripper()
        self.opens += 1
        self.p_open = self.kinematics.tcp_pose(self.q)[:3, 3].copy()

    def sideways(self) -> float:
        d = self.kinematics.tcp_pose(self.q)[:3, 3] - self.p_open
        return float(np.hypot(d[0], d[1]))

    def wrench(self):
        w = super().wrench()
        propped = self.opens >= 2 and self.gripper_is_open() and (self.clears_after is None or self.sideways() < self.clears_after)
        if w is not None and propped:
            w = w + np.concatenate([self.push * self.along_G, np.zeros(3)])
        return w


@pytest.mark.parametrize("push, clears_after, along_G, widens, outcome", [
    (0.32, 0.004, (0.0, 1.0, 0.0), 0.03, "placed"),
    (0.32, 0.008, (0.0, 1.0, 0.0), 0.018, "too close"),  # clearance 9 mm: a 6 mm step cannot clear an 8 mm prop
    (0.32, 0.004, (0.0, 1.0, 0.0), 0.012, "no room"),  # clearance 6 mm: 3 mm would be left, too short to step
    (0.32, None, (0.0, 1.0, 0.0), 0.03, "follows"),
    (0.32, 0.004, None, 0.03, "on top"),
    (0.60, 0.004, (0.0, 1.0, 0.0), 0.03, "tipping"),
])
def test_a_finger_propping_the_standing_object_is_stepped_off_before_the_retreat(push, clears_after, along_G, widens, outcome):
    """Probed Cheez-Its 11, 14, 16 and 19 (docs/safety.md) stood but leaned on an open finger with
    0.35-0.51 N, and the retreat's clear-check failed them (``gripper_not_clear``). Now G steps
    sideways, away from the push, until it fades (at most SIDESTEP_MAX) and then retreats; an
    object that follows the finger (falling) or a push that is not sideways stops the arm with
    ``gripper_not_clear``, never a SUCCESS; a push above the staying limit (a third of W; the fake
    object weighs 1 N, so 0.32 N props it and 0.6 N tips it) ``object_dropped``."""
    from place_skill.behaviours.step_clear import SIDESTEP_MARGIN, SIDESTEP_MAX

    robot = _PropsTheObject(push, clears_after, widens=widens, theta=0.5, contact_height=CONTACT, force_noise=0.002)
    if along_G is None:  # the push is along the table normal: a finger resting on the object's top
        robot.along_G = robot.kinematics.tcp_pose(robot.q)[:3, :3].T @ np.array([0.0, 0.0, -1.0])
    root = build(robot)
    status = tick_until_done(root, robot)
    if outcome == "placed":
        assert status is Status.SUCCESS, error()
        assert clears_after - 1e-4 <= robot.sideways() <= SIDESTEP_MAX + 0.002
        assert float(robot.kinematics.tcp_pose(robot.q)[2, 3]) - robot.p_open[2] > 0.09  # then the whole retreat
        return
    assert status is Status.FAILURE
    e = error()
    if outcome == "tipping":
        assert e.code.value == "object_dropped" and "tipping" in e.message, e
    else:
        assert e.code.value == "gripper_not_clear" and e.phase == "release", e
        why = {"follows": "after stepping", "too close": "after stepping", "no room": "too little"}.get(outcome, "not sideways")
        assert why in e.message, e
    assert not result().success and robot.state is not MotionState.RUNNING and robot.traj is None
    step = {"follows": SIDESTEP_MAX, "too close": widens / 2 - SIDESTEP_MARGIN}.get(outcome, 0.0)
    assert robot.sideways() <= step + 0.001  # stepped no further


def test_a_sideways_step_that_cannot_be_planned_stops_with_its_motion_code(monkeypatch):
    """The finger props the object and no sideways line can be planned from here (IK): the phase
    fails with the planner's code before any step or retreat, the arm stopped, never a SUCCESS."""
    import place_skill.behaviours.step_clear as step_clear
    from motion.errors import IKNotConvergedError

    def unreachable(*a, **kw):
        raise IKNotConvergedError("cartesian line: waypoint 1/4 out of reach", 0.01)

    monkeypatch.setattr(step_clear, "cartesian_line", unreachable)
    robot = _PropsTheObject(0.32, 0.004, theta=0.5, contact_height=CONTACT, force_noise=0.002)
    assert tick_until_done(build(robot), robot) is Status.FAILURE
    e = error()
    assert e.phase == "release" and e.code.value == "ik_failed" and "sideways step" in e.message, e
    assert not result().success and robot.state is not MotionState.RUNNING and robot.traj is None
    assert robot.sideways() < 1e-3  # stepped nowhere
    assert float(robot.kinematics.tcp_pose(robot.q)[2, 3]) - robot.p_open[2] < 0.005  # and did not retreat
