"""Model files: ``torch.save({"format": 1, "meta": {...}, "state_dict": {...}})``, loaded with
``weights_only=True``. ``meta`` records variant, architecture, input shape, dataset, metrics."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import torch

from estimators.network import VARIANTS, PlacingNet

MODEL_FORMAT = 1
INPUT_SHAPE = [2, 16, 16]


class ModelFileError(ValueError):
    """A model file is missing, corrupt or does not fit the requested estimator."""


def default_model_path(variant: str) -> Path:
    """The model shipped in the package for ``variant``."""
    return Path(str(resources.files("estimators") / "models" / f"{variant}.pt"))


def save_model(net: PlacingNet, path: str | Path, meta: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {
        **meta,
        "variant": net.variant,
        "stride": net.stride,
        "hidden": net.hidden,
        "input_shape": INPUT_SHAPE,
    }
    torch.save({"format": MODEL_FORMAT, "meta": full, "state_dict": net.state_dict()}, path)
    return path


def load_model(path: str | Path, variant: str | None = None) -> tuple[PlacingNet, dict]:
    """Load a model file; with ``variant`` given, refuse a model of another variant."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: model file not found")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:
        raise ModelFileError(f"{path}: not a readable model file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(blob, dict) or blob.get("format") != MODEL_FORMAT or "meta" not in blob or "state_dict" not in blob:
        raise ModelFileError(f"{path}: not a place-by-touch model file (format {MODEL_FORMAT} expected)")
    meta = blob["meta"]
    v = meta.get("variant")
    if v not in VARIANTS:
        raise ModelFileError(f"{path}: unknown model variant {v!r}")
    if variant is not None and v != variant:
        raise ModelFileError(f"{path}: model is of variant '{v}', but estimator '{variant}' was requested")
    if list(meta.get("input_shape", [])) != INPUT_SHAPE:
        raise ModelFileError(f"{path}: model expects input {meta.get('input_shape')}, this sensor gives {INPUT_SHAPE}")
    net = PlacingNet(v, stride=int(meta.get("stride", 1)), hidden=int(meta.get("hidden", 128)))
    try:
        net.load_state_dict(blob["state_dict"])
    except RuntimeError as exc:
        raise ModelFileError(f"{path}: weights do not fit the recorded architecture: {exc}") from exc
    net.eval()
    return net, meta
