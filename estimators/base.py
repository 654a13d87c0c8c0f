"""The estimator interface: ``estimate(observation) -> Estimate``, never raising on bad input.

Capabilities (class attributes) tell the caller what to put in the observation: ``needs_tactile``,
``needs_wrench``, ``needs_mocap``. ``layout`` is the taxel layout the estimator expects (default:
the default sensor profile's); line fits read any layout an observation names.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

from estimators.sensor_profile import PadLayout, default_layout
from estimators.types import Estimate, Observation, Status, check_estimate_rotation, invalid


class Estimator(ABC):
    """Base class. Subclasses implement :meth:`_estimate` on validated input; :meth:`estimate`
    turns any exception into an ``invalid_input`` Estimate with the reason, and refuses to report
    ``ok`` for an output that is not a finite proper rotation."""

    name: str = "estimator"
    needs_wrench: bool = False
    needs_tactile: bool = True
    needs_mocap: bool = False

    def __init__(self, layout: PadLayout | None = None):
        self.layout = layout if layout is not None else default_layout()

    def estimate(self, obs: Observation) -> Estimate:
        try:
            e = self._estimate(obs)
        except Exception as exc:  # a bug or an odd input must never escape into a behaviour tree
            return invalid(f"{type(exc).__name__}: {exc}", self.name)
        if e.status is Status.OK and (why := check_estimate_rotation(e.R_GO)) is not None:
            return invalid(f"estimator output rejected: {why}", self.name)
        return e

    def coarse(self) -> Estimator:
        """This estimator for a coarse question (is the placing axis within ~0.7 rad of vertical,
        i.e. standing against fallen over): without refusals that only guard a finer error bound.
        The base estimator has none and returns itself."""
        return self

    @abstractmethod
    def _estimate(self, obs: Observation) -> Estimate: ...
