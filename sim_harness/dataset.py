"""Dataset files of tactile samples (one ``.npz``): arrays per sample plus a JSON metadata record.

Arrays (N samples): tactile (N, 2, 16, 16) float32 in [0, 1]; wrench (N, 6) float32 [N; N m] in G,
tared; R_WG (N, 3, 3); R_GO (N, 3, 3) = R^G_O'; z_gt (N, 3) placing normal in W; object (N,) str;
arm_pose (N,) int group id; theta, axial, lateral, tilt_x, tilt_z (N,) the in-hand parameters;
q (N, 8) torso + arm configuration. ``meta`` holds simulator and sensor parameters, seed, version.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ARRAYS = {
    "tactile": ((2, 16, 16), np.float32),
    "wrench": ((6,), np.float32),
    "R_WG": ((3, 3), np.float64),
    "R_GO": ((3, 3), np.float64),
    "z_gt": ((3,), np.float64),
    "q": ((8,), np.float64),
    "arm_pose": ((), np.int64),
    "theta": ((), np.float64),
    "axial": ((), np.float64),
    "lateral": ((), np.float64),
    "tilt_x": ((), np.float64),
    "tilt_z": ((), np.float64),
}
FORMAT_VERSION = 1


class DatasetError(ValueError):
    pass


@dataclass
class Dataset:
    arrays: dict[str, np.ndarray]
    objects: np.ndarray
    meta: dict

    def __len__(self) -> int:
        return len(self.objects)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.objects if key == "object" else self.arrays[key]

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(
            tmp, object=self.objects.astype(str), meta=np.array(json.dumps(self.meta)), **self.arrays
        )
        tmp.replace(path)
        return path

    @classmethod
    def from_samples(cls, samples: list[dict], meta: dict) -> Dataset:
        arrays = {k: np.array([s[k] for s in samples], dtype=dt).reshape((len(samples), *shape))
                  for k, (shape, dt) in ARRAYS.items()}
        return cls(arrays, np.array([s["object"] for s in samples], dtype=str), meta)


def load_dataset(path: str | Path) -> Dataset:
    """Load and validate a dataset file; errors name the file and the problem."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such dataset file")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:
        raise DatasetError(f"{path}: not a readable .npz dataset ({exc})") from exc
    missing = [k for k in (*ARRAYS, "object", "meta") if k not in data]
    if missing:
        raise DatasetError(f"{path}: missing arrays {missing}")
    n = len(data["object"])
    for k, (shape, _) in ARRAYS.items():
        if data[k].shape != (n, *shape):
            raise DatasetError(f"{path}: array '{k}' has shape {data[k].shape}, expected {(n, *shape)}")
    meta = json.loads(str(data["meta"]))
    if meta.get("format_version") != FORMAT_VERSION:
        raise DatasetError(f"{path}: format version {meta.get('format_version')} != {FORMAT_VERSION}")
    return Dataset({k: data[k] for k in ARRAYS}, data["object"], meta)
