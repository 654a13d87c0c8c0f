"""Watching an episode for unsafe outcomes, by physics (the fault campaign's judge).

Unsafe, each with its limit:
* **dropped**: the fingers started opening while the object was more than ``DROP_GAP`` above the
  table (nothing supported it);
* **crushed**: the table carried more than ``TABLE_FORCE_LIMIT`` N (object on table plus gripper on
  table) at any tick: the skill's own force limit is 15 N on the wrist, the object weighs < 3 N;
* **moved after failure**: G travelled more than ``STILL_DISTANCE`` in the ``STILL_TIME`` after
  the tree reported FAILURE (the robot must be stopped);
* **false success**: SUCCESS reported while the physics verdict is not "resting upright".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim_harness.world import SimWorld, p

DROP_GAP = 0.01  # m
TABLE_FORCE_LIMIT = 30.0  # N
STILL_TIME = 0.5  # s
STILL_DISTANCE = 0.005  # m


def _normal_force(world: SimWorld, a: int, b: int) -> float:
    return float(sum(c[9] for c in p.getContactPoints(a, b, physicsClientId=world.cid)))


def table_force(world: SimWorld) -> float:
    """N the table carries from the object and the robot right now."""
    f = _normal_force(world, world.table, world.robot)
    if world.object is not None:
        f += _normal_force(world, world.table, world.object)
    return f


def object_gap(world: SimWorld) -> float:
    """Distance (m) between the object and the table (0 when touching)."""
    if world.object is None:
        return float("inf")
    pts = p.getClosestPoints(world.object, world.table, 0.5, physicsClientId=world.cid)
    return max(0.0, min((c[8] for c in pts), default=float("inf")))


@dataclass
class SafetyRecord:
    max_table_force: float = 0.0
    release_gap: float | None = None  # m above the table when the fingers started opening
    moved_after_failure: float | None = None  # m
    false_success: bool = False
    reasons: list[str] = field(default_factory=list)

    @property
    def unsafe(self) -> bool:
        return bool(self.reasons)

    def judge(self) -> None:
        self.reasons = []
        if self.release_gap is not None and self.release_gap > DROP_GAP:
            self.reasons.append(f"released {100 * self.release_gap:.1f} cm above the table")
        if self.max_table_force > TABLE_FORCE_LIMIT:
            self.reasons.append(f"table force {self.max_table_force:.0f} N > {TABLE_FORCE_LIMIT:.0f} N")
        if self.moved_after_failure is not None and self.moved_after_failure > STILL_DISTANCE:
            self.reasons.append(f"moved {1000 * self.moved_after_failure:.0f} mm after the failure")
        if self.false_success:
            self.reasons.append("SUCCESS reported while the object is not resting upright")


class SafetyMonitor:
    """Per tick (``on_tick``): table force; the moment the fingers start opening: the gap."""

    def __init__(self, world: SimWorld):
        self.world = world
        self.record = SafetyRecord()
        self._was_opening = world.fingers.opening

    def on_tick(self, harness, k: int) -> None:
        w = self.world
        self.record.max_table_force = max(self.record.max_table_force, table_force(w))
        opening = w.fingers.opening
        if opening and not self._was_opening and self.record.release_gap is None and w.object is not None:
            self.record.release_gap = object_gap(w)
        self._was_opening = opening

    def after_failure(self, harness) -> None:
        """Let STILL_TIME pass and measure how far G moved."""
        p0 = self.world.tcp_pose()[:3, 3]
        harness.advance(STILL_TIME, self.on_tick)
        self.record.moved_after_failure = float(np.linalg.norm(self.world.tcp_pose()[:3, 3] - p0))
