"""Estimators: network pieces, baselines, mocap, registry, bad input, shipped models, training."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

import estimators
from estimators.linefit import HoughEstimator, PCAEstimator
from estimators.model_io import ModelFileError, default_model_path, load_model, save_model
from estimators.network import PlacingNet, angular_loss, gram_schmidt
from estimators.sensor_profile import load_sensor_profile
from estimators.types import Observation, Status
from motion.rotation import angular_error, axis_angle

EYE = np.eye(3)


def test_gram_schmidt_gives_proper_rotations():
    torch.manual_seed(0)
    R = gram_schmidt(torch.randn(500, 6, dtype=torch.float64))
    eye = torch.eye(3, dtype=torch.float64).expand(500, 3, 3)
    assert torch.allclose(R.transpose(1, 2) @ R, eye, atol=1e-9)
    assert torch.allclose(torch.linalg.det(R), torch.ones(500, dtype=torch.float64), atol=1e-9)


def test_loss_equals_angle_between_normals():
    rng = np.random.default_rng(0)
    R_GO = torch.tensor(np.stack([axis_angle(rng.normal(size=3), rng.uniform(0, np.pi)) for _ in range(200)]))
    R_WG = torch.tensor(np.stack([axis_angle(rng.normal(size=3), rng.uniform(0, np.pi)) for _ in range(200)]))
    z = torch.tensor(rng.normal(size=(200, 3)))
    z = z / z.norm(dim=1, keepdim=True)
    loss = angular_loss(R_GO, R_WG, z).numpy()
    ref = [angular_error(a, b, c) for a, b, c in zip(R_WG.numpy(), R_GO.numpy(), z.numpy(), strict=True)]
    assert np.allclose(loss, ref, atol=1e-5)
    # safe at +-1: finite value and gradient
    R = torch.eye(3, dtype=torch.float64)[None].requires_grad_(True)
    for zz in ([0, 0, 1.0], [0, 0, -1.0]):
        loss = angular_loss(R, torch.eye(3, dtype=torch.float64)[None], torch.tensor([zz], dtype=torch.float64))
        loss.sum().backward()
        assert torch.isfinite(loss).all() and torch.isfinite(R.grad).all()


def line_images(theta: float, width: float = 0.8, offset=(0.0, 0.0)) -> np.ndarray:
    """Synthetic band along z_p^G = (-sin t, 0, -cos t) through the pad centre, both pads."""
    idx = np.arange(16)
    X, Z = np.meshgrid((idx - 7.5) + offset[0], (7.5 - idx) + offset[1])
    d = np.array([-np.sin(theta), -np.cos(theta)])
    dist = np.abs(X * d[1] - Z * d[0])
    left = 0.6 * np.exp(-0.5 * (dist / width) ** 2)
    return np.stack([left, np.fliplr(left)]).astype(np.float32)


@pytest.mark.parametrize("est", [PCAEstimator(), HoughEstimator()], ids=["pca", "hough"])
def test_baselines_recover_line_angles(est):
    for deg in np.linspace(-80, 80, 33):
        th = np.radians(deg)
        e = est.estimate(Observation(line_images(th, width=0.35, offset=(0.3, -0.6)), EYE))
        assert e.status is Status.OK, (deg, e.reason)
        want = np.array([-np.sin(th), 0, -np.cos(th)])
        assert np.degrees(np.arccos(np.clip(e.z_p_G @ want, -1, 1))) < 2.0, deg
        assert np.allclose(e.R_GO.T @ e.R_GO, EYE) and np.linalg.det(e.R_GO) == pytest.approx(1)


@pytest.mark.parametrize("est", [PCAEstimator(), HoughEstimator()], ids=["pca", "hough"])
def test_baselines_refuse_patterns_without_an_axis(est):
    full = np.full((2, 16, 16), 0.3, dtype=np.float32)
    blob = np.zeros((2, 16, 16), dtype=np.float32)
    blob[:, 6:10, 6:10] = 0.5
    for img in (full, blob):
        e = est.estimate(Observation(img, EYE))
        assert e.status is Status.LOW_CONFIDENCE and e.reason
    assert est.estimate(Observation(np.zeros((2, 16, 16), np.float32), EYE)).status is Status.NO_CONTACT


GOOD = line_images(0.3)


@pytest.mark.parametrize(
    "obs, reason",
    [
        (Observation(GOOD[0], EYE), "shape"),
        (Observation(np.where(GOOD > 0.5, np.nan, GOOD), EYE), "NaN"),
        (Observation(np.where(GOOD > 0.5, np.inf, GOOD), EYE), "NaN or infinite"),
        (Observation(GOOD * 3, EYE), "[0, 1]"),
        (Observation(GOOD - 0.5, EYE), "[0, 1]"),
        (Observation(GOOD, EYE * 2), "proper rotation"),
        (Observation(GOOD, np.ones(3)), "(3, 3)"),
        (Observation("junk", EYE), "not numeric"),
    ],
)
@pytest.mark.parametrize("name", ["tactile", "tactile_ft", "pca", "hough"])
def test_bad_input_gives_invalid_input_with_reason(name, obs, reason):
    est = estimators.create(name)
    wrench = np.zeros(6) if est.needs_wrench else None
    obs = Observation(obs.tactile, obs.R_WG, wrench)
    e = est.estimate(obs)
    assert e.status is Status.INVALID_INPUT and reason in e.reason and e.R_GO is None


def test_no_contact_and_missing_or_bad_wrench():
    zero = Observation(np.zeros((2, 16, 16), np.float32), EYE, np.zeros(6))
    for name in ("tactile", "tactile_ft"):
        assert estimators.create(name).estimate(zero).status is Status.NO_CONTACT
    for name in ("tactile_ft", "ft"):
        e = estimators.create(name).estimate(Observation(GOOD, EYE))
        assert e.status is Status.INVALID_INPUT and "wrench" in e.reason
        e = estimators.create(name).estimate(Observation(GOOD, EYE, np.array([1, 2, np.nan, 0, 0, 0])))
        assert e.status is Status.INVALID_INPUT and "NaN" in e.reason


def test_network_refuses_a_pad_filling_patch():
    full = np.full((2, 16, 16), 0.1, np.float32)
    for name in ("tactile", "tactile_ft"):
        e = estimators.create(name).estimate(Observation(full, EYE, np.zeros(6)))
        assert e.status is Status.LOW_CONFIDENCE and "covers" in e.reason


def test_mocap_oracle_and_dropout():
    R_WO = axis_angle([1, 2, 3], 0.4)
    R_WG = axis_angle([0, 1, 0], 0.9)
    m = estimators.create("mocap")
    e = m.estimate(Observation(GOOD, R_WG, mocap_R_WO=R_WO))
    assert e.ok and np.allclose(R_WG @ e.R_GO, R_WO)
    e = m.estimate(Observation(GOOD, R_WG, mocap_R_WO=None))
    assert e.status is Status.INVALID_INPUT and "dropout" in e.reason


def test_registry_names_and_plugins(monkeypatch):
    assert set(estimators.available()) >= {"tactile", "tactile_ft", "ft", "pca", "hough", "mocap"}
    with pytest.raises(estimators.UnknownEstimatorError, match="available: .*pca"):
        estimators.create("telepathy")
    estimators.register("always_up", lambda **kw: PCAEstimator(**kw))
    assert estimators.create("always_up", threshold=0.05).threshold == 0.05

    class EP:
        name = "third_party"

        def load(self):
            return lambda **kw: HoughEstimator()

    import estimators.registry as reg

    monkeypatch.setattr(reg, "entry_points", lambda group: [EP()] if group == reg.ENTRY_POINT_GROUP else [])
    assert "third_party" in estimators.available()
    assert isinstance(estimators.create("third_party"), HoughEstimator)


def test_shipped_models_load_and_estimate_recorded_samples(recorded):
    """16 held-out samples of the shipped models' dataset. The error head (estimators/error_head.py)
    may refuse an estimate, never silently, and what it refuses is worse than what it accepts;
    F/T alone cannot tell the axis (the paper's finding) and says so."""
    accepted, refused = {}, {}
    for variant in ("tactile", "tactile_ft", "ft"):
        net, meta = load_model(default_model_path(variant), variant)
        assert meta["variant"] == variant and meta["metrics"]["epochs"] == 40 and meta["error_head"] is not None
        est = estimators.create(variant)
        accepted[variant], refused[variant] = [], []
        for i in range(len(recorded)):
            obs = Observation(recorded["tactile"][i], recorded["R_WG"][i], recorded["wrench"][i])
            e = est.estimate(obs)
            err = angular_error(recorded["R_WG"][i], e.R_GO, recorded["z_gt"][i])
            if not e.ok:
                assert e.status.value == "low_confidence" and e.reason
            (accepted if e.ok else refused)[variant].append(err)
    for variant in ("tactile", "tactile_ft"):
        assert len(refused[variant]) <= 4, variant
        assert np.mean(accepted[variant]) < 0.2, variant  # Table I: 0.15 rad held-out (0.08 on the primitives)
        if refused[variant]:
            assert np.mean(refused[variant]) > 2 * np.mean(accepted[variant]), variant
    assert len(refused["ft"]) >= 14  # the wrench alone does not determine the axis, and the head knows it
    everything = {v: np.mean(accepted[v] + refused[v]) for v in accepted}
    assert everything["ft"] > 3 * everything["tactile"]


def _rewrite_meta(path, change) -> None:
    """Change a saved model file's metadata in place (as a hand-edited or older file would)."""
    with np.load(path, allow_pickle=False) as blob:
        arrays = {k: blob[k] for k in blob.files}
    meta = json.loads(str(arrays["meta"]))
    change(meta)
    arrays["meta"] = np.array(json.dumps(meta))
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def test_bad_model_files_are_refused_with_the_file_named(tmp_path):
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"definitely not a model file")
    with pytest.raises(ModelFileError, match="corrupt.npz: not a readable model file"):
        load_model(corrupt)
    with pytest.raises(ModelFileError, match="variant 'ft', but estimator 'tactile'"):
        load_model(default_model_path("ft"), "tactile")
    with pytest.raises(ModelFileError, match="not found"):
        load_model(tmp_path / "none.npz")
    old_format = tmp_path / "torch_saved.pt"
    torch.save({"format": 2, "meta": {}, "state_dict": {}}, old_format)
    with pytest.raises(ModelFileError, match="torch_saved.pt: a torch-saved model of an older version"):
        load_model(old_format)
    myrmex = load_sensor_profile("myrmex_16x16")
    other = tmp_path / "other_size.npz"
    save_model(PlacingNet("tactile"), other, {}, myrmex.layout, myrmex.fingerprint())
    _rewrite_meta(other, lambda m: m.update(input_shape=[2, 8, 8]))
    with pytest.raises(ModelFileError, match=r"input_shape \[2, 8, 8\] does not match the sensor layout \[2, 16, 16\]"):
        load_model(other)
    unprofiled = tmp_path / "old.npz"
    save_model(PlacingNet("tactile"), unprofiled, {}, myrmex.layout, myrmex.fingerprint())
    _rewrite_meta(unprofiled, lambda m: m.pop("sensor"))
    with pytest.raises(ModelFileError, match="no sensor profile recorded"):
        load_model(unprofiled)
    wrong = tmp_path / "wrong_arch.npz"
    save_model(PlacingNet("tactile", stride=1), wrong, {}, myrmex.layout, myrmex.fingerprint())
    _rewrite_meta(wrong, lambda m: m.update(stride=2))
    with pytest.raises(ModelFileError, match="do not fit the recorded architecture"):
        load_model(wrong)
    nan = tmp_path / "nan.npz"
    net = PlacingNet("tactile")
    with torch.no_grad():
        net.mlp[0].weight[0, 0] = float("nan")
    save_model(net, nan, {}, myrmex.layout, myrmex.fingerprint())
    with pytest.raises(ModelFileError, match="nan.npz: weights are not finite"):
        load_model(nan)
    with pytest.raises(ModelFileError, match="other_size.npz"):
        estimators.create("tactile", model=other)


