"""Per-object angular error of learned tactile models on a collected dataset (no placing).

A quick offline check of how a network transfers to objects it was not trained on: collect
hand-overs of those objects once, then compare models on the same samples. Prints, per model and
object, the share of ``ok`` estimates and the mean / median angle (rad) between the estimated and
the true placing normal in G over them, with the model's checks (plausibility, error head) and
without any ("raw").

    .venv/bin/place-by-touch collect --objects unseen-names --samples 700 --seed 5 --out out/unseen.npz
    .venv/bin/python bench/bench_model_transfer.py out/unseen.npz estimators/models/tactile.npz other.npz
"""

from __future__ import annotations

import argparse

import numpy as np

from estimators.learned import NetworkEstimator
from estimators.types import Observation
from motion.rotation import angular_error
from sim_harness.dataset import load_dataset


def errors(model: str, ds, checks: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(angle per sample in rad, ok per sample) of the tactile network in ``model``; without
    ``checks`` no plausibility check or error head refuses anything."""
    est = NetworkEstimator("tactile", model=model, check_plausibility=checks)
    ang, ok = np.full(len(ds), np.nan), np.zeros(len(ds), bool)
    for i in range(len(ds)):
        e = est.estimate(Observation(ds["tactile"][i], ds["R_WG"][i]))
        ok[i] = e.ok
        if e.R_GO is not None:
            ang[i] = angular_error(ds["R_WG"][i], e.R_GO, ds["z_gt"][i])
    return ang, ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data")
    ap.add_argument("models", nargs="+")
    a = ap.parse_args()
    ds = load_dataset(a.data)
    names = sorted(set(ds.objects))
    print(f"{'model':40s} " + " ".join(f"{n:>20s}" for n in names) + f" {'all':>20s}")
    for m in a.models:
        for checks in (True, False):
            ang, ok = errors(m, ds, checks)
            cells = []
            for sel in [ds.objects == n for n in names] + [np.ones(len(ds), bool)]:
                s = ang[sel & ok]
                cells.append(f"{ok[sel].mean():4.0%} {np.mean(s):.3f}/{np.median(s):.3f}" if len(s) else "   -")
            label = m[-34:] + ("" if checks else " (raw)")
            print(f"{label:40s} " + " ".join(f"{c:>20s}" for c in cells))


if __name__ == "__main__":
    main()
