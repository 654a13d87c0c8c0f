"""Dataset files of tactile samples (one ``.npz``): arrays per sample plus a JSON metadata record.

Arrays (N samples): tactile (N, 2, rows, columns) float32 in [0, 1] (the sensor profile's layout);
wrench (N, 6) float32 [N; N m] in G, tared; R_WG (N, 3, 3); R_GO (N, 3, 3) = R^G_O'; z_gt (N, 3)
placing normal in W; object (N,) str; arm_pose (N,) int group id; theta, axial, lateral, tilt_x,
tilt_z (N,) the in-hand parameters; q (N, nq) the planning joints. ``meta`` holds simulator, robot
and sensor parameters (with the randomisation ranges and each sample group's draw), seed, version.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# name: (trailing shape, or None when it depends on the robot / sensor, dtype)
ARRAYS = {
    "tactile": (None, np.float32),
    "wrench": ((6,), np.float32),
    "R_WG": ((3, 3), np.float64),
    "R_GO": ((3, 3), np.float64),
    "z_gt": ((3,), np.float64),
    "q": (None, np.float64),
    "arm_pose": ((), np.int64),
    "theta": ((), np.float64),
    "axial": ((), np.float64),
    "lateral": ((), np.float64),
    "tilt_x": ((), np.float64),
    "tilt_z": ((), np.float64),
}
FORMAT_VERSION = 2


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
        """Write atomically (a temporary file renamed into place)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.npz")
        try:
            np.savez_compressed(tmp, object=self.objects.astype(str), meta=np.array(json.dumps(self.meta)), **self.arrays)
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    @classmethod
    def from_samples(cls, samples: list[dict], meta: dict) -> Dataset:
        if not samples:
            raise DatasetError("no samples were collected")
        arrays = {k: np.array([s[k] for s in samples], dtype=dt) for k, (_, dt) in ARRAYS.items()}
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
        raise DatasetError(f"{path}: not a readable .npz dataset ({type(exc).__name__})") from None
    missing = [k for k in (*ARRAYS, "object", "meta") if k not in data]
    if missing:
        raise DatasetError(f"{path}: missing arrays {missing}")
    n = len(data["object"])
    for k, (shape, _) in ARRAYS.items():
        if data[k].shape[:1] != (n,) or (shape is not None and data[k].shape[1:] != shape):
            raise DatasetError(f"{path}: array '{k}' has shape {data[k].shape}, expected {(n, *(shape or ('...',)))}")
    t = data["tactile"]
    if t.ndim != 4 or t.shape[1] != 2:
        raise DatasetError(f"{path}: array 'tactile' must be (N, 2, rows, columns), got {t.shape}")
    if not np.all(np.isfinite(t)) or t.min() < 0 or t.max() > 1:
        raise DatasetError(f"{path}: array 'tactile' must hold finite values in [0, 1]")
    try:
        meta = json.loads(str(data["meta"]))
    except json.JSONDecodeError:
        raise DatasetError(f"{path}: metadata is not JSON") from None
    if meta.get("format_version") != FORMAT_VERSION:
        raise DatasetError(f"{path}: format version {meta.get('format_version')} != {FORMAT_VERSION} (collect it again)")
    return Dataset({k: data[k] for k in ARRAYS}, data["object"], meta)