@pytest.mark.parametrize("variant,stride", [("tactile", 2), ("tactile_ft", 1), ("ft", 2), ("tactile", 3)])
def test_numpy_inference_equals_the_torch_network(tmp_path, variant, stride):
    """The model file's numpy forward pass (what the skill runs) is the trained torch module's
    function: same rotations and feature distances on random weights and inputs."""
    torch.manual_seed(stride)
    net = PlacingNet(variant, stride=stride)
    with torch.no_grad():
        for t in net.parameters():
            t.normal_(0.0, 0.3)
        net.ft_mean.normal_()
        net.ft_std.uniform_(0.5, 2.0)
        net.feat_mean.normal_()
        net.feat_precision.copy_(torch.eye(net.hidden) * 0.7)
    net.eval()
    myrmex = load_sensor_profile("myrmex_16x16")
    path = save_model(net, tmp_path / "m.npz", {}, myrmex.layout, myrmex.fingerprint())
    fast, meta = load_model(path, variant)
    rng = np.random.default_rng(0)
    tac = rng.uniform(0.0, 1.0, (32, 2, 16, 16)).astype(np.float32)
    wr = rng.normal(0.0, 3.0, (32, 6)).astype(np.float32)
    tac_in, wr_in = (None if variant == "ft" else tac), (None if variant == "tactile" else wr)
    with torch.no_grad():
        f_t = net.features(None if tac_in is None else torch.as_tensor(tac), None if wr_in is None else torch.as_tensor(wr))
        R_t, d_t = net.mlp[-1](f_t), net.mahalanobis(f_t).numpy()
        R_t = gram_schmidt(R_t).numpy()
    f_n = fast.features(tac_in, wr_in)
    scale = float(np.abs(f_t.numpy()).max())  # float32 sums in another order: compare against the features' scale
    np.testing.assert_allclose(f_n, f_t.numpy(), rtol=1e-4, atol=1e-6 * scale)
    np.testing.assert_allclose(fast.rotation(f_n), R_t, atol=1e-5)
    np.testing.assert_allclose(fast.mahalanobis(f_n), d_t, rtol=1e-4)
    assert meta["stride"] == stride and meta["variant"] == variant


