"""Task-priority IK (damped least squares) over a :class:`~motion.kinematics.RobotModel`.

Hierarchy: 1. orientation of G, 2. position of G in the null space of 1, 3. posture in the null
space of both. Joint limits (shrunk by a margin) are kept by clamping and by removing the columns of
joints that sit at a limit and are pushed outwards; joints can be locked. All seeds are iterated
together as one batch (numpy over the seed axis, Pinocchio per seed), ~0.1 ms per iteration.

We wrote this rather than using pink: PITFALLS measured pink + daqp at 59 ms for 20 seeds, and
the QP solvers pink can use either add a dependency or leave q slightly outside the limits.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from motion.errors import IKNotConvergedError
from motion.kinematics import RobotModel


@dataclass(frozen=True)
class IKOptions:
    """Tolerances (rad, m), iteration cap, DLS damping, gains, per-iteration step cap (rad|m),
    distance kept from every joint limit (rad|m), and joints held fixed (indices into q)."""

    orientation_tol: float = 1e-3
    position_tol: float = 1e-3
    max_iterations: int = 60
    damping: float = 1e-3
    gain: float = 1.0
    posture_gain: float = 0.05
    max_step: float = 0.3
    limit_margin: float = 0.02
    locked: tuple[int, ...] = ()


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray
    orientation_error: float  # rad
    position_error: float  # m
    iterations: int

    @property
    def error(self) -> float:
        return self.orientation_error + self.position_error

    def converged(self, options: IKOptions) -> bool:
        return self.orientation_error < options.orientation_tol and self.position_error < options.position_tol


def _dls(J: np.ndarray, damping: float) -> np.ndarray:
    """Batched damped pseudo-inverse J^T (J J^T + d^2 I)^-1 for J (S, m, n)."""
    Jt = np.swapaxes(J, 1, 2)
    A = J @ Jt + (damping**2) * np.eye(J.shape[1])
    return Jt @ np.linalg.inv(A)


def solve_batch(
    model: RobotModel,
    seeds: np.ndarray,
    R_target: np.ndarray,
    p_target: np.ndarray,
    q_posture: np.ndarray,
    options: IKOptions = IKOptions(),
) -> list[IKResult]:
    """IK from every row of ``seeds`` (S, nq) towards T_WG = (R_target, p_target). (Long: one
    vectorised damped-least-squares loop; splitting it would copy its state around.) Raises
    ``PlanningCancelled`` at the first iteration after ``model``'s plan was withdrawn."""
    lim = model.limits
    lo = np.minimum(lim.lower + options.limit_margin, (lim.lower + lim.upper) / 2)
    hi = np.maximum(lim.upper - options.limit_margin, (lim.lower + lim.upper) / 2)
    Q = np.array(seeds, dtype=float, ndmin=2)
    S, n = Q.shape
    locked = np.zeros(n, dtype=bool)
    locked[list(options.locked)] = True
    Q = np.where(locked, Q, np.clip(Q, lo, hi))
    q_post = np.asarray(q_posture, dtype=float)
    eye = np.eye(n)
    eo = np.full(S, np.inf)
    ep = np.full(S, np.inf)
    iters = np.zeros(S, dtype=int)
    running = np.ones(S, dtype=bool)
    J = np.zeros((S, 6, n))
    E_o = np.zeros((S, 3))
    E_p = np.zeros((S, 3))
    for it in range(options.max_iterations + 1):
        model.check_cancelled()
        idx = np.flatnonzero(running)
        for i in idx:
            T, Ji = model.tcp_pose_and_jacobian(Q[i])
            R = T[:3, :3]
            E_o[i] = R @ pin.log3(R.T @ R_target)
            E_p[i] = p_target - T[:3, 3]
            J[i] = Ji
        eo[idx] = np.linalg.norm(E_o[idx], axis=1)
        ep[idx] = np.linalg.norm(E_p[idx], axis=1)
        done = (eo < options.orientation_tol) & (ep < options.position_tol)
        running &= ~done
        if it == options.max_iterations or not running.any():
            break
        idx = np.flatnonzero(running)
        iters[idx] += 1
        q = Q[idx]
        active = np.broadcast_to(~locked, q.shape).copy()
        for _ in range(2):
            Jm = J[idx] * active[:, None, :]
            Jp, Jo = Jm[:, :3], Jm[:, 3:]
            Jo_pinv = _dls(Jo, options.damping)
            dq = np.einsum("sij,sj->si", Jo_pinv, options.gain * E_o[idx])
            P1 = eye - Jo_pinv @ Jo
            Jp1 = Jp @ P1
            Jp1_pinv = _dls(Jp1, options.damping)
            r = options.gain * E_p[idx] - np.einsum("sij,sj->si", Jp, dq)
            dq = dq + np.einsum("sij,sj->si", Jp1_pinv, r)
            P2 = P1 - Jp1_pinv @ Jp1
            dq = dq + np.einsum("sij,sj->si", P2, options.posture_gain * (q_post - q)) * active
            blocked = active & (((q <= lo + 1e-9) & (dq < 0)) | ((q >= hi - 1e-9) & (dq > 0)))
            if not blocked.any():
                break
            active &= ~blocked
        dq *= active
        step = np.abs(dq).max(axis=1, keepdims=True)
        dq *= np.minimum(1.0, options.max_step / np.maximum(step, 1e-12))
        Q[idx] = np.where(locked, q, np.clip(q + dq, lo, hi))
    return [IKResult(Q[i].copy(), float(eo[i]), float(ep[i]), int(iters[i])) for i in range(S)]


