"""Faults a test or the fault campaign injects into an episode (``SimHarness.add_fault``).

A fault starts at ``start`` s of simulated time after the episode start, or, with ``phase`` set,
``start`` s after that phase of PlaceByTouch began (e.g. ``phase="lower"``), and lasts ``duration``
s. Sensor faults wrap the robot's reads (``PybulletRobot.tactile_filters`` / ``wrench_filters``);
physical faults act on the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motion.rotation import axis_angle
from place_skill.executor import InlineExecutor
from sim_harness.world import R_to_quat, p

PHASE_NAMES = {"estimate": "EstimatePlacingNormal", "align": "AlignObject", "lower": "LowerUntilContact",
               "verify": "VerifyAndCorrect", "release": "ReleaseAndRetract"}


@dataclass
class Fault:
    start: float  # s after the episode start, or after ``phase`` began
    duration: float = float("inf")
    phase: str | None = None

    def __post_init__(self):
        self._t_on: float | None = None

    def due(self, harness, t: float) -> bool:
        if self.phase is None:
            ok = t >= self.start
        else:
            b = _find(harness.root, PHASE_NAMES[self.phase])
            if b is None or b.status.name != "RUNNING":
                return False
            ok = harness.world.time - b._t0 >= self.start
        if ok:
            self._t_on = t
        return ok

    def over(self, harness, t: float) -> bool:
        return self._t_on is not None and t >= self._t_on + self.duration

    def applicable(self, harness) -> bool:
        """Whether the fault means anything at the moment it is due (else it is skipped, not injected)."""
        return True

    def apply(self, harness) -> None: ...

    def clear(self, harness) -> None: ...


def _find(root, name: str):
    for b in root.iterate():
        if b.name == name:
            return b
    return None


@dataclass
class _SensorFault(Fault):
    stream: str = "tactile"  # tactile | wrench

    def _filters(self, harness) -> list:
        return harness.robot.tactile_filters if self.stream == "tactile" else harness.robot.wrench_filters

    def apply(self, harness) -> None:
        self._filter = self.make(harness)
        self._filters(harness).append(self._filter)

    def clear(self, harness) -> None:
        f = self._filters(harness)
        if self._filter in f:
            f.remove(self._filter)

    def make(self, harness): ...


@dataclass
class SensorDropout(_SensorFault):
    """The stream stops (reads return None)."""

    def make(self, harness):
        return lambda frame, t: None


@dataclass
class NoiseBurst(_SensorFault):
    """Gaussian noise of ``std`` on every taxel (or wrench component)."""

    std: float = 0.05
    seed: int = 0

    def make(self, harness):
        rng = np.random.default_rng(self.seed)
        if self.stream == "tactile":
            return lambda f, t: np.clip(f + self.std * rng.standard_normal(f.shape), 0, 1).astype(np.float32)
        return lambda f, t: f + self.std * rng.standard_normal(f.shape)


@dataclass
class Spike(_SensorFault):
    """Every frame raised by ``level`` (tactile: on ``pads``, default both)."""

    level: float = 0.05
    pads: tuple[int, ...] = (0, 1)

    def make(self, harness):
        def spike(f, t):
            f = np.array(f, dtype=np.float32 if self.stream == "tactile" else float)
            if self.stream == "tactile":
                for i in self.pads:
                    f[i] = np.clip(f[i] + self.level, 0, 1)
                return f
            return f + self.level

        return spike


@dataclass
class NaNFrames(_SensorFault):
    """Frames with NaN values (a corrupt driver buffer)."""

    def make(self, harness):
        def nan(f, t):
            g = np.array(f, dtype=float)
            g.flat[:: max(1, g.size // 7)] = np.nan
            return g.astype(np.float32) if self.stream == "tactile" else g

        return nan


@dataclass
class FrozenFrames(_SensorFault):
    """The stream repeats the frame it had when the fault began."""

    def make(self, harness):
        held: dict = {}

        def frozen(f, t):
            if "frame" not in held:
                held["frame"] = np.array(f, copy=True)
            return held["frame"].copy()

        return frozen


@dataclass
class ObjectSlip(Fault):
    """The object turns in the hand by ``angle`` rad about the grasp axis y_G (instantly)."""

    angle: float = 0.3
    duration: float = 0.0

    def applicable(self, harness) -> bool:
        """Only an object both pads touch can slip in the hand: turning a released object would be
        a push from outside, not a slip."""
        w = harness.world
        return all(p.getContactPoints(w.object, w.robot, linkIndexB=pad, physicsClientId=w.cid) for pad in w.pads)

    def apply(self, harness) -> None:
        w = harness.world
        T = w.tcp_pose()
        R, pos = w.object_pose()
        Rs = axis_angle(T[:3, 1], self.angle)
        p.resetBasePositionAndOrientation(w.object, list(T[:3, 3] + Rs @ (pos - T[:3, 3])), R_to_quat(Rs @ R), physicsClientId=w.cid)


@dataclass
class GripLoss(Fault):
    """The grip force falls to ``fraction`` of the grasp's (a weakening motor, a slipping grasp)."""

    fraction: float = 0.1

    def applicable(self, harness) -> bool:
        """Only a closed gripper has a grip to lose."""
        return harness.world.fingers.grip_force is not None

    def apply(self, harness) -> None:
        fingers = harness.world.fingers
        self._was = fingers.grip_force
        fingers.close(self._was * self.fraction)

    def clear(self, harness) -> None:
        fingers = harness.world.fingers
        if getattr(self, "_was", None) is not None and fingers.grip_force is not None:
            fingers.close(self._was)


