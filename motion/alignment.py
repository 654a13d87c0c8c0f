"""Planning the corrective alignment: feasibility, 20-seed IK, kept-in-place path, TOPP-RA.

The TCP G must stay (within millimetres) where it is while the gripper turns: the paper's straight
joint-space line swings the object by ~3 cm median / ~19 cm p95 on this TIAGo, so the default path
runs IK along the geodesic orientation interpolation, each waypoint seeded by the previous one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from motion import ik
from motion.descent import DOWN, line_reach
from motion.errors import (
    IKNotConvergedError,
    InfeasibleTargetError,
    LimitsViolatedError,
    MotionError,
    ParameterisationError,
)
from motion.kinematics import RobotModel
from motion.rotation import Z, axis_angle, corrective_rotation, rotation_to_axis_angle, slerp
from motion.trajectory import JointTrajectory, time_parameterise

PathKind = Literal["kept_in_place", "joint_line"]


def check_object_below_wrist(R_WG_target: np.ndarray, min_drop: float = 0.0, tcp_distance: float = 0.2) -> None:
    """The paper's placing constraint: after reorientation G (where the object is held) must be
    lower than the wrist. With a rigid grasp G = wrist + d z_G, so the test is z_G . z_W <
    -min_drop / d: it depends on the target orientation alone. Raises InfeasibleTargetError."""
    elev = float(np.asarray(R_WG_target)[:, 2] @ Z)
    if elev * tcp_distance > -min_drop:
        raise InfeasibleTargetError(
            f"after alignment the gripper would point {np.degrees(np.arcsin(np.clip(elev, -1, 1))):.1f} deg"
            f" above horizontal, lifting the object above the wrist (needs {min_drop * 1000:.0f} mm below)"
        )


@dataclass(frozen=True)
class AlignmentOptions:
    """Planner settings. ``waypoint_step`` is the orientation step between path waypoints (rad)."""

    n_seeds: int = 20
    # A lift joint (TIAGo's torso) is the descent axis: moving it during the alignment eats descent
    # travel. Solutions with it locked are tried first; with ``lock_lift`` False it may then help
    # (it raises IK success markedly, see bench/bench_alignment.py). No effect without a lift joint.
    lock_lift: bool = False
    waypoint_step: float = np.radians(5.0)
    min_waypoints: int = 5
    path: PathKind = "kept_in_place"
    min_drop: float = 0.0  # m, how far G must be below the wrist after alignment
    # Placing upright leaves the yaw about the table normal free. If the paper's minimal rotation
    # (yaw offset 0) has no IK solution, these yaw offsets about z_W (rad) are tried, smallest
    # total gripper rotation first.
    # The paper's straight joint path swings the object by up to ~19 cm: used only when asked for
    # (path="joint_line") or, with this flag, when no kept-in-place path exists.
    joint_line_fallback: bool = False
    yaw_fallbacks: tuple[float, ...] = tuple(np.radians([30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180]))
    # On an arm without a lift joint the descent after the alignment is a Cartesian line whose reach
    # depends on the posture the IK picked: with ``descent_reach`` > 0 (m) the planner prefers a
    # goal from which a straight descent of that length is reachable, trying up to
    # ``reach_candidates`` goals (the best IK solution of each yaw; a second distinct solution per
    # yaw was measured not to help); if none reaches that far, the one reaching furthest. Robots with
    # a lift joint descend on it: not checked.
    descent_reach: float = 0.0
    reach_candidates: int = 6
    reach_step: float = 0.04  # m between the reach check's waypoints (the descent itself uses 1 cm)
    velocity_scale: float | None = None  # default: the model's (tiago_limits.yaml)
    acceleration_scale: float = 1.0
    dt: float = 0.001
    ik: ik.IKOptions = field(default_factory=ik.IKOptions)

    def ik_options(self, lift_index: int | None, lock_lift: bool | None = None) -> ik.IKOptions:
        if lift_index is None or not (self.lock_lift if lock_lift is None else lock_lift):
            return self.ik
        return replace(self.ik, locked=tuple(sorted({*self.ik.locked, lift_index})))


@dataclass(frozen=True)
class AlignmentPlan:
    R_GG: np.ndarray  # corrective rotation R^G_G'
    angle: float  # rad
    q_goal: np.ndarray
    waypoints: np.ndarray  # (M, nq)
    trajectory: JointTrajectory
    path_kind: PathKind
    converged_seeds: int


def _ik_chain(model: RobotModel, q0, R_from, R_to, p0, q_bias_end, steps: int, iko) -> np.ndarray:
    wps = [np.asarray(q0, dtype=float)]
    for k in range(1, steps + 1):
        s = k / steps
        bias = wps[-1] if q_bias_end is None else (1 - s) * wps[0] + s * q_bias_end
        r = ik.solve(model, wps[-1], slerp(R_from, R_to, s), p0, bias, iko)
        if not r.converged(iko):
            raise IKNotConvergedError(f"kept-in-place path: waypoint {k}/{steps} did not converge", r.error)
        wps.append(r.q)
    return np.array(wps)


def kept_in_place_path(
    model: RobotModel, q0: np.ndarray, R_target: np.ndarray, q_goal: np.ndarray, opts: AlignmentOptions,
    lock_lift: bool | None = None,
) -> np.ndarray:
    """Waypoints whose TCP stays at its start position while the orientation follows the geodesic
    from the start to ``R_target``. Tries, in order: a forward IK chain whose posture bias moves
    from q0 to ``q_goal``; a twice finer chain without bias; a chain run backwards from ``q_goal``
    (reversed; it ends exactly at the chosen solution but may start on another self-motion branch,
    so it is kept only if it starts within 0.05 rad of q0). Raises IKNotConvergedError."""
    T0 = model.tcp_pose(q0)
    R0, p0 = T0[:3, :3], T0[:3, 3]
    _, angle = rotation_to_axis_angle(R0.T @ R_target)
    m = max(opts.min_waypoints, int(np.ceil(angle / opts.waypoint_step)))
    iko = opts.ik_options(model.lift_index, lock_lift)
    errors = []
    for q_bias, steps in ((q_goal, m), (None, 2 * m)):
        try:
            return _ik_chain(model, q0, R0, R_target, p0, q_bias, steps, iko)
        except IKNotConvergedError as exc:
            errors.append(exc)
    try:
        back = _ik_chain(model, q_goal, R_target, R0, p0, np.asarray(q0, dtype=float), 2 * m, iko)[::-1]
        if np.abs(back[0] - q0).max() < 0.05:
            return np.vstack([q0, back[1:]])
    except IKNotConvergedError as exc:
        errors.append(exc)
    raise IKNotConvergedError("kept-in-place path not found (forward, fine and backward chains)", min(e.best_error for e in errors))


def plan_alignment(
    model: RobotModel,
    q_current: np.ndarray,
    z_p_G: np.ndarray,
    options: AlignmentOptions = AlignmentOptions(),
    placing_configurations: Sequence[np.ndarray] = (),
) -> AlignmentPlan:
    """Everything between an estimate and a trajectory: R^G_G' from the placing normal z_p^G,
    feasibility check, multi-seed IK (TCP kept in place), path, TOPP-RA timing.
    Raises InfeasibleTargetError, IKNotConvergedError, ParameterisationError, LimitsViolatedError.
    (Long: the paper's pipeline in its order, feasibility -> IK -> path -> TOPP-RA, one place to read it.)"""
    q_current = np.asarray(q_current, dtype=float)
    if not model.limits.within(q_current, tol=1e-6):
        raise LimitsViolatedError("current configuration is outside the joint limits")
    T = model.tcp_pose(q_current)
    R_WG, p = T[:3, :3], T[:3, 3]
    R_GG = corrective_rotation(z_p_G, R_WG)
    _, angle = rotation_to_axis_angle(R_GG)
    R_target = R_WG @ R_GG
    d = float(np.linalg.norm(p - model.wrist_pose(q_current)[:3, 3]))
    check_object_below_wrist(R_target, options.min_drop, d)
    seeds = ik.default_seeds(model, q_current, options.n_seeds, placing_configurations)

    def total_turn(yaw: float) -> float:
        return rotation_to_axis_angle(R_WG.T @ axis_angle(Z, yaw) @ R_target)[1]

    # the paper's minimal rotation first, then the other yaws by how far the gripper has to turn;
    # a goal counts only if its IK, a kept-in-place path to it and a timing within the limits exist
    kind: PathKind = options.path
    yaws = (0.0, *sorted(options.yaw_fallbacks, key=total_turn))
    lockings = (True,) if options.lock_lift else ((True, False) if model.lift_index is not None else (False,))
    check_reach = options.descent_reach > 0 and model.lift_index is None
    vs = model.velocity_scale if options.velocity_scale is None else options.velocity_scale
    limits = model.limits.scaled(vs, options.acceleration_scale)
    errors: list[MotionError] = []

    def goals():
        """(descent reach, waypoints, R_target, IK result) per goal, in the search order."""
        for locked, yaw in ((lk, y) for lk in lockings for y in yaws):
            R_try = axis_angle(Z, yaw) @ R_target
            try:
                multi = ik.solve_multi_seed(model, q_current, R_try, p, seeds, options.ik_options(model.lift_index, locked))
                if kind == "kept_in_place":
                    path = kept_in_place_path(model, q_current, R_try, multi.best.q, options, locked)
                else:
                    path = np.linspace(q_current, multi.best.q, 10)  # the paper's straight joint path
            except IKNotConvergedError as exc:
                errors.append(exc)
                continue
            reach = line_reach(model, path[-1], DOWN, options.descent_reach, options.reach_step) if check_reach else 0.0
            yield reach, path, R_try, multi

    def reaches(c) -> bool:
        return not check_reach or c[0] >= options.descent_reach - 1e-9

    search, found, pulled, exhausted = goals(), [], 0, False
    while True:
        # pull goals until one reaches far enough (or the preference's budget is spent)
        if not exhausted and (not found or (not any(map(reaches, found)) and pulled < options.reach_candidates)):
            c = next(search, None)
            exhausted = c is None
            if c is not None:
                found.append(c)
                pulled += 1
            continue
        if not found:
            break
        pick = next((c for c in found if reaches(c)), None) or max(found, key=lambda c: c[0])
        try:
            traj = time_parameterise(pick[1], limits, dt=options.dt)
        except (LimitsViolatedError, ParameterisationError) as exc:  # e.g. the spline overshoots a limit
            errors.append(exc)
            found.remove(pick)
            continue
        _, wps, R_try, multi = pick
        R_GG = R_WG.T @ R_try
        _, angle = rotation_to_axis_angle(R_GG)
        return AlignmentPlan(R_GG, angle, wps[-1], wps, traj, kind, len(multi.converged))
    if options.joint_line_fallback and kind == "kept_in_place":
        multi = ik.solve_multi_seed(model, q_current, R_target, p, seeds, options.ik_options(model.lift_index))
        wps = np.linspace(q_current, multi.best.q, 10)
        traj = time_parameterise(wps, limits, dt=options.dt)
        return AlignmentPlan(R_GG, angle, wps[-1], wps, traj, "joint_line", len(multi.converged))
    if timing := [e for e in errors if not isinstance(e, IKNotConvergedError)]:
        raise timing[0]
    raise IKNotConvergedError(
        f"no IK solution and kept-in-place path for the corrective rotation ({np.degrees(angle):.0f} deg)"
        " at any yaw about the table normal",
        min(e.best_error for e in errors),
    )


def tcp_drift(model: RobotModel, trajectory: JointTrajectory, stride: int = 10) -> float:
    """Largest distance (m) of the TCP from its start position along a trajectory."""
    p0 = model.tcp_pose(trajectory.positions[0])[:3, 3]
    return max(
        float(np.linalg.norm(model.tcp_pose(q)[:3, 3] - p0)) for q in trajectory.positions[::stride]
    )
