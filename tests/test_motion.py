"""Motion room: corrective rotation, IK, kept-in-place path, TOPP-RA timing, descent, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motion import ik
from motion.alignment import AlignmentOptions, check_object_below_wrist, plan_alignment, tcp_drift
from motion.descent import cartesian_line, descent_plan, retreat_plan
from motion.errors import (
    IKNotConvergedError,
    InfeasibleTargetError,
    LimitsViolatedError,
    ParameterisationError,
    PlanningCancelled,
)
from motion.rotation import (
    Z,
    angular_error,
    axis_angle,
    corrective_rotation,
    cross3,
    is_rotation,
    normal_error,
    rotation_angle,
    rotation_to_axis_angle,
)
from motion.trajectory import JointTrajectory, time_parameterise

unit = st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)
angle = st.floats(-np.pi, np.pi)


def _R(axis, a):
    return axis_angle(np.asarray(axis), a)


@settings(max_examples=300, deadline=None)
@given(unit, unit, angle)
def test_corrective_rotation_aligns_placing_normal_with_table_normal(zp, ax, a):
    R_WG = _R(ax, a)
    R = corrective_rotation(np.asarray(zp), R_WG)
    assert is_rotation(R)
    zp = np.asarray(zp) / np.linalg.norm(zp)
    assert np.allclose(R_WG @ R @ zp, Z, atol=1e-9)
    # the paper's angle: arccos(z_p^G . z_s^G)
    _, ang = rotation_to_axis_angle(R)
    assert ang == pytest.approx(np.arccos(np.clip(zp @ (R_WG.T @ Z), -1, 1)), abs=1e-6)


def test_the_scalar_cross_product_and_rotation_angle_equal_numpys_bit_for_bit():
    """The tick's cheap forms (verify's pivot reads them every frame) against np.cross and the
    axis-angle's own angle, including angles at 0 and pi and matrices off SO(3) by rounding."""
    rng = np.random.default_rng(0)
    for i in range(3000):
        a, b = rng.standard_normal(3) * 10.0 ** rng.integers(-6, 4), rng.standard_normal(3)
        assert np.cross(a, b).tobytes() == cross3(a, b).tobytes()
        t = (0.0, 1e-10, 1e-8, np.pi, np.pi - 1e-7)[i % 5] if i % 3 == 0 else rng.uniform(0, np.pi)
        R = axis_angle(rng.standard_normal(3), t) + (rng.standard_normal((3, 3)) * 1e-9 if i % 7 == 0 else 0.0)
        angle = rotation_to_axis_angle(R)[1]
        assert rotation_angle(R) == angle and rotation_angle(R.T) == rotation_to_axis_angle(R.T)[1]
        ref = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))  # the formula before
        assert angle == (0.0 if ref < 1e-9 else ref)


@settings(max_examples=100, deadline=None)
@given(unit, angle, angle)
def test_correction_is_invariant_to_the_gripper_yaw_in_world(zp, a, yaw):
    """Turning the whole gripper about z_W changes nothing about the needed correction."""
    R_WG = _R([1, 0.3, 0.2], a)
    R1 = corrective_rotation(np.asarray(zp), R_WG)
    R2 = corrective_rotation(np.asarray(zp), _R([0, 0, 1], yaw) @ R_WG)
    assert np.allclose(R1, R2, atol=1e-8)


def test_the_error_metric_is_the_angle_between_the_normals_in_the_world():
    R_WG = axis_angle([0.0, 0.0, 1.0], 0.7)  # yaw of G in W: does not change the angle to z_W
    R_GO = axis_angle([1.0, 0.0, 0.0], 0.3)
    assert angular_error(R_WG, R_GO, Z) == pytest.approx(0.3, abs=1e-12)
    assert normal_error(R_WG, R_GO @ Z, 2.5 * Z) == pytest.approx(0.3, abs=1e-12)  # z_gt normalised
    assert normal_error(R_WG, -Z, Z) == pytest.approx(np.pi, abs=1e-6)
    with pytest.raises(ValueError):
        normal_error(R_WG, Z, np.zeros(3))


