"""Descent and retreat plans: the torso moves the object down/up (TIAGo), or, for robots without a
torso, a Cartesian line along -z_W through IK followed by TOPP-RA."""

from __future__ import annotations

import numpy as np

from motion import ik
from motion.errors import IKNotConvergedError
from motion.kinematics import JointLimits, RobotModel
from motion.trajectory import JointTrajectory, time_parameterise, trapezoid

TORSO = 0


def torso_move(
    limits: JointLimits, q_current: np.ndarray, delta: float, speed: float, dt: float = 0.001
) -> JointTrajectory:
    """Move only the torso joint by ``delta`` metres (negative = down) at ``speed`` m/s, clipped to
    the torso's travel. Raises ValueError when the speed exceeds the joint's velocity limit."""
    if not (0.0 < speed <= limits.velocity[TORSO]):
        raise ValueError(
            f"torso speed {speed} m/s must lie in (0, {limits.velocity[TORSO]}] (the URDF limit)"
        )
    q0 = np.asarray(q_current, dtype=float)
    q1 = q0.copy()
    q1[TORSO] = float(np.clip(q0[TORSO] + delta, limits.lower[TORSO], limits.upper[TORSO]))
    return trapezoid(limits.names, q0, q1, speed, float(limits.acceleration[TORSO]), dt)


def descent_plan(
    limits: JointLimits, q_current: np.ndarray, max_travel: float, speed: float, dt: float = 0.001
) -> JointTrajectory:
    """Torso descent of at most ``max_travel`` m (less if the torso reaches its lower limit)."""
    if max_travel <= 0:
        raise ValueError("max_travel must be positive")
    return torso_move(limits, q_current, -max_travel, speed, dt)


def retreat_plan(
    limits: JointLimits, q_current: np.ndarray, distance: float, speed: float, dt: float = 0.001
) -> JointTrajectory:
    """Torso up by ``distance`` m after release."""
    if distance < 0:
        raise ValueError("retreat distance must be non-negative")
    return torso_move(limits, q_current, distance, speed, dt)


def cartesian_descent(
    model: RobotModel,
    q_current: np.ndarray,
    distance: float,
    speed: float,
    step: float = 0.01,
    dt: float = 0.001,
    lock_torso: bool = True,
) -> JointTrajectory:
    """Move G straight down (-z_W) by ``distance`` m keeping its orientation (robots without a
    torso). See :func:`cartesian_line`."""
    return cartesian_line(model, q_current, np.array([0.0, 0.0, -1.0]), distance, speed, step, dt, lock_torso)


def cartesian_line(
    model: RobotModel,
    q_current: np.ndarray,
    direction_W: np.ndarray,
    distance: float,
    speed: float,
    step: float = 0.01,
    dt: float = 0.001,
    lock_torso: bool = True,
) -> JointTrajectory:
    """Move G along ``direction_W`` by ``distance`` m keeping its orientation, via IK waypoints every
    ``step`` m, timed by TOPP-RA with the velocity limit chosen so the TCP speed stays <= speed."""
    q = np.asarray(q_current, dtype=float)
    T0 = model.tcp_pose(q)
    u = np.asarray(direction_W, dtype=float)
    u = u / np.linalg.norm(u)
    n = max(2, int(np.ceil(distance / step)))
    lim = model.limits
    wps = [q]
    opts = ik.IKOptions(locked=(TORSO,) if lock_torso else ())
    for k in range(1, n + 1):
        p = T0[:3, 3] + u * (distance * k / n)
        r = ik.solve(model, wps[-1], T0[:3, :3], p, wps[-1], opts)
        if not r.converged(opts):
            raise IKNotConvergedError(f"Cartesian line: waypoint {k}/{n}", r.error)
        wps.append(r.q)
    wps = np.array(wps)
    # scale velocity limits so that joint speeds correspond to <= speed at the TCP
    dq_per_m = np.abs(np.diff(wps, axis=0)).max(0) / (distance / n)
    v = np.minimum(lim.velocity, np.maximum(dq_per_m * speed, 1e-6))
    limited = JointLimits(lim.names, lim.lower, lim.upper, v, lim.acceleration)
    return time_parameterise(wps, limited, dt=dt)
