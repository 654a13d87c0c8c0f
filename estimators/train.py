"""Training with the paper's protocol (Sec. V-A): random 80/20 split (stored seed), Adam lr 1e-3,
batch 48, 40 epochs; the held-out set is evaluated after every batch and the weights are kept
whenever the mean of the last 10 evaluations reaches a new low (that mean is Table I's figure).

Input: any mapping with arrays tactile (N, 2, rows, columns), wrench (N, 6), R_WG (N, 3, 3), z_gt
(N, 3) (a ``sim_harness`` dataset provides them). Optional augmentation (``augment=True``) applies
sensor nuisances on the fly: per-taxel gain spread, read noise and a global gain change.
After training, the kept network's feature statistics on the training split are stored with it
and ``ood_threshold`` (the ``ood_quantile`` of the training distances) bounds what it accepts;
an error head (``estimators.error_head``) is fitted on the held-out split: how likely the kept
network is off by more than its ``bound`` for given features.
"""

from __future__ import annotations

import copy
import time
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass

import numpy as np
import torch

from estimators.error_head import ErrorHead, fit_error_head
from estimators.network import VARIANTS, PlacingNet, angular_loss, gram_schmidt
from estimators.plausibility import PatternBounds


@dataclass(frozen=True)
class TrainConfig:
    variant: str = "tactile"
    epochs: int = 40
    batch_size: int = 48
    lr: float = 1e-3
    test_fraction: float = 0.2
    seed: int = 0
    stride: int = 2  # the authors' choice; stride 1 measured and not adopted (docs/design.md, "Measured and not adopted")
    window: int = 10  # held-out evaluations in the running mean that picks the kept weights
    eval_every: int = 10  # batches between held-out evaluations (after every batch, the held-out pass was ~70 % of a run)
    augment: bool = False
    threads: int = 2
    ood_quantile: float = 0.995


@dataclass
class TrainResult:
    net: PlacingNet
    ood_threshold: float  # feature distance at ood_quantile of the training split
    pattern_bounds: dict  # estimators.plausibility.PatternBounds of the training split
    best_test_loss: float  # rad, min over running means of `window` test evaluations
    final_test_loss: float  # rad, of the kept weights on the whole held-out set
    history: dict  # per batch: train loss; per evaluation: test loss, running mean
    split: dict
    config: TrainConfig
    wall_time_s: float
    error_head: ErrorHead | None = None  # fitted on the held-out split

    def metrics(self) -> dict:
        return {
            "best_test_loss_running_mean": self.best_test_loss,
            "test_loss_of_kept_weights": self.final_test_loss,
            "epochs": self.config.epochs,
            "wall_time_s": round(self.wall_time_s, 1),
            "n_train": len(self.split["train"]),
            "n_test": len(self.split["test"]),
            "ood_threshold": self.ood_threshold,
            "pattern_bounds": self.pattern_bounds,
        }


def _tensors(data: Mapping[str, np.ndarray], idx: np.ndarray) -> tuple[torch.Tensor, ...]:
    return (
        torch.as_tensor(np.asarray(data["tactile"])[idx], dtype=torch.float32),
        torch.as_tensor(np.asarray(data["wrench"])[idx], dtype=torch.float32),
        torch.as_tensor(np.asarray(data["R_WG"])[idx], dtype=torch.float32),
        torch.as_tensor(np.asarray(data["z_gt"])[idx], dtype=torch.float32),
    )


def _augment(t: torch.Tensor, g: torch.Generator) -> torch.Tensor:
    gain = 1.0 + 0.08 * torch.randn(t.shape, generator=g)
    scale = torch.empty(t.shape[0], 1, 1, 1).uniform_(0.8, 1.25, generator=g)
    noise = 0.004 * torch.randn(t.shape, generator=g)
    return (t * gain * scale + noise).clamp(0.0, 1.0)


def train(
    data: Mapping[str, np.ndarray],
    config: TrainConfig = TrainConfig(),
    on_batch: Callable[[int, int, float], None] | None = None,
) -> TrainResult:
    """Train one variant. ``on_batch(step, total_steps, train_loss)`` reports progress."""
    if config.variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}")
    if config.epochs < 1 or config.batch_size < 1 or config.eval_every < 1 or not config.lr > 0:
        raise ValueError("epochs, batch_size and eval_every must be >= 1 and lr > 0")
    n = len(data["z_gt"])
    if n < 10:
        raise ValueError(f"need at least 10 samples to train, got {n}")
    torch.manual_seed(config.seed)
    threads = torch.get_num_threads()
    torch.set_num_threads(config.threads)
    try:
        return _train(data, config, on_batch, n)
    finally:
        torch.set_num_threads(threads)


