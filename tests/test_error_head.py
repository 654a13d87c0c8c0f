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


def _model_with_head(tmp_path, head_dict, **meta):
    import torch

    from estimators.network import PlacingNet

    torch.manual_seed(0)
    myrmex = load_sensor_profile("myrmex_16x16")
    return save_model(PlacingNet("tactile"), tmp_path / "m.npz", {"error_head": head_dict, **meta}, myrmex.layout,
                      myrmex.fingerprint())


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


def test_shipped_tactile_models_have_an_error_head():
    from place_skill.robot_profile import load_robot_profile

    panda = load_robot_profile("panda").estimator_kwargs()["tactile"]["model"]
    for path in (default_model_path("tactile"), panda):
        _, meta = load_model(path)
        head = ErrorHead.from_dict(meta["error_head"])
        assert head.bound == ERROR_BOUND and head.weights.shape == (meta["hidden"],), path


def _dataset_for(net, tmp_path, seed, n=400):
    """A dataset file on which ``net`` is right on half the samples and far off on the others."""
    from estimators.sensor_profile import load_sensor_profile
    from sim_harness.dataset import ARRAYS, FORMAT_VERSION, Dataset

    rng = np.random.default_rng(seed)
    tactile = (rng.uniform(size=(n, 2, 16, 16)) * (rng.uniform(size=(n, 2, 16, 16)) > 0.7)).astype(np.float32)
    R_WG = np.repeat(np.eye(3)[None], n, axis=0)
    z_est = net(tactile, None)[:, :, 2].astype(float)
    z_gt = z_est.copy()
    z_gt[n // 2:] = -z_est[n // 2:]  # pi off
    arrays = {k: np.zeros((n, *(shape or ())), dtype=dt) for k, (shape, dt) in ARRAYS.items() if shape is not None}
    arrays.update(tactile=tactile, R_WG=R_WG, z_gt=z_gt, q=np.zeros((n, 7)))
    myrmex = load_sensor_profile("myrmex_16x16")
    meta = {"format_version": FORMAT_VERSION, "seed": seed, "sensor": myrmex.fingerprint()}
    return Dataset(arrays, np.array(["cylinder"] * n), meta).save(tmp_path / f"d{seed}.npz")


def test_fit_head_cli_gives_a_model_a_head_on_fresh_data_and_refuses_its_training_seed(tmp_path, capsys):
    import json

    from apps.cli import main

    path = _model_with_head(tmp_path, None, dataset={"seed": 0})  # no head; trained on data of seed 0
    net, meta = load_model(path)
    assert meta["_error_head"] is None
    data = _dataset_for(net, tmp_path, seed=3)
    out = tmp_path / "with_head.npz"
    assert main(["fit-head", "--model", str(path), "--data", str(data), "--out", str(out), "--json"]) == 0
    stats = json.loads(capsys.readouterr().out)
    assert abs(stats["share_above_bound"] - 0.5) < 1e-9 and stats["share_refused"] > 0.3
    net2, meta2 = load_model(out)
    assert isinstance(meta2["_error_head"], ErrorHead) and meta2["error_head_fitted_on"]["seed"] == 3
    for k, w in net.w.items():  # the weights are copied unchanged
        np.testing.assert_array_equal(net2.w[k], w)
    # refusals: existing output without --force, the training data's seed, a dataset of one side only
    assert main(["fit-head", "--model", str(path), "--data", str(data), "--out", str(out)]) == 2
    assert "argument --out" in capsys.readouterr().err
    trained = _dataset_for(net, tmp_path, seed=0)
    assert main(["fit-head", "--model", str(path), "--data", str(trained), "--out", str(tmp_path / "x.npz")]) == 2
    assert "training data's seed" in capsys.readouterr().err
    one_sided = _dataset_for(net, tmp_path, seed=4, n=200)
    with np.load(one_sided) as z:  # every estimate right: nothing to learn from
        d = {k: z[k] for k in z.files}
    d["z_gt"] = net(d["tactile"], None)[:, :, 2].astype(float)
    np.savez(one_sided, **d)
    assert main(["fit-head", "--model", str(path), "--data", str(one_sided), "--out", str(tmp_path / "x.npz")]) == 2
    assert "on each side" in capsys.readouterr().err
    assert not (tmp_path / "x.npz").exists()