def test_parallel_and_antiparallel_cases():
    R_WG = _R([0, 1, 0], 0.7)
    up = R_WG.T @ Z
    assert np.allclose(corrective_rotation(up, R_WG), np.eye(3))
    assert np.allclose(corrective_rotation(up * (1 + 1e-15), R_WG), np.eye(3))
    R = corrective_rotation(-up, R_WG)
    assert is_rotation(R) and np.allclose(R_WG @ R @ -up, Z, atol=1e-9)
    with pytest.raises(ValueError):
        corrective_rotation(np.zeros(3), R_WG)
    with pytest.raises(ValueError):
        corrective_rotation(np.array([np.nan, 0, 1]), R_WG)


def _random_targets(model, q, n, rng):
    """z_p^G that need a random 0-80 deg correction from the gripper's current orientation."""
    R_WG = model.tcp_pose(q)[:3, :3]
    out = []
    while len(out) < n:
        zp = _R(rng.normal(size=3), np.radians(rng.uniform(0, 80))) @ (R_WG.T @ Z)
        try:
            check_object_below_wrist(R_WG @ corrective_rotation(zp, R_WG))
        except InfeasibleTargetError:
            continue
        out.append(zp)
    return out


def test_ik_reaches_feasible_corrections_and_respects_limits(model, arm_poses, rng):
    q = np.array(arm_poses[0].q)
    targets = _random_targets(model, q, 60, rng)
    ok, drifts = 0, []
    for zp in targets:
        try:
            plan = plan_alignment(model, q, zp)
        except IKNotConvergedError:
            continue
        ok += 1
        assert model.limits.within(plan.q_goal)
        assert model.limits.within(plan.trajectory.positions.min(0)) and model.limits.within(plan.trajectory.positions.max(0))
        R_goal = model.tcp_pose(plan.q_goal)[:3, :3]
        assert np.allclose(R_goal @ zp, Z, atol=2e-3)
        if plan.path_kind == "kept_in_place":
            drifts.append(tcp_drift(model, plan.trajectory))
    assert ok / len(targets) >= 0.95
    assert len(drifts) >= 0.95 * ok  # the straight joint-line fallback is rare
    assert max(drifts) < 0.005


def test_chosen_solution_is_closest_among_converged(model, arm_poses):
    q = np.array(arm_poses[2].q)
    T = model.tcp_pose(q)
    R_t = T[:3, :3] @ _R([1, 0, 0], 0.5)
    seeds = ik.default_seeds(model, q, 20)
    res = ik.solve_multi_seed(model, q, R_t, T[:3, 3], seeds)
    span = model.limits.upper - model.limits.lower
    d = [np.linalg.norm((r.q - q) / span) for r in res.converged]
    assert np.linalg.norm((res.best.q - q) / span) == pytest.approx(min(d))
    assert len(res.converged) >= 2


def test_a_withdrawn_plan_stops_at_its_next_ik_iteration_and_an_unwithdrawn_one_is_unchanged(model, arm_poses):
    """A planning twin's ``cancelled`` flag is polled once per IK iteration (the planning thread is
    then free within ~1 ms instead of finishing a plan nobody waits for)."""
    q = np.array(arm_poses[2].q)
    T = model.tcp_pose(q)
    R_t, seeds = T[:3, :3] @ _R([1, 0, 0], 0.5), ik.default_seeds(model, q, 20)
    polls = []

    def after(n):
        return lambda: polls.append(1) or len(polls) > n

    with pytest.raises(PlanningCancelled):
        ik.solve_multi_seed(model.with_own_data(after(3)), q, R_t, T[:3, 3], seeds)
    assert len(polls) == 4  # iterations 0-2 ran, the 4th poll stopped it
    polls.clear()
    kept = ik.solve_multi_seed(model.with_own_data(after(10**6)), q, R_t, T[:3, 3], seeds)
    plain = ik.solve_multi_seed(model, q, R_t, T[:3, 3], seeds)
    assert np.array_equal(kept.best.q, plain.best.q) and len(polls) > plain.best.iterations
    assert model.cancelled is None  # the twin's flag is its own
    with pytest.raises(PlanningCancelled):
        plan_alignment(model.with_own_data(lambda: True), q, _R([1, 0, 0], 0.3) @ T[:3, :3].T @ Z)


