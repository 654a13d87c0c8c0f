"""Finger control of the simulated parallel gripper: force-controlled closing with a software mimic
coupling, and a slow position-ramped opening. ``control()`` runs before every physics step.

Each finger joint value q (m) is the distance from G's y = 0 plane to that pad's contact surface.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sim_harness.pb import p

if TYPE_CHECKING:
    from sim_harness.world import SimWorld

MIMIC_STIFFNESS = 3000.0  # N/m on the difference of the finger positions
MIMIC_DAMPING = 20.0  # N s/m
OPEN_SPEED = 0.03  # m/s: a fast opening kicked a standing object over (measured, lipstick)
OPEN_FORCE = 40.0  # N


class Fingers:
    def __init__(self, world: SimWorld):
        self.world = world
        self.joints = world.finger_joints
        self.grip_force: float | None = None
        self._open: list | None = None  # [target (2,), goal, speed, force, at the goal and commanded there]
        self._prev: tuple[float, float] | None = None

    def positions(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.world.robot, self.joints, physicsClientId=self.world.cid)])

    def reset(self, opening: float) -> None:
        """Teleport both fingers to ``opening`` and hold them open there."""
        for j in self.joints:
            p.resetJointState(self.world.robot, j, opening, 0.0, physicsClientId=self.world.cid)
        self.open(opening)

    def close(self, force: float, speed: float = 0.05) -> None:
        """Force control: the fingers close at ``speed`` until each pushes with ``force`` N."""
        w = self.world
        p.setJointMotorControlArray(w.robot, self.joints, p.VELOCITY_CONTROL, targetVelocities=[-speed, -speed],
                                    forces=[force, force], physicsClientId=w.cid)
        self.grip_force, self._open, self._prev = float(force), None, None

    def open(self, opening: float | None = None, force: float = OPEN_FORCE, speed: float = OPEN_SPEED) -> None:
        """Open to ``opening`` per finger (default: the profile's) at ``speed`` m/s: the position
        target ramps from the current opening."""
        goal = self.world.profile.gripper.open if opening is None else opening
        self.grip_force = None
        self._open = [self.positions(), float(goal), float(speed), float(force), False]

    @property
    def opening(self) -> bool:
        return self._open is not None

    def control(self) -> None:
        if self.grip_force is not None:
            self._mimic()
        elif self._open is not None:
            self._ramp()

    def _ramp(self) -> None:
        target, goal, speed, force, held = self._open
        if held:  # the motors keep the last command: sending the same one every step changes nothing
            return
        step = speed * self.world.config.time_step
        target = np.minimum(goal, target + step) if np.all(target <= goal) else np.maximum(goal, target - step)
        self._open[0] = target
        self._open[4] = bool(np.all(target == goal))
        p.setJointMotorControlArray(
            self.world.robot, self.joints, p.POSITION_CONTROL, targetPositions=target.tolist(), forces=[force, force],
            positionGains=[0.2, 0.2], velocityGains=[1.0, 1.0], physicsClientId=self.world.cid,
        )

    def _mimic(self) -> None:
        """Software mimic coupling (real parallel grippers couple their fingers): velocity motors
        close both fingers with the grip force, and a spring-damper on the difference of the finger
        positions pushes the pair back to the palm's centre line, with the reaction on the palm. The
        squeeze stays at the grip force; an off-axis load shifts the pair by load / 3000 N/m.
        (pybullet's JOINT_GEAR constraint, tried first, added up to 15 N of squeeze.)"""
        w = self.world
        (ql, _, _, _), (qr, _, _, _) = p.getJointStates(w.robot, self.joints, physicsClientId=w.cid)
        prev = self._prev if self._prev is not None else (ql, qr)
        e, de = ql - qr, ((ql - qr) - (prev[0] - prev[1])) / w.config.time_step
        self._prev = (ql, qr)
        f = -(MIMIC_STIFFNESS * e + MIMIC_DAMPING * de)  # along +y of the finger frames (= +y_G)
        for link in w.pads:
            p.applyExternalForce(w.robot, link, [0.0, f, 0.0], [0.0, 0.0, 0.0], p.LINK_FRAME, physicsClientId=w.cid)
        p.applyExternalForce(w.robot, w.palm, [0.0, -2.0 * f, 0.0], [0.0, 0.0, w.profile.gripper.tcp_from_palm],
                             p.LINK_FRAME, physicsClientId=w.cid)
