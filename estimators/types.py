"""Observation and Estimate types, and the input validation every estimator shares.

Frames: G gripper TCP (z_G approach, y_G closing right->left pad), W world, O' placing frame.
Tactile: float32 (2, 16, 16), channel 0 left pad, 1 right pad, values in [0, 1] (1 = full scale);
taxel layout as documented in ``sim_harness.tactile`` (row 0 at the fingertips, left-pad columns
along +x_G, right-pad columns along -x_G). Wrench: (6,) [force N; torque N m] in G, tared.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

TACTILE_SHAPE = (2, 16, 16)


class Status(str, Enum):
    OK = "ok"
    NO_CONTACT = "no_contact"
    LOW_CONFIDENCE = "low_confidence"
    INVALID_INPUT = "invalid_input"


@dataclass(frozen=True)
class Observation:
    """What an estimator sees. ``mocap_R_WO`` is R^W_O' from a motion-capture system (oracle only)."""

    tactile: np.ndarray
    R_WG: np.ndarray
    wrench: np.ndarray | None = None
    timestamp: float = 0.0
    mocap_R_WO: np.ndarray | None = None


@dataclass(frozen=True)
class Estimate:
    """R_GO = R^G_O' (proper rotation) when status is ok; a low-confidence guess may carry one for
    diagnostics but must not be acted on. ``reason`` explains any status other than ok."""

    status: Status
    R_GO: np.ndarray | None = None
    confidence: float | None = None
    reason: str = ""
    estimator: str = ""
    extras: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status is Status.OK

    @property
    def z_p_G(self) -> np.ndarray | None:
        """The placing normal in G (third column of R^G_O')."""
        return None if self.R_GO is None else self.R_GO[:, 2].copy()


def invalid(reason: str, estimator: str = "") -> Estimate:
    return Estimate(Status.INVALID_INPUT, reason=reason, estimator=estimator)


def check_rotation(R, name: str) -> str | None:
    """None if R is a finite proper rotation, else the reason."""
    try:
        R = np.asarray(R, dtype=float)
    except (TypeError, ValueError):
        return f"{name} is not numeric"
    if R.shape != (3, 3):
        return f"{name} must have shape (3, 3), got {R.shape}"
    if not np.all(np.isfinite(R)):
        return f"{name} contains NaN or infinite values"
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-4) or abs(np.linalg.det(R) - 1) > 1e-4:
        return f"{name} is not a proper rotation matrix"
    return None


def check_tactile(tactile) -> str | None:
    try:
        t = np.asarray(tactile, dtype=float)
    except (TypeError, ValueError):
        return "tactile is not numeric"
    if t.shape != TACTILE_SHAPE:
        return f"tactile must have shape {TACTILE_SHAPE} (left, right pad), got {t.shape}"
    if not np.all(np.isfinite(t)):
        return "tactile contains NaN or infinite values"
    if t.min() < -1e-6 or t.max() > 1 + 1e-6:
        return f"tactile values must lie in [0, 1], got [{t.min():.3g}, {t.max():.3g}]"
    return None


def check_wrench(wrench) -> str | None:
    if wrench is None:
        return "this estimator needs the wrist wrench, but the observation has none"
    try:
        w = np.asarray(wrench, dtype=float)
    except (TypeError, ValueError):
        return "wrench is not numeric"
    if w.shape != (6,):
        return f"wrench must have shape (6,), got {w.shape}"
    if not np.all(np.isfinite(w)):
        return "wrench contains NaN or infinite values"
    return None


def validate(obs: Observation, need_tactile: bool = True, need_wrench: bool = False) -> str | None:
    """The first problem with an observation, or None."""
    if not isinstance(obs, Observation):
        return f"expected an Observation, got {type(obs).__name__}"
    checks = [check_rotation(obs.R_WG, "R_WG")]
    if need_tactile:
        checks.append(check_tactile(obs.tactile))
    if need_wrench:
        checks.append(check_wrench(obs.wrench))
    return next((c for c in checks if c), None)


def has_contact(tactile: np.ndarray, threshold: float) -> bool:
    """True if either pad has a taxel above ``threshold``."""
    return bool(np.asarray(tactile).max() > threshold)


def frame_from_normal(z_p_G: np.ndarray) -> np.ndarray:
    """A proper R^G_O' whose z column is z_p_G (x chosen orthogonal, deterministic)."""
    z = np.asarray(z_p_G, dtype=float)
    z = z / np.linalg.norm(z)
    ref = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