def test_straight_joint_path_option_drifts_more(model, arm_poses, rng):
    q = np.array(arm_poses[0].q)
    zp = _random_targets(model, q, 1, rng)[0]
    line = plan_alignment(model, q, zp, AlignmentOptions(path="joint_line"))
    kept = plan_alignment(model, q, zp)
    assert line.path_kind == "joint_line" and kept.path_kind == "kept_in_place"
    assert tcp_drift(model, kept.trajectory) < 0.005
    assert tcp_drift(model, line.trajectory) >= tcp_drift(model, kept.trajectory)


def test_toppra_trajectory_respects_every_limit(model, arm_poses, rng):
    q = np.array(arm_poses[1].q)
    wps = np.array([q + rng.uniform(-0.3, 0.3, 8) * np.r_[0, np.ones(7)] for _ in range(5)])
    wps = np.clip(wps, model.limits.lower + 0.05, model.limits.upper - 0.05)
    lim = model.limits.scaled(0.5)
    traj = time_parameterise(wps, lim, dt=0.001)
    assert np.all(np.abs(traj.velocities) <= lim.velocity + 1e-9)
    assert np.all(np.abs(traj.accelerations) <= lim.acceleration + 1e-9)
    assert np.allclose(traj.positions[0], wps[0]) and np.allclose(traj.positions[-1], wps[-1], atol=1e-6)
    assert np.allclose(np.diff(traj.times), traj.times[1] - traj.times[0])


def test_error_paths_raise_their_exceptions(model, arm_poses, monkeypatch):
    q = np.array(arm_poses[0].q)
    R_WG = model.tcp_pose(q)[:3, :3]
    # placing normal pointing out of the fingertips: the object would end above the wrist
    with pytest.raises(InfeasibleTargetError, match="above horizontal"):
        plan_alignment(model, q, R_WG.T @ -Z * -1 if False else np.array([0.0, 0.0, 1.0]))
    # a position far out of reach
    with pytest.raises(IKNotConvergedError) as e:
        ik.solve_multi_seed(model, q, R_WG, np.array([3.0, 0, 1]), ik.default_seeds(model, q, 5))
    assert e.value.best_error > 1.0
    import toppra.algorithm

    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_trajectory", lambda self, a, b: None)
    with pytest.raises(ParameterisationError):
        time_parameterise(np.array([q, q + 0.1]), model.limits)
    bad = JointTrajectory(model.joint_names, np.array([0.0, 1.0]), np.array([q, q]), np.array([q * 0, q * 0 + 10]), np.zeros((2, 8)))
    with pytest.raises(LimitsViolatedError, match="velocity limit of torso_lift_joint"):
        bad.check_limits(model.limits)
    with pytest.raises(ValueError):
        time_parameterise(np.array([q, q * np.nan]), model.limits)


def test_descent_and_retreat_plans(model, arm_poses):
    q = np.array(arm_poses[0].q)
    d = descent_plan(model, q, 0.2, 0.05)
    assert d.positions[-1, 0] == pytest.approx(q[0] - 0.2)
    assert np.abs(d.velocities[:, 0]).max() == pytest.approx(0.05, rel=1e-3)
    assert np.allclose(d.positions[:, 1:], q[1:])
    d2 = descent_plan(model, q, 1.0, 0.05)
    assert d2.positions[-1, 0] == pytest.approx(0.0)  # clipped at the torso's lower limit
    r = retreat_plan(model, d.positions[-1], 0.1, 0.05)
    assert r.positions[-1, 0] == pytest.approx(q[0] - 0.1)
    with pytest.raises(ValueError, match="the joint's limit"):
        descent_plan(model, q, 0.1, 0.5)
    with pytest.raises(ValueError, match="positive"):
        descent_plan(model, q, 0.0, 0.05)


def test_cartesian_line_keeps_orientation_and_speed(model, arm_poses):
    q = np.array(arm_poses[0].q)
    T0 = model.tcp_pose(q)
    traj = cartesian_line(model, q, np.array([0.0, 0.0, -1.0]), 0.08, 0.05)
    T1 = model.tcp_pose(traj.positions[-1])
    assert np.allclose(T1[:3, 3], T0[:3, 3] - [0, 0, 0.08], atol=2e-3)
    assert np.allclose(T1[:3, :3], T0[:3, :3], atol=3e-3)
    assert np.allclose(traj.positions[:, 0], q[0])  # lift locked
    tcp = np.array([model.tcp_pose(p)[:3, 3] for p in traj.positions[::20]])
    speed = np.linalg.norm(np.diff(tcp, axis=0), axis=1) / (traj.times[20] - traj.times[0])
    assert speed.max() <= 0.05 * 1.15  # the TCP keeps (about) the commanded speed


