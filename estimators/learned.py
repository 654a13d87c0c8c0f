"""NetworkEstimator: the paper's CNN in its three variants behind the Estimator interface.

A network always answers something; this one reports ``ok`` only for inputs like those it was
trained on. Checks, in order: the observation fits the sensor layout recorded in the model file;
some taxel is in contact (``no_contact`` otherwise); both pads feel the object (a dead or
one-sided pad is ``low_confidence``); the contact does not cover both pads (a face larger than the
pad leaves no axis to read); each pad's pattern is within the training data's bounds (lit taxels,
largest contact patch: :mod:`estimators.plausibility`); the last hidden layer's Mahalanobis
distance from the training set stays within the model's ``ood_threshold`` (its 99.5th percentile
on the training data).
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from estimators.base import Estimator
from estimators.error_head import MAX_ERROR_PROBABILITY
from estimators.model_io import default_model_path, load_model
from estimators.plausibility import PatternBounds
from estimators.types import Estimate, Observation, Status, has_contact, invalid, validate


class NetworkEstimator(Estimator):
    """variant: tactile | tactile_ft | ft. ``model``: path of a model file (default: shipped one).
    ``contact_threshold``: a tactile variant reports ``no_contact`` when no taxel exceeds it.
    ``max_coverage``: fraction of both pads in contact above which the estimate is refused.
    ``max_error_probability``: with a model that has an error head (``estimators.error_head``), an
    estimate whose probability of being off by more than the head's bound exceeds this is refused."""

    def __init__(self, variant: str = "tactile", model: str | Path | None = None, contact_threshold: float = 0.02,
                 max_coverage: float = 0.9, check_plausibility: bool = True, max_error_probability: float = MAX_ERROR_PROBABILITY):
        if not 0.0 < max_error_probability <= 1.0:
            raise ValueError(f"max_error_probability must lie in (0, 1], got {max_error_probability}")
        self.name = variant
        self.model_path = Path(model) if model is not None else default_model_path(variant)
        self.net, self.meta = load_model(self.model_path, variant)
        super().__init__(self.meta["_layout"])
        self.sensor = self.meta.get("sensor", {})
        self.needs_tactile = variant != "ft"
        self.needs_wrench = variant != "tactile"
        self.contact_threshold = contact_threshold
        self.max_coverage = max_coverage
        self.ood_threshold = self.meta.get("ood_threshold") if check_plausibility else None
        pb = self.meta.get("pattern_bounds")
        self.pattern_bounds = PatternBounds.from_dict(pb) if (pb and check_plausibility and self.needs_tactile) else None
        self.error_head = self.meta["_error_head"] if check_plausibility else None
        self.max_error_probability = max_error_probability
        self._coarse: NetworkEstimator | None = None  # made by coarse() when first asked

    def coarse(self) -> NetworkEstimator:
        """A copy without the error head (it guards the head's 0.2 rad bound, far finer than telling a
        standing object from a fallen one); every other check stays. Made once and kept."""
        if self.error_head is None:
            return self
        if self._coarse is None:
            twin = copy.copy(self)
            twin.error_head = None
            self._coarse = twin
        return self._coarse

    def _refuse(self, R: np.ndarray | None, conf: float | None, reason: str, extras: dict | None = None) -> Estimate:
        return Estimate(Status.LOW_CONFIDENCE, R, conf, reason, self.name, extras or {})

    def _estimate(self, obs: Observation) -> Estimate:
        if (why := validate(obs, self.layout, need_tactile=self.needs_tactile, need_wrench=self.needs_wrench)) is not None:
            return invalid(why, self.name)
        if self.needs_tactile:
            pads = np.asarray(obs.tactile, dtype=np.float32)
            if not has_contact(pads, self.contact_threshold):
                return Estimate(Status.NO_CONTACT, reason=f"no taxel above {self.contact_threshold}", estimator=self.name)
        t = pads[None] if self.needs_tactile else None
        w = None if obs.wrench is None else np.asarray(obs.wrench, dtype=np.float32)[None]
        feats = self.net.features(t, w)
        R = self.net.rotation(feats)[0].astype(float)
        dist = float(self.net.mahalanobis(feats)[0])
        if self.needs_tactile:
            on = pads.reshape(2, -1) > self.contact_threshold
            dead = [p for p, n in zip(("left", "right"), on.sum(axis=1), strict=True) if n == 0]
            if dead:
                return self._refuse(R, 0.0, f"the {dead[0]} pad feels nothing: a dead pad or a one-sided contact gives no reliable axis")
            coverage = on.mean(axis=1)
            if coverage.min() > self.max_coverage:
                return self._refuse(R, float(1 - coverage.min()),
                                    f"contact covers {100 * coverage.min():.0f} % of both pads: a face larger than the pad leaves no axis to read")
            if self.pattern_bounds is not None and (why := self.pattern_bounds.check(pads)) is not None:
                return self._refuse(R, 0.0, why)
        confidence = None
        if self.ood_threshold is not None:
            confidence = float(np.clip(1.0 - dist / (2.0 * self.ood_threshold), 0.0, 1.0))
            if dist > self.ood_threshold:
                return self._refuse(R, confidence, f"input unlike the training data (feature distance {dist:.1f} > {self.ood_threshold:.1f})")
        extras = {"feature_distance": dist}
        if self.error_head is not None:
            p_err = float(self.error_head.probability(feats)[0])
            extras["error_probability"] = p_err
            if p_err > self.max_error_probability:
                return self._refuse(R, confidence, f"the network expects to be off by more than {self.error_head.bound:.2f} "
                                                   f"rad here (p = {p_err:.2f}): an ambiguous pattern", extras)
        return Estimate(Status.OK, R, confidence, "", self.name, extras)
