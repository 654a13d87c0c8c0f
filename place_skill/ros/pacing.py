"""When the ROS skill node's timer tick runs the tree with ``tick_on_new_pads`` (opt-in, off by
default: docs/ros.md says what it costs): on a new pair of pad images.

The phases' rules count frames (a pad dip held for two frames, five frames of agreement at a
contact, the loose-grip test's first frames), so one message read by two ticks would count twice:
measured over ROS with the tree and the pads both at 100 Hz, 6.2 % of the ticks re-read the
previous tick's images (docs/ros.md). A tick therefore runs only once *both* pads sent an image
since the previous one; a tree faster than the pads ticks at the pads' rate. When no new pair
has come for ``wait`` seconds the tree ticks on every timer tick again, on what it has, until a
new pair comes: a stale or missing stream is then noticed and answered by the phases (their own
age limits and ``sensor_wait``), and the wrist's force limit is watched at the tree's rate.
:class:`TickCount` counts, independently of the pacer, the ticks that re-read images; the pacer
counts the ticks it let through after the wait (``waited``): only those may re-read.
"""

from __future__ import annotations

FRAME_WAIT = 0.05  # s without a new pair of pad images after which the tree ticks on old ones


class PadPacer:
    """Feed it the pads' image counts and the clock at every timer tick (``due``); reset per run."""

    def __init__(self, wait: float = FRAME_WAIT):
        if not wait > 0:
            raise ValueError("wait must be positive")
        self.wait = float(wait)
        self.reset()

    def reset(self) -> None:
        """A new run: its first tick is due whatever the pads did."""
        self._last: tuple[int, int] | None = None
        self._fresh_at = 0.0  # when the last tick on a new pair ran
        self.waited = 0  # ticks let through on old images, after ``wait`` without a new pair

    def due(self, received: tuple[int, int], now: float) -> bool:
        """True if the tree should tick now. ``received``: images accepted so far (left, right);
        ``now``: the node's clock (s)."""
        last = self._last
        fresh = last is None or (received[0] > last[0] and received[1] > last[1])
        if not fresh and 0.0 <= now - self._fresh_at < self.wait:
            return False
        self._last = (int(received[0]), int(received[1]))
        if fresh or now < self._fresh_at:  # (a clock that went back: tick, and wait from now)
            self._fresh_at = now
        else:
            self.waited += 1
        return True


class TickCount:
    """Ticks of a run and how many of them read a pad image an earlier tick had read."""

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.ticks, self.repeated = 0, 0
        self._last: tuple[int, int] | None = None

    def tick(self, received: tuple[int, int]) -> None:
        """Call once per tree tick with the pads' image counts at that tick."""
        if self._last is not None and min(received) > 0 and (received[0] <= self._last[0] or received[1] <= self._last[1]):
            self.repeated += 1
        self._last = (int(received[0]), int(received[1]))
        self.ticks += 1