def test_an_arm_descent_ends_where_the_arm_stops_reaching_and_a_retreat_does_not():
    from motion.errors import IKNotConvergedError
    from place_skill.robot_profile import load_robot_profile

    panda = load_robot_profile("panda").kinematics()
    q = np.array(load_robot_profile("panda").scenario.nominal_seed)
    z0 = panda.tcp_pose(q)[2, 3]
    d = descent_plan(panda, q, 2.0, 0.05)  # 2 m down is out of any arm's reach
    z1 = panda.tcp_pose(d.positions[-1])[2, 3]
    assert 0.05 < z0 - z1 < 2.0
    with pytest.raises(IKNotConvergedError):
        retreat_plan(panda, q, 2.0, 0.05)


def test_an_arm_descent_stops_before_a_jump_to_another_arm_branch():
    """Measured on a Panda evaluation trial: 1 cm further down the IK converged only on another
    branch (joint 1 moved 0.55 rad), and the spline through that waypoint broke joint 6's limit."""
    from motion.descent import MAX_JOINT_STEP, line_waypoints
    from place_skill.robot_profile import load_robot_profile

    panda = load_robot_profile("panda").kinematics()
    q = np.array([0.1172, -0.0305, -0.117, -2.709, -0.4296, 3.5929, -2.1187])
    wps = line_waypoints(panda, q, np.array([0.0, 0.0, -1.0]), 0.10, partial=True)
    assert 2 <= len(wps) - 1 < 10 and np.abs(np.diff(wps, axis=0)).max() <= MAX_JOINT_STEP
    descent_plan(panda, q, 0.10, 0.05).check_limits(panda.limits)  # the line ends in reach, within limits
    with pytest.raises(IKNotConvergedError, match="another arm branch|did not converge"):
        line_waypoints(panda, wps[-1], np.array([0.0, 0.0, -1.0]), 0.02)


def test_on_an_arm_the_alignment_prefers_a_posture_from_which_the_descent_reaches():
    from motion.descent import DOWN, line_reach
    from place_skill.robot_profile import load_robot_profile
    from sim_harness.scenario import evaluation_arm_poses

    profile = load_robot_profile("panda")
    panda = profile.kinematics()
    poses = [np.array(p.q) for p in evaluation_arm_poses(profile)]
    rng = np.random.default_rng(3)
    reach, better, worse, n = 0.2, 0, 0, 0
    while n < 12:
        q = poses[n % len(poses)]
        R_WG = panda.tcp_pose(q)[:3, :3]
        zp = axis_angle(rng.normal(size=3), np.radians(rng.uniform(0, 80))) @ (R_WG.T @ Z)
        try:
            plain = plan_alignment(panda, q, zp)
        except (IKNotConvergedError, InfeasibleTargetError):
            continue
        n += 1
        pref = plan_alignment(panda, q, zp, AlignmentOptions(descent_reach=reach))
        assert np.allclose(panda.tcp_pose(pref.q_goal)[:3, :3] @ zp, Z, atol=2e-3)  # still upright
        a, b = line_reach(panda, plain.q_goal, DOWN, reach), line_reach(panda, pref.q_goal, DOWN, reach)
        better += b > a + 1e-9
        worse += b < a - 0.04  # the planner checks at 4 cm steps
    assert better >= 1 and worse == 0


