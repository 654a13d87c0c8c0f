"""Observation and Estimate types, and the input validation every estimator shares.

Frames: G gripper TCP (z_G approach, y_G closing right->left pad), W world, O' placing frame.
Tactile: float32 (2, rows, columns), channel 0 left pad, 1 right pad, values in [0, 1] (1 = full
scale); the taxel layout is the sensor profile's (``estimators.sensor_profile``; the default Myrmex
has 16 x 16 with row 0 at the fingertips, left-pad columns along +x_G, right-pad columns along -x_G).
Wrench: (6,) [force N; torque N m] in G, tared.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from estimators.sensor_profile import PadLayout


class Status(str, Enum):
    OK = "ok"
    NO_CONTACT = "no_contact"
    LOW_CONFIDENCE = "low_confidence"
    INVALID_INPUT = "invalid_input"


@dataclass(frozen=True)
class Observation:
    """What an estimator sees. ``layout``: the taxel layout of the pads that produced ``tactile``
    (None: the estimator's own); ``mocap_R_WO`` is R^W_O' from a motion-capture system (oracle only)."""

    tactile: np.ndarray | None
    R_WG: np.ndarray
    wrench: np.ndarray | None = None
    timestamp: float = 0.0
    mocap_R_WO: np.ndarray | None = None
    layout: PadLayout | None = None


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


def check_tactile(tactile, shape: tuple[int, ...]) -> str | None:
    if tactile is None:
        return "this estimator needs the tactile images, but the observation has none"
    try:
        t = np.asarray(tactile, dtype=float)
    except (TypeError, ValueError):
        return "tactile is not numeric"
    if t.shape != tuple(shape):
        return f"tactile must have shape {tuple(shape)} (left, right pad), got {t.shape}"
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
    if np.abs(w).max() > MAX_WRENCH:
        return f"wrench magnitude {np.abs(w).max():.3g} exceeds {MAX_WRENCH:g} (N, N m): not a plausible reading"
    return None


MAX_WRENCH = 1e4  # N, N m: beyond any wrist sensor's range


def describe(layout: PadLayout) -> str:
    return f"{layout.rows}x{layout.columns} taxels at {layout.pitch * 1000:g} mm"


def validate(obs: Observation, layout: PadLayout, need_tactile: bool = True, need_wrench: bool = False,
             any_layout: bool = False) -> str | None:
    """The first problem with an observation, or None. ``layout``: what the estimator expects; an
    observation that names another layout is refused unless ``any_layout`` (then its own is used)."""
    if not isinstance(obs, Observation):
        return f"expected an Observation, got {type(obs).__name__}"
    checks = [check_rotation(obs.R_WG, "R_WG")]
    if need_tactile:
        if obs.layout is not None and obs.layout != layout and not any_layout:
            return f"the pads' layout ({describe(obs.layout)}) is not the one this estimator was made for ({describe(layout)})"
        expect = obs.layout if (any_layout and obs.layout is not None) else layout
        checks.append(check_tactile(obs.tactile, expect.shape))
    if need_wrench:
        checks.append(check_wrench(obs.wrench))
    return next((c for c in checks if c), None)


def has_contact(tactile: np.ndarray, threshold: float) -> bool:
    """True if either pad has a taxel above ``threshold``."""
    return bool(np.asarray(tactile).max() > threshold)


def check_estimate_rotation(R) -> str | None:
    """None if an estimator's output is a finite proper rotation (so its z column a unit vector)."""
    return check_rotation(R, "the estimated rotation R^G_O'")


def frame_from_normal(z_p_G: np.ndarray) -> np.ndarray:
    """A proper R^G_O' whose z column is z_p_G (x chosen orthogonal, deterministic)."""
    z = np.asarray(z_p_G, dtype=float)
    z = z / np.linalg.norm(z)
    ref = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])