def test_estimating_with_a_shipped_model_does_not_import_torch():
    code = ("import sys, numpy as np; import estimators; from estimators.types import Observation; "
            "e = estimators.create('tactile'); o = Observation(np.full((2, 16, 16), 0.3), np.eye(3)); "
            "e.estimate(o); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "False"


def test_training_evaluates_the_held_out_set_every_eval_every_batches(recorded):
    from estimators.train import TrainConfig, train

    data = {k: np.concatenate([recorded[k]] * 4) for k in ("tactile", "wrench", "R_WG", "z_gt")}
    every = train(data, TrainConfig(epochs=3, batch_size=16, window=2, eval_every=1))
    sparse = train(data, TrainConfig(epochs=3, batch_size=16, window=2, eval_every=5))
    total = len(every.history["train"])
    assert every.history["test_batch"] == list(range(1, total + 1))
    assert sparse.history["test_batch"] == [*range(5, total + 1, 5), *([total] if total % 5 else [])]
    assert sparse.history["train"] == every.history["train"]  # evaluating does not change the training itself
    assert sparse.history["test"] == [every.history["test"][b - 1] for b in sparse.history["test_batch"]]
    with pytest.raises(ValueError, match="eval_every"):
        train(data, TrainConfig(epochs=1, eval_every=0))


def test_tiny_training_run_lowers_the_loss(recorded):
    from estimators.train import TrainConfig, train

    data = {k: np.concatenate([recorded[k]] * 4) for k in ("tactile", "wrench", "R_WG", "z_gt")}
    res = train(data, TrainConfig(epochs=15, batch_size=16, window=3, eval_every=1))
    h = res.history["test_running_mean"]
    assert res.best_test_loss < 0.7 * h[2]
    assert res.final_test_loss < h[0]


def test_a_built_in_name_is_checked_without_scanning_the_entry_points(monkeypatch):
    import estimators.registry as reg

    scans = []
    monkeypatch.setattr(reg, "entry_points", lambda group: scans.append(group) or [])
    assert estimators.is_available("tactile") and estimators.is_available("pca") and not scans
    assert not estimators.is_available("telepathy") and scans == [reg.ENTRY_POINT_GROUP]
    assert not estimators.is_available(None) and not estimators.is_available(3)


def test_a_perturbed_estimators_coarse_form_is_the_base_coarse_form_turned_alike():
    """The harness's perturbed estimator (``--perturb``) must answer the re-touch's coarse question
    with its base's coarse form: a fine check that refuses (the network's error head) would
    otherwise refuse every re-gripped box of a perturbed probing run."""
    import copy
    import dataclasses

    from sim_harness.perturb import PerturbedEstimator

    class Fussy(PCAEstimator):
        fine = True

        def _estimate(self, obs):
            e = super()._estimate(obs)
            return dataclasses.replace(e, status=Status.LOW_CONFIDENCE, reason="fine check") if self.fine else e

        def coarse(self):
            twin = copy.copy(self)
            twin.fine = False
            return twin

    obs = Observation(line_images(0.3), EYE)
    p = PerturbedEstimator(Fussy(), 0.25)
    assert p.estimate(obs).status is Status.LOW_CONFIDENCE
    c = p.coarse()
    assert c is p.coarse() and isinstance(c, PerturbedEstimator) and c.angle == p.angle
    e, base = c.estimate(obs), Fussy().coarse().estimate(obs)
    assert e.status is Status.OK and base.status is Status.OK
    np.testing.assert_allclose(e.R_GO, axis_angle([0.0, 1.0, 0.0], 0.25) @ base.R_GO, atol=1e-12)
    plain = PerturbedEstimator(PCAEstimator(), 0.25)  # a base without a coarse form of its own
    assert plain.coarse() is plain