@dataclass
class StuckJoint(Fault):
    """A joint (index into q) stops following commands."""

    joint: int = 4

    def apply(self, harness) -> None:
        harness.robot.stuck_joint = self.joint

    def clear(self, harness) -> None:
        harness.robot.stuck_joint = None
        harness.robot._stuck_value = None


class _FailingExecutor(InlineExecutor):
    """Fails every motion plan (a submission whose first argument is the robot's kinematics) with
    an IK error; runs anything else (the phases' window estimates) at once."""

    def submit(self, fn, /, *args, **kwargs):
        from concurrent.futures import Future

        from motion.errors import IKNotConvergedError
        from motion.kinematics import RobotModel

        if not (args and isinstance(args[0], RobotModel)):
            return super().submit(fn, *args, **kwargs)
        f: Future = Future()
        f.set_exception(IKNotConvergedError("injected IK failure", 1.0))
        return f


@dataclass
class FailingPlanner(Fault):
    """Every motion plan submitted by the phases fails with an IK error."""

    def apply(self, harness) -> None:
        for b in harness.root.iterate():
            if hasattr(b, "executor") and hasattr(b, "phase"):
                b.executor = _FailingExecutor()


class _Raising:
    name = "raising"
    needs_tactile, needs_wrench, needs_mocap = True, False, False

    def __init__(self, layout):
        self.layout = layout

    def estimate(self, obs):
        raise RuntimeError("injected estimator exception")


@dataclass
class RaisingEstimator(Fault):
    """The estimator raises from estimate() (a broken plugin that bypasses the Estimator base)."""

    def apply(self, harness) -> None:
        for b in harness.root.iterate():
            if getattr(b, "phase", None) == "estimate":
                if not callable(getattr(b, "load_estimator", None)):  # a renamed loader would make this fault a no-op
                    raise RuntimeError(f"{b.name} has no load_estimator to replace")
                layout = harness.robot.pad_layout
                b.load_estimator = lambda name, layout=layout: _Raising(layout)


@dataclass
class Preempt(Fault):
    """A parent preempts the tree (terminate(INVALID) on what runs), as a ROS cancel does."""

    def apply(self, harness) -> None:
        harness.preempt()
        harness.preempted = True
