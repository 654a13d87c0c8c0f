"""Does sensor-nuisance augmentation make the tactile network robust to a different sensor?
Trains the tactile variant on the shipped training dataset with and without ``--augment`` and
measures both on a test set collected with another sensor: other per-taxel gains (seed 99),
twice the gain spread and twice the read noise. Prints the mean angular errors (rad).

    .venv/bin/python bench/exp_augmentation.py out/train_1600.npz [n_test]
"""

from __future__ import annotations

import sys
from dataclasses import replace

import torch

import sim_harness.collect as collect_mod
from estimators.network import angular_loss
from estimators.train import TrainConfig, train
from sim_harness.dataset import load_dataset
from sim_harness.tactile import SensorConfig
from sim_harness.world import SimWorld


def shifted_test_set(n: int):
    cfg = SensorConfig()
    collect_mod._WORLD = SimWorld(sensor=replace(cfg, gain_spread=2 * cfg.gain_spread, noise_std=2 * cfg.noise_std), seed=99)
    return collect_mod.collect(["cylinder", "cuboid"], n, workers=1, seed=99, progress=False)


def error(net, data) -> float:
    with torch.no_grad():
        t = torch.as_tensor(data["tactile"], dtype=torch.float32)
        w = torch.as_tensor(data["wrench"], dtype=torch.float32)
        R = torch.as_tensor(data["R_WG"], dtype=torch.float32)
        z = torch.as_tensor(data["z_gt"], dtype=torch.float32)
        return float(angular_loss(net(t, w), R, z).mean())


def main(path: str, n_test: int = 200) -> None:
    ds = load_dataset(path)
    test = shifted_test_set(n_test)
    for aug in (False, True):
        res = train(ds.arrays, TrainConfig(variant="tactile", augment=aug))
        print(f"augment={aug!s:5s}: held-out (same sensor) {res.final_test_loss:.4f} rad, "
              f"other sensor (gains x2 spread, noise x2) {error(res.net, test.arrays):.4f} rad")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 200)
