"""Where the table pushes: the contact point from the wrist wrench (pure geometry).

The change of the wrist wrench between free air and contact is the table's reaction, a force F_i
along a line through the contact point P; with the torque taken about the wrist frame's origin
o, tau_i = (P - o) x F_i. One frame fixes only that line, and the table's reaction is not
vertical (an edge being pressed slides: friction of 0.6-0.8 times the normal force, measured), so
its line crosses the table far from P. Several frames whose forces turn (while pressing, better
while sliding the contact a little each way: friction reverses) fix P by least squares. Work in
the gripper frame G: the wrench is measured there, the wrist origin is fixed there, and so is the
contact point of an object held rigidly while its edge slides. A weak prior (P along
``prior_direction`` at ``prior_value``) keeps the solution defined when the forces barely turn.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

MIN_FORCE = 0.3  # N: frames with a weaker reaction are not used


class ContactFit:
    """The least squares of :func:`contact_point` kept as running normal equations, so that a fit
    over every frame so far costs the same at the thousandth frame as at the first (a pivot
    refits P each 10 ms tick: a list refit cost 33 ms per tick after 2,500 frames, measured)."""

    def __init__(self) -> None:
        self._AtA = np.zeros((3, 3))
        self._Atb = np.zeros(3)
        self.frames = 0  # frames with a force of at least MIN_FORCE

    def add(self, frame: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """One frame (dF, dtau, o): tau = (P - o) x F = -[F]x P + [F]x o, with A = -[F]x. (Written
        out for the tick, which adds a frame each 10 ms: the norm as ``np.linalg.norm`` computes
        it, A entry by entry, its diagonal -0.0 as negating a skew matrix gives it.)"""
        dF, dtau, o = frame
        dF = np.asarray(dF, dtype=float)
        if math.sqrt(dF.dot(dF)) < MIN_FORCE:
            return
        f0, f1, f2 = float(dF[0]), float(dF[1]), float(dF[2])
        A = np.array([[-0.0, f2, -f1], [-f2, -0.0, f0], [f1, -f0, -0.0]])
        At = A.T
        self._AtA += At @ A
        self._Atb += At @ (np.asarray(dtau, dtype=float) + A @ np.asarray(o, dtype=float))
        self.frames += 1

    def solve(self, prior_value: float, prior_direction: np.ndarray = np.array([0.0, 0.0, 1.0]),
              prior_weight: float = 0.5) -> np.ndarray | None:
        """P with the weak prior (P along ``prior_direction`` at ``prior_value``); None without frames."""
        if not self.frames:
            return None
        d = np.asarray(prior_direction, dtype=float)
        w2 = prior_weight**2
        return np.linalg.solve(self._AtA + w2 * np.outer(d, d), self._Atb + w2 * prior_value * d)

    def copy(self) -> ContactFit:
        """A fit with the same frames so far, to go on independently."""
        out = ContactFit()
        out._AtA, out._Atb, out.frames = self._AtA.copy(), self._Atb.copy(), self.frames
        return out


class LaggedFit:
    """Reaction frames as they come, kept as a :class:`ContactFit` of all but the newest ``lag``
    (held back: while a pivot's edge carries the load they pass through the contact point, see
    ``VerifyAndCorrect._shift``). Each frame is added once, when it arrives or ``lag`` frames
    later, so a fit over a press of hundreds of frames costs no tick more than another (refitting
    them when the press ended took 3-8 ms in one tick, measured); :meth:`full` gives the fit over
    every frame, the same sums in the same order as adding them all to a new fit."""

    def __init__(self, lag: int) -> None:
        self.lag = lag
        self.fit = ContactFit()  # every frame but the newest ``lag``
        self._newest: deque = deque()
        self.count = 0  # frames added

    def add(self, frame: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        self._newest.append(frame)
        self.count += 1
        if len(self._newest) > self.lag:
            self.fit.add(self._newest.popleft())

    def full(self) -> ContactFit:
        """A new fit over every frame so far (this one unchanged)."""
        out = self.fit.copy()
        for frame in self._newest:
            out.add(frame)
        return out


def contact_point(frames: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]], prior_value: float,
                  prior_direction: np.ndarray = np.array([0.0, 0.0, 1.0]), prior_weight: float = 0.5) -> np.ndarray | None:
    """P from frames (dF, dtau, o) all in one frame: the reaction's force and torque about o.
    None when no frame has a force of at least MIN_FORCE."""
    fit = ContactFit()
    for frame in frames:
        fit.add(frame)
    return fit.solve(prior_value, prior_direction, prior_weight)


def reaction(wrench: np.ndarray, free_wrench: np.ndarray, o_G: np.ndarray):
    """One frame (dF_G, dtau_G, o_G) of the table's reaction from a wrench in G axes (torque about
    the wrist origin o_G, in G)."""
    d = np.asarray(wrench, dtype=float) - np.asarray(free_wrench, dtype=float)
    return d[:3], d[3:], np.asarray(o_G, dtype=float)


def weighed_centre(frames: Sequence[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> tuple[np.ndarray, float, float]:
    """The held object's centre of mass c (G) from free-air wrist wrenches: frames (f, tau, o) of
    the force the wrist exerts on the object (its weight, upwards), the torque about o, all in G.
    The object being at rest, tau = (c - o) x f, as for a contact point (:func:`contact_point`):
    one frame leaves c's component along f free, frames at orientations turned by gamma fix it.
    Returns (c, s, r): s is the smallest singular value of the stacked system (N): with the weight W,
    s ~ W sin(gamma / 2) sqrt(2) for two frames, so c's least-determined component carries a torque
    error tau_err as ~tau_err / s (m); r is the largest frame's torque left unexplained by c (N m):
    a wrench that is not a weight at rest (an offset, a push) leaves one."""
    A, b = [], []
    for f, tau, o in frames:
        f = np.asarray(f, dtype=float)
        fx, fy, fz = (float(v) for v in f)
        A.append(np.array([[0.0, fz, -fy], [-fz, 0.0, fx], [fy, -fx, 0.0]]))  # c x f = -[f]x c
        b.append(np.asarray(tau, dtype=float) + np.cross(np.asarray(o, dtype=float), f))  # = tau + o x f
    if not A:
        raise ValueError("no frames to weigh")
    M, t = np.vstack(A), np.concatenate(b)
    c, *_ = np.linalg.lstsq(M, t, rcond=None)
    left = max(float(np.linalg.norm(Ai @ c - bi)) for Ai, bi in zip(A, b, strict=True))
    return c, float(np.linalg.svd(M, compute_uv=False)[-1]), left
