"""Failure codes the behaviours write to the blackboard (``<namespace>/error``)."""

from __future__ import annotations

from enum import Enum


class FailureCode(str, Enum):
    INVALID_INPUT = "invalid_input"  # the estimator rejected the observation
    NO_CONTACT = "no_contact"  # nothing touches the pads at estimation time
    LOW_CONFIDENCE = "low_confidence"  # the estimate cannot be trusted
    UNKNOWN_ESTIMATOR = "unknown_estimator"
    BAD_PARAMETER = "bad_parameter"
    SENSOR_DROPOUT = "sensor_dropout"  # a sensor stream is missing or stale
    INFEASIBLE_ALIGNMENT = "infeasible_alignment"  # the object would end above the wrist
    IK_FAILED = "ik_failed"
    PARAMETERISATION_FAILED = "parameterisation_failed"
    LIMITS_VIOLATED = "limits_violated"
    MOTION_FAILED = "motion_failed"  # the robot did not follow the trajectory
    NO_TABLE_CONTACT = "no_table_contact"  # maximum descent travel without contact
    OBJECT_SLIPPED = "object_slipped"  # the pads' pressure dropped suddenly during the descent
    TIMEOUT = "timeout"
    INTERNAL_ERROR = "internal_error"  # a bug: an exception was caught at the tree boundary
