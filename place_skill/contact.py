"""Table-contact detection on the tactile stream (paper Sec. III-C: a spike in tactile sensation).

While moving in free air the detector takes the median of each pad's mean pressure over
``calibration_samples`` frames as its reference; afterwards it fires when either pad's mean pressure
rises above its reference by more than ``threshold`` (normalised units) for ``consecutive`` frames
in a row (pressing the object onto the table loads the pads). A drop by more than
``slip_threshold`` means the object slipped in the grasp (``slipped``): no contact, but not safe to
go on either. The mean over 256 taxels shrinks read noise 16x (0.004 -> 0.00025 at the default sensor
noise), so the default threshold sits 8 sigma above it.

Unlike the authors' fixed reference, the reference then follows slow changes with an exponential
moving average of time constant ``drift_time_constant`` (s; 0 keeps it fixed), frozen while a change
is above the threshold. A grasp under motion creeps (measured in simulation: one pad's mean
pressure rose 0.006 within 0.45 s of free-air descent after a large rotation), while a table contact
at 5 cm/s is a step of ~0.01 within one or two frames: the tracker ignores the first and keeps the
second. A ramp of slope r leaves a lag of r * tau, so keep tau * (slowest creep) below the threshold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactConfig:
    threshold: float = 0.002
    calibration_samples: int = 20
    consecutive: int = 2
    drift_time_constant: float = 0.05  # s
    sample_period: float = 0.01  # s, used when update() is not given timestamps
    slip_threshold: float = 0.01  # a drop of a pad's mean pressure this large means the grasp slipped

    def __post_init__(self):
        if not (0 < self.threshold < 1):
            raise ValueError(f"contact threshold must lie in (0, 1), got {self.threshold}")
        if self.calibration_samples < 1 or self.consecutive < 1:
            raise ValueError("calibration_samples and consecutive must be >= 1")
        if not (0 < self.slip_threshold < 1):
            raise ValueError("slip_threshold must lie in (0, 1)")
        if self.drift_time_constant < 0 or self.sample_period <= 0:
            raise ValueError("drift_time_constant must be >= 0 and sample_period > 0")


class ContactDetector:
    def __init__(self, config: ContactConfig = ContactConfig()):
        self.config = config
        self.reset()

    def reset(self) -> None:
        self._cal: list[np.ndarray] = []
        self.reference: np.ndarray | None = None
        self._hits = 0
        self._slips = 0
        self.slipped = False
        self._t: float | None = None
        self.last_change = np.zeros(2)

    @property
    def calibrated(self) -> bool:
        return self.reference is not None

    def update(self, tactile: np.ndarray, t: float | None = None) -> bool:
        """Feed one frame (2, 16, 16) taken at time ``t`` (s); True once contact is detected."""
        means = np.asarray(tactile, dtype=float).reshape(2, -1).mean(axis=1)
        dt = self.config.sample_period if t is None or self._t is None else max(t - self._t, 0.0)
        self._t = t
        if self.reference is None:
            self._cal.append(means)
            if len(self._cal) >= self.config.calibration_samples:
                self.reference = np.median(self._cal, axis=0)
            return False
        self.last_change = means - self.reference
        rise = self.last_change > self.config.threshold
        drop = self.last_change < -self.config.slip_threshold
        self._hits = self._hits + 1 if np.any(rise) else 0
        self._slips = self._slips + 1 if np.any(drop) else 0
        self.slipped = self.slipped or self._slips >= self.config.consecutive
        tau = self.config.drift_time_constant
        if tau > 0 and not np.any(rise | (self.last_change < -self.config.threshold)):
            self.reference = self.reference + (1.0 - np.exp(-dt / tau)) * self.last_change
        return self._hits >= self.config.consecutive
