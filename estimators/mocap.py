"""The motion-capture oracle (the paper's OptiTrack baseline): R^G_O' = R^G_W R^W_O' from tracking."""

from __future__ import annotations

import numpy as np

from estimators.base import Estimator
from estimators.types import Estimate, Observation, Status, check_rotation, invalid, validate


class MocapEstimator(Estimator):
    name = "mocap"
    needs_tactile = False
    needs_mocap = True

    def _estimate(self, obs: Observation) -> Estimate:
        if (why := validate(obs, self.layout, need_tactile=False)) is not None:
            return invalid(why, self.name)
        if obs.mocap_R_WO is None:
            return invalid("mocap dropout: no tracking data for the object", self.name)
        if (why := check_rotation(obs.mocap_R_WO, "mocap_R_WO")) is not None:
            return invalid(why, self.name)
        R = np.asarray(obs.R_WG, dtype=float).T @ np.asarray(obs.mocap_R_WO, dtype=float)
        return Estimate(Status.OK, R, 1.0, "", self.name)
