"""Faults a test can inject into an episode at a simulated time (via ``SimHarness.add_fault``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motion.rotation import axis_angle
from sim_harness.world import R_to_quat, p


@dataclass
class Fault:
    start: float  # s of simulated time after the episode start
    duration: float = float("inf")

    def apply(self, harness) -> None: ...

    def clear(self, harness) -> None: ...


@dataclass
class SensorDropout(Fault):
    """The tactile stream stops (reads return None)."""

    def apply(self, harness) -> None:
        harness.robot.tactile_dropout = True

    def clear(self, harness) -> None:
        harness.robot.tactile_dropout = False


@dataclass
class NoiseBurst(Fault):
    std: float = 0.05

    def apply(self, harness) -> None:
        harness.robot.tactile_noise = self.std

    def clear(self, harness) -> None:
        harness.robot.tactile_noise = 0.0


@dataclass
class ObjectSlip(Fault):
    """The object turns in the hand by ``angle`` rad about the grasp axis y_G (instantly)."""

    angle: float = 0.3
    duration: float = 0.0

    def apply(self, harness) -> None:
        w = harness.world
        T = w.tcp_pose()
        R, pos = w.object_pose()
        Rs = axis_angle(T[:3, 1], self.angle)
        newR = Rs @ R
        newp = T[:3, 3] + Rs @ (pos - T[:3, 3])
        p.resetBasePositionAndOrientation(w.object, list(newp), R_to_quat(newR), physicsClientId=w.cid)


@dataclass
class StuckJoint(Fault):
    """A joint (index into q) stops following commands."""

    joint: int = 4

    def apply(self, harness) -> None:
        harness.robot.stuck_joint = self.joint

    def clear(self, harness) -> None:
        harness.robot.stuck_joint = None
        harness.robot._stuck_value = None


__all__ = ["Fault", "NoiseBurst", "ObjectSlip", "SensorDropout", "StuckJoint", "np"]
