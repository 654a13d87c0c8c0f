"""Slip detection while lowering: the alignment's slip check, repeated in free air.

The alignment re-estimates the placing normal once it has settled (``AlignObject``); nothing
looked at the grasp again until the table was touched, so an object that turned in the hand on the
way down was lowered tilted, released and fell (measured: mocap, cylinder, a 0.4 rad slip 0.1 s
into the descent: a 61 N impact). :class:`SlipWatch` keeps the last ``SLIP_WINDOW`` frames of the
descent and every ``SLIP_CHECK_PERIOD`` s re-estimates the placing normal in G on them with the
run's estimator (:func:`estimators.window.window_estimate`: per-taxel median, halves that must
agree). A slip is sudden: a trusted window more than ``slip_threshold`` rad from the previous
trusted one, at most ``SLIP_MAX_GAP`` s earlier. Comparing with the descent's first window instead
misfired: under the realistic pads the network's estimate of a cylinder that did not move (its
tilt stayed 1.6-1.8 deg) drifted by 1.28 rad over 1.25 s, through two unsteady windows. A window
that is not ``ok`` (e.g. one spanning the slip itself) decides nothing; after a longer gap the
next trusted window starts the comparison afresh. Cost: one window estimate every 25 ticks (the
whole window and its halves: three network passes, 5.7 ms with the tactile network on the
2026-12-22 host), on the phase's executor: off the tick on a robot (docs/design.md 25), at once in
simulation; the other ticks only store the frame (the gripper's
orientation and the motion capture, which the estimate takes from the newest frame only, are
read at the check).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from concurrent.futures import Executor, Future

import numpy as np

from estimators.base import Estimator
from estimators.sensor_profile import PadLayout
from estimators.types import Observation
from estimators.window import window_estimate
from place_skill.executor import InlineExecutor

SLIP_WINDOW = 10  # frames per re-estimate (0.1 s at 100 Hz)
SLIP_CHECK_PERIOD = 0.25  # s between re-estimates
SLIP_MAX_GAP = 0.6  # s: trusted windows further apart (more than one unsteady window between) are not compared


class SlipWatch:
    """``update`` each free-air frame; it returns the angle (rad) the placing normal jumped by in G
    between two trusted windows once that exceeds ``threshold``, else None. ``largest`` is the
    largest jump seen. ``layout``: the robot's pad layout."""

    def __init__(self, estimator: Estimator, threshold: float, max_jump: float, layout: PadLayout | None = None,
                 executor: Executor | None = None):
        self.estimator, self.threshold, self.max_jump, self.layout = estimator, threshold, max_jump, layout
        self.executor = InlineExecutor() if executor is None else executor  # where the window estimate runs
        self.frames: deque[tuple[np.ndarray, np.ndarray | None]] = deque(maxlen=SLIP_WINDOW)  # (tactile, wrench)
        self.last: tuple[float, np.ndarray] | None = None  # (time, z_p_G) of the last trusted window
        self.largest = 0.0
        self._checked_at: float | None = None
        self._pending: tuple[float, Future] | None = None  # (time of the check, its window estimate)

    def restart_window(self) -> None:
        """Forget the frames, the last window and a check under way (after a press that touched
        something): the comparison starts afresh."""
        self.frames.clear()
        self.last, self._pending = None, None

    def update(self, tactile: np.ndarray, wrench: np.ndarray | None, now: float,
               pose: Callable[[], tuple[np.ndarray, np.ndarray | None]]) -> float | None:
        """One frame (tactile (2, rows, columns), wrench (6,) or None, time s). ``pose()`` gives
        (R^W_G, the motion capture's R^W_O' or None) and is called only when a check is due."""
        self.frames.append((tactile, wrench))
        due = self._checked_at is None or now - self._checked_at >= SLIP_CHECK_PERIOD
        if self._pending is None and len(self.frames) >= SLIP_WINDOW and due:
            R_WG, mocap = pose()
            if self.estimator.needs_mocap and mocap is None:
                return None
            self._checked_at = now
            window = [Observation(t, R_WG, w, now, mocap, self.layout) for t, w in self.frames]
            self._pending = (now, self.executor.submit(window_estimate, self.estimator, window, self.max_jump))
        return self._judge()

    def _judge(self) -> float | None:
        """The check under way, once its estimate is in (at once with an inline executor; a few
        ticks later on a robot's planning thread, whose window estimate then does not hold up the
        tick: ~6 ms). An estimator's error is raised here, into the phase, which codes it."""
        if self._pending is None or not self._pending[1].done():
            return None
        (at, future), self._pending = self._pending, None
        again = future.result()
        if not again.ok:
            return None
        last, self.last = self.last, (at, again.z_p_G)
        if last is None or at - last[0] > SLIP_MAX_GAP + 1e-6:
            return None
        angle = float(np.arccos(np.clip(again.z_p_G @ last[1], -1.0, 1.0)))
        self.largest = max(self.largest, angle)
        return angle if angle > self.threshold else None
