"""Sampled joint trajectories and their time parameterisation (TOPP-RA) and simple profiles."""

from __future__ import annotations

import logging
from bisect import bisect_left
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from motion.errors import LimitsViolatedError, ParameterisationError
from motion.kinematics import JointLimits


def load_toppra():
    """Import TOPP-RA (~1.5 s: it pulls in scipy.interpolate and matplotlib) and quiet its
    per-call INFO logging. Planners call this at set-up so the first plan does not pay it."""
    import toppra

    logging.getLogger("toppra").setLevel(logging.WARNING)
    return toppra


@dataclass(frozen=True)
class JointTrajectory:
    """Joint trajectory sampled at uniform ``dt``: times (N,), positions/velocities/accelerations
    (N, n) in ``joint_names`` order (m or rad, per second, per second squared)."""

    joint_names: tuple[str, ...]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @cached_property
    def _time_list(self) -> list[float]:
        return self.times.tolist()

    def _segment(self, t: float) -> tuple[int, float] | None:
        """(i, a) with t = times[i] + a (times[i+1] - times[i]); None outside (0, duration)."""
        times = self._time_list  # sampled before every physics step in simulation: bisect on floats
        if t <= 0.0 or t >= times[-1]:
            return None
        i = bisect_left(times, t) - 1  # = np.searchsorted(times, t) - 1
        return i, (t - times[i]) / (times[i + 1] - times[i])

    def position(self, t: float) -> np.ndarray:
        """q at time t (s), linearly interpolated; clamped to the ends (the q of :meth:`sample`)."""
        seg = self._segment(t)
        if seg is None:
            return self.positions[0 if t <= 0.0 else -1].copy()
        i, a = seg
        return (1 - a) * self.positions[i] + a * self.positions[i + 1]

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) at time t (s), linearly interpolated; clamped to the ends (qd = 0 after the end)."""
        seg = self._segment(t)
        if seg is None:
            if t <= 0.0:
                return self.positions[0].copy(), self.velocities[0].copy()
            return self.positions[-1].copy(), np.zeros_like(self.velocities[-1])
        i, a = seg
        q = (1 - a) * self.positions[i] + a * self.positions[i + 1]
        qd = (1 - a) * self.velocities[i] + a * self.velocities[i + 1]
        return q, qd

    def check_limits(self, limits: JointLimits, tol: float = 1e-6) -> None:
        """Raise :class:`LimitsViolatedError` naming the first joint that exceeds a limit."""
        checks = (
            ("position", self.positions.min(0) < limits.lower - tol, self.positions.min(0)),
            ("position", self.positions.max(0) > limits.upper + tol, self.positions.max(0)),
            ("velocity", np.abs(self.velocities).max(0) > limits.velocity + tol, np.abs(self.velocities).max(0)),
            (
                "acceleration",
                np.abs(self.accelerations).max(0) > limits.acceleration + tol,
                np.abs(self.accelerations).max(0),
            ),
        )
        for kind, bad, value in checks:
            if np.any(bad):
                j = int(np.argmax(bad))
                raise LimitsViolatedError(
                    f"trajectory exceeds the {kind} limit of {self.joint_names[j]} ({value[j]:.4g})"
                )


def hold(joint_names: tuple[str, ...], q: np.ndarray, dt: float) -> JointTrajectory:
    """A zero-duration trajectory that stays at q."""
    q = np.asarray(q, dtype=float)[None, :]
    z = np.zeros_like(q)
    return JointTrajectory(joint_names, np.zeros(1), q, z, z)


def time_parameterise(
    waypoints: np.ndarray,
    limits: JointLimits,
    dt: float = 0.001,
    safety: float = 0.9,
    gridpoints: int | None = None,
) -> JointTrajectory:
    """Time-optimal trajectory through joint ``waypoints`` (M, n) under the velocity and
    acceleration limits scaled by ``safety``, sampled every ``dt`` s. The sampled result is checked
    against the unscaled limits. Raises :class:`ParameterisationError` if TOPP-RA fails."""
    ta = load_toppra()
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    wp = np.asarray(waypoints, dtype=float)
    if wp.ndim != 2 or wp.shape[1] != len(limits.names) or not np.all(np.isfinite(wp)):
        raise ValueError(f"waypoints must be finite (M, {len(limits.names)}), got {wp.shape}")
    if not (0.0 < safety <= 1.0):
        raise ValueError("safety must lie in (0, 1]")
    seg = np.linalg.norm(np.diff(wp, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    wp = wp[keep]
    if len(wp) < 2:
        return hold(limits.names, wp[0], dt)
    if np.abs(wp - wp[0]).max() < 5e-3:
        # TOPP-RA's grid becomes degenerate on tiny paths: a straight trapezoid move is exact enough
        return _short_move(wp[0], wp[-1], limits, safety, dt)
    if len(wp) == 2:
        wp = np.vstack([wp[0], (wp[0] + wp[1]) / 2, wp[1]])
    ss = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(wp, axis=0), axis=1))])
    ss /= ss[-1]
    path = ta.SplineInterpolator(ss, wp, bc_type="clamped")
    v = limits.velocity * safety
    a = limits.acceleration * safety
    cons = [
        constraint.JointVelocityConstraint(np.stack([-v, v], axis=1)),
        constraint.JointAccelerationConstraint(
            np.stack([-a, a], axis=1),
            discretization_scheme=constraint.DiscretizationType.Interpolation,
        ),
    ]
    n_grid = gridpoints or max(200, 30 * len(wp))
    instance = algo.TOPPRA(
        cons, path, gridpoints=np.linspace(0, 1, n_grid), parametrizer="ParametrizeConstAccel"
    )
    try:
        traj = instance.compute_trajectory(0.0, 0.0)
    except Exception as exc:  # toppra raises assorted errors on degenerate input
        raise ParameterisationError(f"TOPP-RA failed: {exc}") from exc
    if traj is None:
        raise ParameterisationError("TOPP-RA found no feasible parameterisation of the path")
    T = float(traj.duration)
    n = max(2, int(np.ceil(T / dt)) + 1)
    ts = np.linspace(0.0, T, n)
    out = JointTrajectory(limits.names, ts, traj(ts), traj(ts, 1), traj(ts, 2))
    out.check_limits(limits)
    return out


PACED_FLOOR = 0.01  # fraction of a joint's velocity limit that paced() always allows


def paced(waypoints: np.ndarray, limits: JointLimits, step: float, speed: float, dt: float = 0.001) -> JointTrajectory:
    """Time a path whose consecutive waypoints are ``step`` apart in some task quantity (m of TCP
    travel, rad of turn) so that quantity moves at most ``speed`` per second: each joint's velocity
    limit becomes its largest change per unit of the quantity times ``speed``, then TOPP-RA."""
    wps = np.asarray(waypoints, dtype=float)
    per_unit = np.abs(np.diff(wps, axis=0)).max(axis=0) / step
    # a joint that hardly moves keeps 1 % of its limit: a limit near 0 makes TOPP-RA infeasible
    # (measured on a 6 mm Cartesian retreat of the Panda) and such a joint adds nothing to the speed
    v = np.minimum(limits.velocity, np.maximum(per_unit * speed, PACED_FLOOR * limits.velocity))
    return time_parameterise(wps, JointLimits(limits.names, limits.lower, limits.upper, v, limits.acceleration), dt=dt)


def _short_move(q0: np.ndarray, q1: np.ndarray, limits: JointLimits, safety: float, dt: float) -> JointTrajectory:
    """Trapezoid along the straight joint line with the path speed/acceleration that keeps every
    joint within its (scaled) limits."""
    u = np.abs(q1 - q0) / max(float(np.linalg.norm(q1 - q0)), 1e-12)
    with np.errstate(divide="ignore"):
        v = float(np.min(np.where(u > 0, safety * limits.velocity / u, np.inf)))
        a = float(np.min(np.where(u > 0, safety * limits.acceleration / u, np.inf)))
    return trapezoid(limits.names, q0, q1, v, a, dt)


def trapezoid(
    joint_names: tuple[str, ...],
    q_start: np.ndarray,
    q_end: np.ndarray,
    speed: float,
    accel: float,
    dt: float = 0.001,
) -> JointTrajectory:
    """Straight joint-space move with a trapezoidal speed profile (peak ``speed``, ``accel``) along
    the path's arc length (units of the joints, per second)."""
    q0, q1 = np.asarray(q_start, dtype=float), np.asarray(q_end, dtype=float)
    if speed <= 0 or accel <= 0:
        raise ValueError("speed and accel must be positive")
    L = float(np.linalg.norm(q1 - q0))
    if L < 1e-12:
        return hold(joint_names, q0, dt)
    t_a = speed / accel
    if accel * t_a**2 > L:  # triangle profile
        t_a = np.sqrt(L / accel)
        speed = accel * t_a
    T = 2 * t_a + (L - accel * t_a**2) / speed
    ts = np.linspace(0.0, T, max(2, int(np.ceil(T / dt)) + 1))
    s = np.where(
        ts < t_a,
        0.5 * accel * ts**2,
        np.where(
            ts > T - t_a,
            L - 0.5 * accel * (T - ts) ** 2,
            0.5 * accel * t_a**2 + speed * (ts - t_a),
        ),
    )
    sd = np.where(ts < t_a, accel * ts, np.where(ts > T - t_a, accel * (T - ts), speed))
    sdd = np.where(ts < t_a, accel, np.where(ts > T - t_a, -accel, 0.0))
    u = (q1 - q0) / L
    return JointTrajectory(
        joint_names, ts, q0 + s[:, None] * u, sd[:, None] * u, sdd[:, None] * u
    )
