"""NetworkEstimator: the paper's CNN in its three variants behind the Estimator interface."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from estimators.base import Estimator
from estimators.model_io import default_model_path, load_model
from estimators.types import Estimate, Observation, Status, has_contact, invalid, validate


class NetworkEstimator(Estimator):
    """variant: tactile | tactile_ft | ft. ``model``: path of a model file (default: shipped one).
    ``contact_threshold``: a tactile variant reports ``no_contact`` when no taxel exceeds it.
    ``max_coverage``: when both pads are in contact over more than this fraction of their taxels,
    a flat face larger than the pad covers them and normal pressure holds no trace of the object's
    axis; the estimate is then ``low_confidence`` (a network always answers something)."""

    def __init__(self, variant: str = "tactile", model: str | Path | None = None, contact_threshold: float = 0.02,
                 max_coverage: float = 0.9):
        self.name = variant
        self.model_path = Path(model) if model is not None else default_model_path(variant)
        self.net, self.meta = load_model(self.model_path, variant)
        self.needs_tactile = variant != "ft"
        self.needs_wrench = variant != "tactile"
        self.contact_threshold = contact_threshold
        self.max_coverage = max_coverage
        torch.set_num_threads(1)  # one observation at a time: threads only add latency

    def _estimate(self, obs: Observation) -> Estimate:
        if (why := validate(obs, need_tactile=True, need_wrench=self.needs_wrench)) is not None:
            return invalid(why, self.name)
        if self.needs_tactile and not has_contact(obs.tactile, self.contact_threshold):
            return Estimate(Status.NO_CONTACT, reason=f"no taxel above {self.contact_threshold}", estimator=self.name)
        with torch.inference_mode():
            t = torch.as_tensor(np.asarray(obs.tactile, dtype=np.float32))[None]
            w = None if obs.wrench is None else torch.as_tensor(np.asarray(obs.wrench, dtype=np.float32))[None]
            R = self.net(t, w)[0].double().numpy()
        if self.needs_tactile:
            coverage = (np.asarray(obs.tactile).reshape(2, -1) > self.contact_threshold).mean(axis=1)
            if coverage.min() > self.max_coverage:
                return Estimate(
                    Status.LOW_CONFIDENCE, R, float(1 - coverage.min()),
                    f"contact covers {100 * coverage.min():.0f} % of both pads: a face larger than the pad leaves no axis to read",
                    self.name,
                )
        return Estimate(Status.OK, R, None, "", self.name)
