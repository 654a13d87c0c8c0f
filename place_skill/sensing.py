"""Sensor validity: every tactile and wrench frame a phase acts on passes a :class:`StreamGuard`.

A frame is refused as ``sensor_dropout`` when the stream is missing or stale (the Robot returns
None), and as ``sensor_invalid`` when it has the wrong shape, NaN/infinite values, values out of
range, or when the stream is frozen: bit-identical frames for ``frozen_time`` seconds while it shows
contact (an unloaded taxel legitimately reads a constant 0, a loaded one never does: read noise).
A stream that changes at a lower rate than the reads (a slower publisher) is not frozen as long as
a change comes within ``frozen_time``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from place_skill.errors import FailureCode

CONTACT_LEVEL = 0.02  # reading above which a frozen tactile frame is suspicious
MAX_FORCE = 1e4  # N, N m: beyond any wrist sensor's range


@dataclass(frozen=True)
class Refusal:
    code: FailureCode
    reason: str


class StreamGuard:
    """Checks one stream's frames over time. ``kind``: 'tactile' (values in [0, 1]) or 'wrench'."""

    def __init__(self, kind: str, shape: tuple[int, ...], frozen_time: float):
        if kind not in ("tactile", "wrench"):
            raise ValueError("kind must be 'tactile' or 'wrench'")
        self.kind, self.shape, self.frozen_time = kind, tuple(shape), float(frozen_time)
        self._last: np.ndarray | None = None
        self._since: float | None = None

    def reset(self) -> None:
        self._last, self._since = None, None

    def check(self, frame, now: float) -> Refusal | None:
        """None for a usable frame, else why not."""
        if frame is None:
            return Refusal(FailureCode.SENSOR_DROPOUT, f"no {self.kind} data (stream missing or stale)")
        try:
            x = np.asarray(frame, dtype=float)
        except (TypeError, ValueError):
            return Refusal(FailureCode.SENSOR_INVALID, f"{self.kind} frame is not numeric")
        if x.shape != self.shape:
            return Refusal(FailureCode.SENSOR_INVALID, f"{self.kind} frame has shape {x.shape}, expected {self.shape}")
        # min/max propagate NaN and infinity: one pass each instead of np.isfinite's extra pass
        lo, hi = (float(x.min()), float(x.max())) if self.kind == "tactile" else (0.0, float(np.abs(x).max()))
        if not (math.isfinite(lo) and math.isfinite(hi)):
            return Refusal(FailureCode.SENSOR_INVALID, f"{self.kind} frame contains NaN or infinite values")
        if self.kind == "tactile" and (lo < -1e-6 or hi > 1 + 1e-6):
            return Refusal(FailureCode.SENSOR_INVALID, f"tactile values outside [0, 1]: [{lo:.3g}, {hi:.3g}]")
        if self.kind == "wrench" and hi > MAX_FORCE:
            return Refusal(FailureCode.SENSOR_INVALID, f"wrench reading {hi:.3g} beyond any sensor's range")
        if self._last is not None and bool((x == self._last).all()):  # same shape: checked above
            if self.kind == "wrench" or hi > CONTACT_LEVEL:
                if self._since is not None and now - self._since >= self.frozen_time:
                    return Refusal(FailureCode.SENSOR_INVALID,
                                   f"{self.kind} stream frozen: identical frames for {now - self._since:.2f} s")
        else:
            self._since = now
        self._last = x
        return None
