"""A harness option for experiments and tests: an estimator whose answer is turned by a fixed
angle about the grasp axis y_G (the in-plane error of every estimator here), so that
verify-and-correct can be measured against known estimate errors."""

from __future__ import annotations

import estimators
from estimators.base import Estimator
from estimators.types import Estimate, Observation
from motion.rotation import axis_angle


class PerturbedEstimator(Estimator):
    def __init__(self, base: Estimator, angle: float):
        self.base, self.angle = base, float(angle)
        super().__init__(base.layout)
        self.name = f"{base.name}+perturbed{self.angle:+.4f}"
        self.needs_tactile, self.needs_wrench, self.needs_mocap = base.needs_tactile, base.needs_wrench, base.needs_mocap
        self._coarse: PerturbedEstimator | None = None

    def coarse(self) -> Estimator:
        """The base estimator's coarse form, turned by the same angle (the re-touch asks it whether
        the object stands; without this it asked the fine form, whose error head refuses a box
        the table carries). Made once and kept."""
        if self._coarse is None:
            base = self.base.coarse()
            self._coarse = self if base is self.base else PerturbedEstimator(base, self.angle)
        return self._coarse

    def _estimate(self, obs: Observation) -> Estimate:
        e = self.base.estimate(obs)
        if e.R_GO is None:
            return e
        return Estimate(e.status, axis_angle([0.0, 1.0, 0.0], self.angle) @ e.R_GO, e.confidence, e.reason, self.name, e.extras)


def perturbed(name: str, angle: float) -> str:
    """Register ``<name>+perturbed<angle>`` (rad about y_G) and return that name."""
    alias = f"{name}+perturbed{angle:+.4f}"
    estimators.register(alias, lambda **kw: PerturbedEstimator(estimators.create(name, **kw), angle))
    return alias