def _train(data, config: TrainConfig, on_batch, n: int) -> TrainResult:
    rng = np.random.default_rng(config.seed)
    perm = rng.permutation(n)
    n_test = max(1, int(round(config.test_fraction * n)))
    test_idx, train_idx = np.sort(perm[:n_test]), np.sort(perm[n_test:])
    tr = _tensors(data, train_idx)
    te = _tensors(data, test_idx)
    net = PlacingNet(config.variant, stride=config.stride, pads=tuple(np.asarray(data["tactile"]).shape[-2:]))
    net.ft_mean.copy_(tr[1].mean(0))
    net.ft_std.copy_(tr[1].std(0).clamp_min(1e-3))
    opt = torch.optim.Adam(net.parameters(), lr=config.lr)
    g = torch.Generator().manual_seed(config.seed)
    window: deque[float] = deque(maxlen=config.window)
    best, best_state = np.inf, copy.deepcopy(net.state_dict())
    hist = {"train": [], "test": [], "test_running_mean": [], "test_batch": []}
    steps_per_epoch = int(np.ceil(len(train_idx) / config.batch_size))
    total = steps_per_epoch * config.epochs
    step = 0
    t0 = time.perf_counter()
    for _epoch in range(config.epochs):
        order = torch.randperm(len(train_idx), generator=g)
        for b in range(steps_per_epoch):
            bi = order[b * config.batch_size : (b + 1) * config.batch_size]
            tac, ft, R_WG, z = (x[bi] for x in tr)
            if config.augment:
                tac = _augment(tac, g)
            net.train()
            loss = angular_loss(net(tac, ft), R_WG, z).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            hist["train"].append(float(loss.detach()))
            step += 1
            if step % config.eval_every == 0 or step == total:
                net.eval()
                with torch.no_grad():
                    test_loss = float(angular_loss(net(te[0], te[1]), te[2], te[3]).mean())
                window.append(test_loss)
                running = float(np.mean(window))
                hist["test"].append(test_loss)
                hist["test_running_mean"].append(running)
                hist["test_batch"].append(step)
                if len(window) == config.window and running < best:
                    best, best_state = running, copy.deepcopy(net.state_dict())
            if on_batch is not None:
                on_batch(step, total, float(loss.detach()))
    if not np.isfinite(best):  # fewer batches than the window
        best = float(np.mean(window))
        best_state = copy.deepcopy(net.state_dict())
    net.load_state_dict(best_state)
    dist = net.fit_feature_statistics(tr[0], tr[1])
    ood = float(torch.quantile(dist.double(), config.ood_quantile))
    bounds = PatternBounds.from_images(tr[0].numpy(), 1.0 - config.ood_quantile).as_dict() if config.variant != "ft" else None
    net.eval()
    with torch.no_grad():
        feats = net.features(te[0], te[1])
        errors = angular_loss(gram_schmidt(net.mlp[-1](feats)), te[2], te[3])  # = net(te[0], te[1]), features computed once
        head = fit_error_head(feats.double().numpy(), errors.double().numpy())
    return TrainResult(
        net, ood, bounds, best, float(errors.mean()), hist, {"train": train_idx.tolist(), "test": test_idx.tolist()}, config,
        time.perf_counter() - t0, head,
    )


def result_meta(res: TrainResult, dataset_meta: dict | None = None, dataset_path: str | None = None) -> dict:
    """The metadata record stored with a trained model."""
    return {
        "ood_threshold": res.ood_threshold,
        "pattern_bounds": res.pattern_bounds,
        "error_head": None if res.error_head is None else res.error_head.as_dict(),
        "train_config": asdict(res.config),
        "metrics": res.metrics(),
        "dataset": {
            "path": dataset_path,
            "seed": (dataset_meta or {}).get("seed"),
            "objects": (dataset_meta or {}).get("objects"),
            "sensor": (dataset_meta or {}).get("sensor"),
            "randomisation": (dataset_meta or {}).get("randomisation"),
            "samples": len(res.split["train"]) + len(res.split["test"]),
        },
        "test_indices": res.split["test"],
    }
