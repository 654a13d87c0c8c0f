"""Estimators of the object's placing frame R^G_O' from tactile images and/or wrist F/T.

Pure room: numpy and torch only. ``create(name)`` builds one by name (see ``registry``)."""

from estimators.base import Estimator
from estimators.registry import UnknownEstimatorError, available, create, is_available, register
from estimators.types import Estimate, Observation, Status

__all__ = ["Estimate", "Estimator", "Observation", "Status", "UnknownEstimatorError", "available", "create", "is_available", "register"]
