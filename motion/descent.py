"""Descent and retreat plans: a lift joint moves the object down/up (TIAGo's torso), or, for robots
without one, a Cartesian line along -z_W through IK followed by TOPP-RA."""

from __future__ import annotations

import numpy as np

from motion import ik
from motion.errors import IKNotConvergedError, LimitsViolatedError
from motion.kinematics import RobotModel
from motion.trajectory import JointTrajectory, paced, trapezoid

DOWN = np.array([0.0, 0.0, -1.0])


def lift_move(model: RobotModel, q_current: np.ndarray, delta: float, speed: float, dt: float = 0.001) -> JointTrajectory:
    """Move only the lift joint by ``delta`` (m, negative = down) at ``speed`` m/s, clipped to its
    travel. Raises ValueError without a lift joint or when the speed exceeds its velocity limit."""
    j = model.lift_index
    if j is None:
        raise ValueError("this robot has no lift joint: use a Cartesian move")
    lim = model.limits
    if not (0.0 < speed <= lim.velocity[j]):
        raise ValueError(f"lift speed {speed} m/s must lie in (0, {lim.velocity[j]}] (the joint's limit)")
    q0 = np.asarray(q_current, dtype=float)
    q1 = q0.copy()
    q1[j] = float(np.clip(q0[j] + delta, lim.lower[j], lim.upper[j]))
    return trapezoid(lim.names, q0, q1, speed, float(lim.acceleration[j]), dt)


def vertical_move(model: RobotModel, q_current: np.ndarray, delta: float, speed: float, dt: float = 0.001,
                  partial: bool = False) -> JointTrajectory:
    """G up (delta > 0) or down by |delta| m at ``speed`` m/s: the lift joint where there is one,
    else a Cartesian line keeping the orientation (``partial``: as far as the arm reaches)."""
    if model.lift_index is not None:
        return lift_move(model, q_current, delta, speed, dt)
    return cartesian_line(model, q_current, -DOWN if delta > 0 else DOWN, abs(delta), speed, dt=dt, partial=partial)


def descent_plan(model: RobotModel, q_current: np.ndarray, max_travel: float, speed: float, dt: float = 0.001) -> JointTrajectory:
    """Descent of at most ``max_travel`` m: less if the lift joint reaches its lower limit or, on an
    arm, where the next Cartesian waypoint is out of reach (the table is found before, or the
    descent ends in ``no_table_contact``)."""
    if max_travel <= 0:
        raise ValueError("max_travel must be positive")
    return vertical_move(model, q_current, -max_travel, speed, dt, partial=True)


def retreat_plan(model: RobotModel, q_current: np.ndarray, distance: float, speed: float, dt: float = 0.001) -> JointTrajectory:
    """G up by ``distance`` m after release."""
    if distance < 0:
        raise ValueError("retreat distance must be non-negative")
    return vertical_move(model, q_current, distance, speed, dt)


MAX_JOINT_STEP = 0.25  # rad (or m) any joint may move between two Cartesian waypoints up to JUMP_STEP_LENGTH apart
JUMP_STEP_LENGTH = 0.01  # m; longer waypoint steps allow MAX_JOINT_STEP in proportion
JUMP_RATIO = 3.0  # ... unless the previous step moved at least 1/JUMP_RATIO of it (a smooth speed-up near a singularity)


def _segments(distance: float, step: float) -> int:
    """Number of waypoint steps of a Cartesian line of ``distance`` m at most ``step`` m apart (>= 2)."""
    return max(2, int(np.ceil(distance / step)))


def line_waypoints(
    model: RobotModel,
    q_current: np.ndarray,
    direction_W: np.ndarray,
    distance: float,
    step: float = 0.01,
    lock_lift: bool = True,
    partial: bool = False,
) -> np.ndarray:
    """IK waypoints (M, nq) moving G along ``direction_W`` by ``distance`` m every ``step`` m with its
    orientation kept. A waypoint counts as out of reach when its IK does not converge or when it
    jumps to another branch of the arm's self-motion (a joint moving more than ``MAX_JOINT_STEP``
    between waypoints up to ``JUMP_STEP_LENGTH`` apart and more than ``JUMP_RATIO`` times the previous step's
    largest change: between such waypoints the TCP would leave the line; near a singularity the
    joints speed up smoothly, which is no jump). Raises
    IKNotConvergedError for an unreachable waypoint (``partial``: only for the first one; otherwise
    the line ends at the last reachable waypoint)."""
    q = np.asarray(q_current, dtype=float)
    if distance <= 0:
        raise ValueError("distance must be positive")
    T0 = model.tcp_pose(q)
    u = np.asarray(direction_W, dtype=float)
    u = u / np.linalg.norm(u)
    n = _segments(distance, step)
    max_jump = MAX_JOINT_STEP * max(1.0, (distance / n) / JUMP_STEP_LENGTH)
    wps = [q]
    locked = (model.lift_index,) if lock_lift and model.lift_index is not None else ()
    opts = ik.IKOptions(locked=locked)
    for k in range(1, n + 1):
        p = T0[:3, 3] + u * (distance * k / n)
        r = ik.solve(model, wps[-1], T0[:3, :3], p, wps[-1], opts)
        jump = float(np.abs(r.q - wps[-1]).max())
        before = float(np.abs(wps[-1] - wps[-2]).max()) if len(wps) > 1 else 0.0
        if not r.converged(opts) or (jump > max_jump and jump > JUMP_RATIO * before):
            if partial and k > 1:
                break
            why = "did not converge" if not r.converged(opts) else f"jumps {jump:.2f} rad to another arm branch"
            raise IKNotConvergedError(f"Cartesian line: waypoint {k}/{n} {why}", r.error)
        wps.append(r.q)
    return np.array(wps)


def line_reach(model: RobotModel, q_current: np.ndarray, direction_W: np.ndarray, distance: float, step: float = 0.01) -> float:
    """How far (m, at most ``distance``) G can move along ``direction_W`` from ``q_current`` on a
    straight line with its orientation kept (0 when not even the first waypoint is reachable)."""
    try:
        wps = line_waypoints(model, q_current, direction_W, distance, step, partial=True)
    except IKNotConvergedError:
        return 0.0
    return distance * (len(wps) - 1) / _segments(distance, step)


def cartesian_line(
    model: RobotModel,
    q_current: np.ndarray,
    direction_W: np.ndarray,
    distance: float,
    speed: float,
    step: float = 0.01,
    dt: float = 0.001,
    lock_lift: bool = True,
    partial: bool = False,
) -> JointTrajectory:
    """Move G along ``direction_W`` by ``distance`` m keeping its orientation (waypoints:
    :func:`line_waypoints`), timed by TOPP-RA with the velocity limit chosen so the TCP speed stays
    <= speed. Raises IKNotConvergedError as :func:`line_waypoints` does. A ``partial`` line whose
    timing breaks a joint limit (the spline through a near-singular stretch overshoots) ends before
    its largest joint step instead; a full line raises LimitsViolatedError."""
    wps = line_waypoints(model, q_current, direction_W, distance, step, lock_lift, partial)
    seg = distance / _segments(distance, step)
    while True:
        try:
            return paced(wps, model.limits, seg, speed, dt)
        except LimitsViolatedError:
            if not partial or len(wps) <= 2:
                raise
            k = int(np.argmax(np.abs(np.diff(wps, axis=0)).max(axis=1)))  # the step wps[k] -> wps[k + 1]
            wps = wps[: max(k + 1, 2)]