def test_a_goal_whose_timing_breaks_a_limit_gives_way_to_the_next(model, arm_poses, monkeypatch):
    import motion.alignment as al

    q = np.array(arm_poses[0].q)
    zp = axis_angle([1.0, 0.0, 0.0], 0.4) @ (model.tcp_pose(q)[:3, :3].T @ Z)
    real, calls = al.time_parameterise, []

    def first_fails(wps, limits, dt=0.001):
        calls.append(np.asarray(wps)[-1])
        if len(calls) == 1:
            raise LimitsViolatedError("trajectory exceeds the position limit of a joint (spline overshoot)")
        return real(wps, limits, dt=dt)

    monkeypatch.setattr(al, "time_parameterise", first_fails)
    plan = plan_alignment(model, q, zp)
    assert len(calls) == 2 and np.allclose(model.tcp_pose(plan.q_goal)[:3, :3] @ zp, Z, atol=2e-3)
    monkeypatch.setattr(al, "time_parameterise", lambda *a, **k: (_ for _ in ()).throw(LimitsViolatedError("always")))
    with pytest.raises(LimitsViolatedError, match="always"):
        plan_alignment(model, q, zp)


def test_a_short_pivot_that_toppra_rejects_on_the_spline_is_timed_along_its_chord(model):
    """A 2 deg corrective chunk recorded in an evaluation (cylinder, perturbed 0.3 rad): the lift
    moves 7e-5 then 2e-5 m and TOPP-RA found no parameterisation of the spline through the three
    waypoints; the chord between the ends is timed and ends on the pivot pose."""
    from motion.pivot import pivot_path, pivot_pose

    m = model
    q = np.array([0.23079395507868858, 0.22390172387459814, 0.3931023748971041, -1.4190634274147311,
                  1.5765823633044247, 1.0246386499451552, -1.2243677043155994, 0.23707100648881274])
    P = np.array([0.559540385346795, -0.2054602764850987, 0.7587558961829663])
    axis = np.array([0.9775261859161934, -0.21081403143087882, 0.0])
    angle = np.radians(2.0)
    rise = 9.156293685959423e-05
    traj = pivot_path(m, q, P, axis, angle, 0.1, step=angle / 2, min_angle=angle / 2, rise=rise)
    T_end, T_goal = m.tcp_pose(traj.positions[-1]), pivot_pose(m.tcp_pose(q), P, axis, angle)
    T_goal[2, 3] += rise
    assert np.linalg.norm(T_end[:3, 3] - T_goal[:3, 3]) < 1e-3
    assert np.linalg.norm(T_end[:3, :3] - T_goal[:3, :3]) < 2e-3
    assert angle / 0.1 <= traj.duration < 3 * angle / 0.1


def test_a_pivot_starting_at_the_planners_joint_margins_can_still_turn(model):
    """A 2 deg chunk recorded in an evaluation (cylinder, perturbed 0.3 rad): the alignment left the
    lift and arm 6 at the IK's 0.02 limit margin and the first waypoint was out of reach."""
    from motion.pivot import pivot_path

    m = model
    q = np.array([0.3299999927472218, 1.1636726654141438, 0.5690456547790348, -0.2581691231198688,
                  1.2195702555367416, 1.2938035300975568, -1.393717685500726, -1.587924770389824])
    P = np.array([0.6205298912550392, -0.1498428969727471, 0.759819427941674])
    axis = np.array([0.08568272045888259, 0.9963224736071976, 0.0])
    angle = np.radians(2.0)
    traj = pivot_path(m, q, P, axis, angle, 0.1, step=angle / 2, min_angle=angle / 2, rise=-8.845548376018106e-05)
    lim = m.limits
    assert np.all(traj.positions >= lim.lower) and np.all(traj.positions <= lim.upper)
    assert traj.duration >= angle / 0.1


