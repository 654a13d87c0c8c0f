"""Rebuild tests/data/recorded_samples.npz: 16 held-out samples (8 cylinder, 8 cuboid, the
primitives themselves, not their size variants) of the dataset the shipped tactile model was
trained on. Run by `make models`.

    python tests/data/make_recorded_samples.py out/train_tiago.npz estimators/models
"""

import sys
from pathlib import Path

import numpy as np

from estimators.model_io import load_model
from sim_harness.dataset import Dataset, load_dataset

ds = load_dataset(sys.argv[1])
models = Path(sys.argv[2]) if len(sys.argv) > 2 else Path("estimators/models")
test = np.array(load_model(models / "tactile.npz")[1]["test_indices"])
rng = np.random.default_rng(0)
shapes = ds.meta.get("shape_draws") or [None] * len(ds)
plain = np.array([shapes[i] is None for i in test], dtype=bool)
pick = np.sort(np.concatenate([rng.choice(test[plain & (ds.objects[test] == o)], 8, replace=False) for o in ("cylinder", "cuboid")]))
meta = {k: v for k, v in ds.meta.items() if k not in ("sensor_draws", "shape_draws")}
sub = Dataset({k: v[pick] for k, v in ds.arrays.items()}, ds.objects[pick],
              {**meta, "note": "16 held-out samples of the `make models` dataset for tests"})
sub.save(Path(__file__).parent / "recorded_samples.npz")
print(f"wrote {len(sub)} samples")
