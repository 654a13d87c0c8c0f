"""Failure codes of PlaceByTouch and the one table that maps other rooms' errors onto them.

Every failure writes ``<namespace>/error`` (a :class:`Failure`) and fills the result. Estimator
statuses and motion exceptions are translated only here (``from_estimate``, ``from_exception``);
``tests/test_errors.py`` checks that every status and every motion error class has an entry.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from enum import Enum

from estimators.types import Status as EstimateStatus
from motion import errors as motion_errors


class FailureCode(str, Enum):
    INVALID_INPUT = "invalid_input"  # the estimator rejected the observation
    NO_CONTACT = "no_contact"  # nothing touches the pads at estimation time
    LOW_CONFIDENCE = "low_confidence"  # the estimate cannot be trusted (and probing is off)
    UNKNOWN_ESTIMATOR = "unknown_estimator"
    BAD_PARAMETER = "bad_parameter"
    SENSOR_DROPOUT = "sensor_dropout"  # a sensor stream is missing or stale
    SENSOR_INVALID = "sensor_invalid"  # a frame is NaN, out of range, frozen or of the wrong shape
    INFEASIBLE_ALIGNMENT = "infeasible_alignment"  # the object would end above the wrist
    IK_FAILED = "ik_failed"
    PARAMETERISATION_FAILED = "parameterisation_failed"
    LIMITS_VIOLATED = "limits_violated"
    MOTION_FAILED = "motion_failed"  # the robot did not follow the trajectory
    NO_TABLE_CONTACT = "no_table_contact"  # maximum descent travel without contact
    EXCESSIVE_FORCE = "excessive_force"  # the wrist felt more than the force limit during the descent
    OBJECT_SLIPPED = "object_slipped"  # the object moved in the hand
    TILT_UNCORRECTED = "tilt_uncorrected"  # the object still touches with an edge after the allowed corrections
    NOT_SUPPORTED = "not_supported"  # the table does not carry the object: the gripper stays closed
    OBJECT_DROPPED = "object_dropped"  # the object was falling when the gripper opened
    OBJECT_MOVED = "object_moved"  # the re-touch after the release found the object moved or gone
    PLACEMENT_UNCONFIRMED = "placement_unconfirmed"  # the re-touch could not confirm that the object stands
    GRIPPER_NOT_CLEAR = "gripper_not_clear"  # the open gripper still pushes on the object while retreating
    WRONG_FACE = "wrong_face"  # a probe landed the object on a side, not on its smaller face (held)
    TIMEOUT = "timeout"
    PREEMPTED = "preempted"  # a parent (or a ROS cancel) stopped the run
    INTERNAL_ERROR = "internal_error"  # a bug: an exception was caught at the tree boundary


@dataclass(frozen=True)
class Failure:
    """What ``<namespace>/error`` holds."""

    code: FailureCode
    message: str
    phase: str

    def to_dict(self) -> dict:
        d = asdict(self)
        d["code"] = self.code.value
        return d


ESTIMATE_STATUS: dict[EstimateStatus, FailureCode] = {
    EstimateStatus.INVALID_INPUT: FailureCode.INVALID_INPUT,
    EstimateStatus.NO_CONTACT: FailureCode.NO_CONTACT,
    EstimateStatus.LOW_CONFIDENCE: FailureCode.LOW_CONFIDENCE,
}

MOTION_ERRORS: dict[type[motion_errors.MotionError], FailureCode] = {
    motion_errors.InfeasibleTargetError: FailureCode.INFEASIBLE_ALIGNMENT,
    motion_errors.IKNotConvergedError: FailureCode.IK_FAILED,
    motion_errors.LimitsViolatedError: FailureCode.LIMITS_VIOLATED,
    motion_errors.ParameterisationError: FailureCode.PARAMETERISATION_FAILED,
    motion_errors.PlanningCancelled: FailureCode.PREEMPTED,
    motion_errors.MotionError: FailureCode.MOTION_FAILED,
}


def from_estimate(status: EstimateStatus) -> FailureCode:
    """The failure code of a non-ok estimate."""
    return ESTIMATE_STATUS[status]


def from_exception(exc: BaseException) -> FailureCode:
    """Motion errors by their class (most specific first); anything else is a bug."""
    for cls in type(exc).__mro__:
        if cls in MOTION_ERRORS:
            return MOTION_ERRORS[cls]
    return FailureCode.INTERNAL_ERROR