def test_the_hand_is_the_grippers_collision_boxes_in_G(model, tmp_path):
    """Palm (30 mm thick, its face 120 mm behind G) and the 80 x 80 mm fingers around G; a turn of
    G about a point below it lowers the side that goes down (pivot_pose, lowest_point)."""
    from motion.hand_geometry import HandShapeError, collision_box_corners, lowest_point
    from motion.pivot import pivot_pose

    pts = model.hand_points
    assert pts.shape == (24, 3)
    assert pts[:, 2].min() == pytest.approx(-0.15) and pts[:, 2].max() == pytest.approx(0.04)
    assert np.abs(pts[:, 0]).max() == pytest.approx(0.045)
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # approach axis z_G pointing down: the fingertips lowest
    T[2, 3] = 1.0
    assert lowest_point(T, pts) == pytest.approx(0.96)
    turned = pivot_pose(T, np.array([0.0, 0.0, 0.92]), np.array([0.0, 1.0, 0.0]), np.radians(30))
    assert lowest_point(turned, pts) < 0.96  # a fingertip corner swings down and out
    urdf = tmp_path / "r.urdf"
    urdf.write_text('<robot name="r"><link name="a"><collision><geometry><cylinder radius="0.1" length="0.2"/>'
                    '</geometry></collision></link><link name="b"/><link name="m"><collision><geometry>'
                    '<mesh filename="hand.stl"/></geometry></collision></link></robot>')
    cyl = collision_box_corners(urdf, ["a"])["a"]
    assert np.allclose(cyl.min(0), [-0.1, -0.1, -0.1]) and np.allclose(cyl.max(0), [0.1, 0.1, 0.1])
    with pytest.raises(HandShapeError, match="other than a box"):
        collision_box_corners(urdf, ["m"])
    with pytest.raises(HandShapeError, match="no collision geometry"):
        collision_box_corners(urdf, ["b"])
    with pytest.raises(ValueError, match="not found"):
        collision_box_corners(urdf, ["c"])


def test_poses_are_fresh_arrays_and_bad_configurations_raise(model, arm_poses):
    q = np.asarray(arm_poses[0].q, dtype=float)
    T, W = model.tcp_pose(q), model.wrist_pose(q)
    T[:] = 0.0
    W[:] = 0.0  # the caller owns them: changing one changes no later answer
    assert np.allclose(model.tcp_pose(q)[3], [0, 0, 0, 1]) and np.allclose(model.wrist_pose(q)[3], [0, 0, 0, 1])
    T1 = model.tcp_pose(q)
    model.tcp_pose(q + 0.1)  # another configuration does not move a pose already returned
    assert np.array_equal(T1, model.tcp_pose(q))
    for bad in (np.nan, np.inf):
        q_bad = q.copy()
        q_bad[-1] = bad
        with pytest.raises(ValueError, match="finite"):
            model.tcp_pose(q_bad)
    with pytest.raises(ValueError, match="finite"):
        model.tcp_pose(q[:-1])


def test_poses_equal_the_all_frames_forward_kinematics_bit_for_bit(model, rng):
    import pinocchio as pin

    for _ in range(200):
        q = rng.uniform(model.limits.lower, model.limits.upper)
        pin.framesForwardKinematics(model.model, model.data, q)
        T, W = model.data.oMf[model.tcp_id].homogeneous, model.data.oMf[model.wrist_id].homogeneous
        assert np.array_equal(model.tcp_pose(q), T) and np.array_equal(model.wrist_pose(q), W)


def test_a_trajectorys_position_is_its_samples_q(model, arm_poses, rng):
    q = np.array(arm_poses[1].q)
    wps = np.clip([q, q + 0.2 * np.r_[0, np.ones(7)]], model.limits.lower, model.limits.upper)
    traj = time_parameterise(wps, model.limits.scaled(0.5), dt=0.01)
    for t in [-1.0, 0.0, *rng.uniform(0, traj.duration, 50), traj.duration, traj.duration + 1]:
        q_t, qd_t = traj.sample(t)
        assert np.array_equal(traj.position(t), q_t)
    assert np.array_equal(traj.sample(traj.duration + 1)[1], np.zeros(8))
    assert np.array_equal(traj.sample(-1.0)[1], traj.velocities[0])


def test_a_twin_with_its_own_data_plans_alike_and_leaves_the_models_data_alone(model, arm_poses):
    """Plans run on the executor's thread with such a twin while the tick thread computes poses."""
    from motion.descent import descent_plan

    q0, q1 = np.asarray(arm_poses[0].q, dtype=float), np.asarray(arm_poses[1].q, dtype=float)
    twin = model.with_own_data()
    assert twin.data is not model.data and twin.model is model.model
    model.tcp_pose(q0)
    before = model.data.oMi[model.model.njoints - 1].homogeneous
    assert np.array_equal(twin.tcp_pose(q1), model.with_own_data().tcp_pose(q1))
    assert np.array_equal(model.data.oMi[model.model.njoints - 1].homogeneous, before)  # untouched by the twin
    a, b = descent_plan(twin, q1, 0.05, 0.03), descent_plan(model, q1, 0.05, 0.03)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.times, b.times)
