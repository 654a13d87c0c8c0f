"""Pivoting the held object about a point on the table: the motion that lays a face flat.

When the object touches the table with an edge at P, rotating G about the horizontal line through
P (axis ``axis_W``) keeps that edge where it is while the rest of the face comes down; the turn
that lays the face flat equals the object's tilt. ``pivot_path`` follows that rotation with IK
waypoints every ``step`` rad (each seeded by the previous), timed so the turn goes at ``speed``.
"""

from __future__ import annotations

import numpy as np

from motion import ik
from motion.errors import IKNotConvergedError, LimitsViolatedError, ParameterisationError
from motion.kinematics import RobotModel
from motion.rotation import axis_angle
from motion.trajectory import JointTrajectory, paced

CHORD_MAX = np.radians(5.0)  # rad: a turn up to this long may be timed along its joint-space chord
# rad or m kept from the joint limits: less than the planner's 0.02, because the alignment's IK
# leaves joints at that margin and a pivot of one degree from there needs a little of it (a
# recorded chunk with the lift and arm 6 at 0.02: not reachable; with 0.005: 2 iterations)
PIVOT_LIMIT_MARGIN = 0.005


def pivot_pose(T_WG: np.ndarray, P_W: np.ndarray, axis_W: np.ndarray, angle: float) -> np.ndarray:
    """T_WG turned by ``angle`` (rad) about the line through P_W along axis_W."""
    R = axis_angle(axis_W, angle)
    out = np.eye(4)
    out[:3, :3] = R @ T_WG[:3, :3]
    out[:3, 3] = P_W + R @ (T_WG[:3, 3] - P_W)
    return out


def pivot_path(model: RobotModel, q0: np.ndarray, P_W: np.ndarray, axis_W: np.ndarray, angle: float,
               speed: float = 0.1, step: float = np.radians(1.0), lock_lift: bool = False,
               min_angle: float = np.radians(5.0), rise: float = 0.0) -> JointTrajectory:
    """Joint trajectory that turns G by up to ``angle`` rad about the line (P_W, axis_W) at
    ``speed`` rad/s while raising it by ``rise`` m (W z, spread evenly: a force regulator's
    correction); it ends early at the last reachable waypoint. Raises IKNotConvergedError when
    not even ``min_angle`` is reachable."""
    if not 0 < abs(angle) <= np.pi / 2 or not speed > 0:
        raise ValueError("pivot angle must lie in (0, pi/2] rad in magnitude and speed be positive")
    q = np.asarray(q0, dtype=float)
    T0 = model.tcp_pose(q)
    n = max(2, int(np.ceil(abs(angle) / step)))
    locked = (model.lift_index,) if lock_lift and model.lift_index is not None else ()
    opts = ik.IKOptions(locked=locked, limit_margin=PIVOT_LIMIT_MARGIN)
    wps = [q]
    for k in range(1, n + 1):
        T = pivot_pose(T0, np.asarray(P_W, dtype=float), np.asarray(axis_W, dtype=float), angle * k / n)
        T[2, 3] += rise * k / n
        r = ik.solve(model, wps[-1], T[:3, :3], T[:3, 3], wps[-1], opts)
        if not r.converged(opts):
            if abs(angle) * (k - 1) / n < min_angle:
                raise IKNotConvergedError(f"pivot: waypoint {k}/{n} out of reach", r.error)
            break
        wps.append(r.q)
    wps = np.array(wps)
    limits = model.limits.scaled(model.velocity_scale)
    while True:  # the spline through the waypoints may overshoot a joint limit near the end: shorten
        turn = abs(angle) * (len(wps) - 1) / n  # rad the waypoints cover
        try:
            return paced(wps, limits, abs(angle) / n, speed)
        except ParameterisationError:
            # a joint that hardly moves but not evenly (the lift: 7e-5 then 2e-5 m over a 2 deg
            # chunk, measured) can make TOPP-RA infeasible on the spline; a turn of a few degrees
            # follows the chord between its ends within a few microns (8 cm x (1 - cos 1 deg))
            if len(wps) <= 2 or turn > CHORD_MAX:
                raise
            return paced(wps[[0, -1]], limits, turn, speed)
        except LimitsViolatedError:
            if turn * 0.75 < min_angle:
                raise
            wps = wps[: max(2, int(len(wps) * 0.75))]
