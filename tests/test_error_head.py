"""The network's error head: fitted on held-out errors, stored in the model file, refuses ambiguity."""

from __future__ import annotations

import numpy as np
import pytest

from estimators.error_head import ERROR_BOUND, ErrorHead, fit_error_head
from estimators.learned import NetworkEstimator
from estimators.model_io import ModelFileError, default_model_path, load_model, save_model
from estimators.sensor_profile import load_sensor_profile
from estimators.types import Observation, Status


def test_fit_separates_features_that_predict_a_large_error():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(2000, 8))
    err = np.where(f[:, 3] > 0.5, rng.uniform(0.3, 1.0, 2000), rng.uniform(0.0, 0.1, 2000))
    head = fit_error_head(f, err)
    p = head.probability(f)
    assert p[f[:, 3] > 0.8].min() > 0.5 and p[f[:, 3] < 0.2].max() < 0.5
    back = ErrorHead.from_dict(head.as_dict())
    np.testing.assert_allclose(back.probability(f), p)
    assert head.bound == ERROR_BOUND
    # nothing to learn: the probability is the base rate everywhere
    flat = fit_error_head(f, np.where(rng.uniform(size=2000) < 0.2, 0.5, 0.05))
    assert np.percentile(np.abs(flat.probability(f) - 0.2), 95) < 0.1


def _model_with_head(tmp_path, head_dict):
    import torch

    from estimators.network import PlacingNet

    torch.manual_seed(0)
    myrmex = load_sensor_profile("myrmex_16x16")
    return save_model(PlacingNet("tactile"), tmp_path / "m.npz", {"error_head": head_dict}, myrmex.layout, myrmex.fingerprint())


def test_estimator_refuses_what_its_head_calls_ambiguous_and_model_files_check_the_head(tmp_path):
    hidden = 128
    sure = {"bound": 0.2, "mean": [0.0] * hidden, "scale": [1.0] * hidden, "weights": [0.0] * hidden, "bias": 10.0}
    path = _model_with_head(tmp_path, sure)
    obs = Observation(np.full((2, 16, 16), 0.3, dtype=np.float32) * np.eye(16)[None], np.eye(3))
    est = NetworkEstimator("tactile", model=path)
    e = est.estimate(obs)
    assert e.status is Status.LOW_CONFIDENCE and "off by more than 0.20 rad" in e.reason and e.extras["error_probability"] > 0.99
    relaxed = NetworkEstimator("tactile", model=path, check_plausibility=False).estimate(obs)
    assert "error_probability" not in relaxed.extras
    # the coarse twin (standing or fallen) answers without the head, with the same axis, and is kept
    coarse = est.coarse()
    c = coarse.estimate(obs)
    assert c.status is Status.OK and "error_probability" not in c.extras and est.coarse() is coarse
    np.testing.assert_allclose(c.R_GO, e.R_GO)
    assert est.estimate(obs).status is Status.LOW_CONFIDENCE  # the original keeps its head
    assert coarse.coarse() is coarse
    with pytest.raises(ValueError, match="max_error_probability"):
        NetworkEstimator("tactile", model=path, max_error_probability=0.0)
    for broken in ({"weights": [0.0] * 3}, {"weights": [float("nan")] * hidden}, {"scale": [0.0] * hidden}):
        bad = _model_with_head(tmp_path, {**sure, **broken})
        with pytest.raises(ModelFileError, match="error_head"):
            load_model(bad)


def test_shipped_tactile_model_has_an_error_head():
    _, meta = load_model(default_model_path("tactile"))
    head = ErrorHead.from_dict(meta["error_head"])
    assert head.bound == ERROR_BOUND and head.weights.shape == (meta["hidden"],)
