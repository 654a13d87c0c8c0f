"""Typed motion errors. Each carries the context a caller needs; callers map the class to their own
failure codes (``place_skill.errors``)."""

from __future__ import annotations


class MotionError(RuntimeError):
    """Base class of every motion planning error."""


class InfeasibleTargetError(MotionError):
    """The requested gripper orientation violates a placing constraint (checked before IK)."""


class IKNotConvergedError(MotionError):
    """No IK seed converged. ``best_error`` is the smallest residual reached (rad + m, summed norms)."""

    def __init__(self, message: str, best_error: float):
        super().__init__(f"{message} (best residual {best_error:.3g})")
        self.best_error = best_error


class LimitsViolatedError(MotionError):
    """A configuration or trajectory exceeds joint position, velocity or acceleration limits."""


class ParameterisationError(MotionError):
    """TOPP-RA could not time-parameterise the path."""


class PlanningCancelled(MotionError):
    """The plan was withdrawn while it ran (``RobotModel.with_own_data(cancelled=...)``): its caller
    no longer wants it, e.g. the behaviour that asked for it was preempted."""