def solve(
    model: RobotModel,
    q0: np.ndarray,
    R_target: np.ndarray,
    p_target: np.ndarray,
    q_posture: np.ndarray | None = None,
    options: IKOptions = IKOptions(),
) -> IKResult:
    """One IK run from q0. Never raises for non-convergence: check :meth:`IKResult.converged`."""
    q0 = np.asarray(q0, dtype=float)
    post = q0 if q_posture is None else q_posture
    return solve_batch(model, q0[None, :], R_target, p_target, post, options)[0]


@dataclass(frozen=True)
class MultiSeedResult:
    best: IKResult
    converged: tuple[IKResult, ...]
    tried: int


def default_seeds(
    model: RobotModel, q_current: np.ndarray, count: int = 20, extra: Sequence[np.ndarray] = ()
) -> np.ndarray:
    """The current configuration, the caller's placing configurations, then deterministic
    perturbations of the current configuration (arm joints +-0.6 rad, the lift joint unchanged)."""
    lim = model.limits
    q_current = np.asarray(q_current, dtype=float)
    lift = model.lift_index
    seeds = [q_current]
    for s in extra:
        s = np.clip(np.asarray(s, dtype=float), lim.lower, lim.upper).copy()
        if lift is not None:
            s[lift] = q_current[lift]
        seeds.append(s)
    rng = np.random.default_rng(12345)
    scale = np.full(model.nq, 0.6)
    if lift is not None:
        scale[lift] = 0.0
    while len(seeds) < count:
        seeds.append(np.clip(q_current + rng.uniform(-1, 1, model.nq) * scale, lim.lower, lim.upper))
    return np.array(seeds[:count])


def solve_multi_seed(
    model: RobotModel,
    q_current: np.ndarray,
    R_target: np.ndarray,
    p_target: np.ndarray,
    seeds: np.ndarray,
    options: IKOptions = IKOptions(),
) -> MultiSeedResult:
    """IK from every seed. All converged solutions are within the tolerances (the lowest-error
    class); among them the one closest to ``q_current`` (joint distance normalised by each joint's
    range) wins. Raises :class:`IKNotConvergedError` with the best residual if none converged."""
    q_current = np.asarray(q_current, dtype=float)
    results = solve_batch(model, seeds, R_target, p_target, q_current, options)
    ok = tuple(r for r in results if r.converged(options))
    if not ok:
        best = min(results, key=lambda r: r.error)
        raise IKNotConvergedError(f"IK did not converge from any of {len(results)} seeds", best.error)
    span = model.limits.upper - model.limits.lower
    best = min(ok, key=lambda r: float(np.linalg.norm((r.q - q_current) / span)))
    return MultiSeedResult(best, ok, len(results))
