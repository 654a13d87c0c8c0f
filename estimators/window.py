"""Estimating from a short window of frames instead of one: steadier, and self-checking.

The estimate uses the per-taxel median of the window's tactile frames (and the median wrench),
which removes single-frame glitches and read noise; that median image is kept in the estimate's
``extras["window_image"]`` (the skill compares it with later frames to detect a slip). Each half of the window is estimated as well;
when the halves disagree by more than ``max_jump`` rad, the object (or the sensor) did not hold
still and the estimate comes back ``low_confidence``: never a confident estimate that jumps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from estimators.base import Estimator
from estimators.types import Estimate, Observation, Status

DEFAULT_MAX_JUMP = 0.1  # rad


def _median(frames: Sequence[np.ndarray] | None) -> np.ndarray | None:
    if frames is None or len(frames) == 0 or frames[0] is None:
        return None
    return np.median(np.asarray(frames, dtype=np.float32), axis=0).astype(np.float32)


def window_estimate(estimator: Estimator, window: Sequence[Observation], max_jump: float = DEFAULT_MAX_JUMP) -> Estimate:
    """Estimate from ``window`` (oldest first; R_WG, mocap and layout taken from the newest)."""
    if not window:
        return Estimate(Status.INVALID_INPUT, reason="empty observation window", estimator=estimator.name)
    last = window[-1]

    def merged(part: Sequence[Observation]) -> Observation:
        tac = _median([o.tactile for o in part]) if estimator.needs_tactile else last.tactile
        wr = _median([o.wrench for o in part]) if estimator.needs_wrench else last.wrench
        return Observation(tac, last.R_WG, wr, last.timestamp, last.mocap_R_WO, last.layout)

    whole = merged(window)
    full = estimator.estimate(whole)
    if whole.tactile is not None:
        full = Estimate(full.status, full.R_GO, full.confidence, full.reason, full.estimator,
                        {**full.extras, "window_image": whole.tactile})
    if not full.ok or len(window) < 4 or estimator.needs_mocap:
        return full
    h = len(window) // 2
    halves = [estimator.estimate(merged(window[:h])), estimator.estimate(merged(window[h:]))]
    if not all(e.ok for e in halves):
        bad = next(e for e in halves if not e.ok)
        return Estimate(Status.LOW_CONFIDENCE, full.R_GO, 0.0,
                        f"estimate not steady over the window: half of it gives {bad.status.value} ({bad.reason})",
                        full.estimator, full.extras)
    jump = float(np.arccos(np.clip(halves[0].z_p_G @ halves[1].z_p_G, -1.0, 1.0)))
    extras = {**full.extras, "window_jump": jump, "window_frames": len(window)}
    if jump > max_jump:
        return Estimate(Status.LOW_CONFIDENCE, full.R_GO, 0.0,
                        f"estimate not steady over the window: its halves differ by {jump:.3f} rad > {max_jump:.3f}",
                        full.estimator, extras)
    return Estimate(full.status, full.R_GO, full.confidence, full.reason, full.estimator, extras)
