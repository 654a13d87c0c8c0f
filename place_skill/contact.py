"""Table-contact detection on the tactile stream (paper Sec. III-C: a spike in tactile sensation).

While moving in free air the detector takes the median of each pad's mean pressure over
``calibration_samples`` frames as a reference; afterwards it fires when either pad's mean pressure differs from its
reference by more than ``threshold`` (normalised units) for ``consecutive`` frames in a row. The
mean over 256 taxels shrinks read noise 16x (0.004 -> 0.00025 at the default sensor noise), so the
default threshold sits > 10 sigma above it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactConfig:
    threshold: float = 0.003
    calibration_samples: int = 20
    consecutive: int = 3

    def __post_init__(self):
        if not (0 < self.threshold < 1):
            raise ValueError(f"contact threshold must lie in (0, 1), got {self.threshold}")
        if self.calibration_samples < 1 or self.consecutive < 1:
            raise ValueError("calibration_samples and consecutive must be >= 1")


class ContactDetector:
    def __init__(self, config: ContactConfig = ContactConfig()):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._cal: list[np.ndarray] = []
        self.reference: np.ndarray | None = None
        self._hits = 0
        self.last_change = np.zeros(2)

    @property
    def calibrated(self) -> bool:
        return self.reference is not None

    def update(self, tactile: np.ndarray) -> bool:
        """Feed one frame (2, 16, 16); True once contact is detected."""
        means = np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1)
        if self.reference is None:
            self._cal.append(means)
            if len(self._cal) >= self.config.calibration_samples:
                self.reference = np.median(self._cal, axis=0)
            return False
        self.last_change = means - self.reference
        if np.any(np.abs(self.last_change) > self.config.threshold):
            self._hits += 1
        else:
            self._hits = 0
        return self._hits >= self.config.consecutive
