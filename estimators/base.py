"""The estimator interface: ``estimate(observation) -> Estimate``, never raising on bad input."""

from __future__ import annotations

from abc import ABC, abstractmethod

from estimators.types import Estimate, Observation, invalid


class Estimator(ABC):
    """Base class. Subclasses implement :meth:`_estimate` on validated input; :meth:`estimate`
    turns any exception into an ``invalid_input`` Estimate with the reason."""

    name: str = "estimator"
    needs_wrench: bool = False
    needs_tactile: bool = True

    def estimate(self, obs: Observation) -> Estimate:
        try:
            return self._estimate(obs)
        except Exception as exc:  # a bug or an odd input must never escape into a behaviour tree
            return invalid(f"{type(exc).__name__}: {exc}", self.name)

    @abstractmethod
    def _estimate(self, obs: Observation) -> Estimate: ...
