"""Median inference time of every built-in estimator on one observation (a recorded sample).
Budget (DESIGN.md): < 1 ms each. A learned model's error-head refusal counts: it is decided
after the full forward pass.

    .venv/bin/python bench/bench_estimators.py
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

import estimators
from estimators.types import Observation
from sim_harness.dataset import load_dataset


def main() -> None:
    ds = load_dataset(Path(__file__).parent.parent / "tests" / "data" / "recorded_samples.npz")
    obs = Observation(ds["tactile"][0], ds["R_WG"][0], ds["wrench"][0], mocap_R_WO=ds["R_WG"][0] @ ds["R_GO"][0])
    for name in ("tactile", "tactile_ft", "ft", "pca", "hough", "mocap"):
        est = estimators.create(name)
        for _ in range(20):
            est.estimate(obs)
        ts = []
        for _ in range(500):
            t = time.perf_counter()
            e = est.estimate(obs)
            ts.append(time.perf_counter() - t)
        # the error head's refusal comes after the whole forward pass (F/T alone is refused on every input)
        assert e.ok or "expects to be off" in e.reason, e.reason
        print(f"{name:11s} median {np.median(ts) * 1e3:.3f} ms  p95 {np.percentile(ts, 95) * 1e3:.3f} ms  ({e.status.value})")


if __name__ == "__main__":
    main()
