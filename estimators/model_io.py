"""Model files: a numpy ``.npz`` archive (read with ``allow_pickle=False``: no code can hide in it)
holding ``format``, ``meta`` (JSON) and the weights as ``w.<name>`` arrays (PlacingNet's state_dict
names). ``meta`` records variant, architecture, the sensor profile the model was trained for (its
fingerprint: name, layout, value range), the plausibility threshold, dataset and metrics. Metadata
is validated with limits *before* anything is allocated; weights must have the recorded
architecture's shapes and be finite. Saving writes a temporary file and renames it, so a failed
run never leaves half a model. Loading needs numpy only (:mod:`estimators.inference`); training
(torch) writes the files.
"""

from __future__ import annotations

import json
import math
import os
from importlib import resources
from pathlib import Path

import numpy as np

from estimators.error_head import ErrorHead
from estimators.inference import VARIANTS, NumpyPlacingNet, expected_shapes
from estimators.plausibility import PatternBounds
from estimators.sensor_profile import PadLayout, SensorProfileError, parse_layout

MODEL_FORMAT = 3  # format 2 (older versions) was a torch.save archive
MODEL_SUFFIX = ".npz"
WEIGHT_PREFIX = "w."
MAX_HIDDEN = 1024
STRIDES = (1, 2, 3)
MAX_FILE_BYTES = 200_000_000


class ModelFileError(ValueError):
    """A model file is missing, corrupt or does not fit the requested estimator."""


def default_model_path(variant: str) -> Path:
    """The model shipped in the package for ``variant``."""
    return Path(str(resources.files("estimators") / "models" / f"{variant}{MODEL_SUFFIX}"))


def save_model(net, path: str | Path, meta: dict, layout: PadLayout, sensor: dict) -> Path:
    """Write ``net`` (a trained :class:`estimators.network.PlacingNet`) atomically (temporary file
    + rename). ``meta``: JSON-serialisable; ``sensor``: the profile's fingerprint."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {
        **meta, "variant": net.variant, "stride": net.stride, "hidden": net.hidden,
        "input_shape": list(layout.shape), "sensor": sensor,
    }
    return _write(path, full, {k: v.detach().cpu().numpy() for k, v in net.state_dict().items()})


def _write(path: Path, meta: dict, weights: dict[str, np.ndarray]) -> Path:
    """The archive, atomically: a temporary file beside ``path``, then a rename."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        arrays = {f"{WEIGHT_PREFIX}{k}": v for k, v in weights.items()}
        with open(tmp, "wb") as f:
            np.savez(f, format=np.array(MODEL_FORMAT), meta=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def with_error_head(path: str | Path, out: str | Path, head: ErrorHead, fitted_on: dict) -> Path:
    """Copy the model file ``path`` to ``out`` (may be the same file) with ``head`` as its error head;
    ``fitted_on`` (JSON-serialisable: dataset, samples) is recorded beside it. The weights are
    copied unchanged; the result is loaded back and checked before this returns."""
    path, out = Path(path), Path(out)
    net, meta, weights = _read(path, None)
    meta = {k: v for k, v in meta.items() if not k.startswith("_")}
    meta["error_head"] = head.as_dict()
    meta["error_head_fitted_on"] = fitted_on
    out.parent.mkdir(parents=True, exist_ok=True)
    _write(out, meta, weights)
    load_model(out, net.variant)
    return out


def _check_meta(meta, path: Path, variant: str | None) -> tuple[str, int, int, PadLayout, ErrorHead | None]:
    if not isinstance(meta, dict):
        raise ModelFileError(f"{path}: metadata is not a mapping")
    v = meta.get("variant")
    if v not in VARIANTS:
        raise ModelFileError(f"{path}: unknown model variant {str(v)[:40]!r}")
    if variant is not None and v != variant:
        raise ModelFileError(f"{path}: model is of variant '{v}', but estimator '{variant}' was requested")
    stride, hidden = meta.get("stride"), meta.get("hidden")
    if stride not in STRIDES:
        raise ModelFileError(f"{path}: stride {str(stride)[:20]} not in {STRIDES}")
    if isinstance(hidden, bool) or not isinstance(hidden, int) or not 8 <= hidden <= MAX_HIDDEN:
        raise ModelFileError(f"{path}: hidden width {str(hidden)[:20]} outside [8, {MAX_HIDDEN}]")
    sensor = meta.get("sensor")
    if not isinstance(sensor, dict) or "layout" not in sensor:
        raise ModelFileError(f"{path}: no sensor profile recorded (retrain with this version: make models)")
    try:
        layout = parse_layout(sensor["layout"], f"{path}: meta.sensor")
    except SensorProfileError as exc:
        raise ModelFileError(str(exc)) from None
    if layout.rows > 64 or layout.columns > 64 or min(layout.rows, layout.columns) < 7:
        raise ModelFileError(f"{path}: pad of {layout.rows}x{layout.columns} taxels is outside what the network supports (7..64)")
    if list(meta.get("input_shape", [])) != list(layout.shape):
        raise ModelFileError(f"{path}: input_shape {str(meta.get('input_shape'))[:40]} does not match the sensor layout {list(layout.shape)}")
    pb = meta.get("pattern_bounds")
    if pb is not None:
        try:
            PatternBounds.from_dict(pb)
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{path}: pattern_bounds invalid ({exc})") from None
    head = None
    if (eh := meta.get("error_head")) is not None:
        try:
            head = ErrorHead.from_dict(eh)
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelFileError(f"{path}: error_head invalid ({str(exc)[:80]})") from None
        if head.weights.shape != (hidden,):
            raise ModelFileError(f"{path}: error_head must hold {hidden} weights, one per hidden unit")
    q = meta.get("ood_threshold")
    if q is not None and (isinstance(q, bool) or not isinstance(q, int | float) or not math.isfinite(q) or q <= 0):
        raise ModelFileError(f"{path}: ood_threshold must be a positive number")
    return v, stride, hidden, layout, head


def load_model(path: str | Path, variant: str | None = None) -> tuple[NumpyPlacingNet, dict]:
    """Load a model file; with ``variant`` given, refuse a model of another variant."""
    net, meta, _ = _read(path, variant)
    return net, meta


def _read(path: str | Path, variant: str | None) -> tuple[NumpyPlacingNet, dict, dict[str, np.ndarray]]:
    """:func:`load_model`, plus the weights exactly as stored (name -> array)."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"{path}: model file not found")
    if path.stat().st_size > MAX_FILE_BYTES:
        raise ModelFileError(f"{path}: larger than {MAX_FILE_BYTES} bytes: not a place-by-touch model")
    try:
        with np.load(path, allow_pickle=False) as blob:
            if any(n.endswith("data.pkl") for n in blob.files):
                raise ModelFileError(f"{path}: a torch-saved model of an older version (format 2): retrain it "
                                     "(make models) to get a format-3 .npz file")
            fmt = int(blob["format"]) if "format" in blob.files else None
            if fmt != MODEL_FORMAT or "meta" not in blob.files:
                raise ModelFileError(f"{path}: not a place-by-touch model file (format {MODEL_FORMAT} expected)")
            meta = json.loads(str(blob["meta"]))
            v, stride, hidden, layout, head = _check_meta(meta, path, variant)
            weights = {k[len(WEIGHT_PREFIX):]: blob[k] for k in blob.files if k.startswith(WEIGHT_PREFIX)}
    except ModelFileError:
        raise
    except Exception as exc:
        raise ModelFileError(f"{path}: not a readable model file ({type(exc).__name__})") from None
    want = expected_shapes(v, stride, hidden, (layout.rows, layout.columns))
    odd = sorted(k for k in set(want) | set(weights) if k not in weights or k not in want or weights[k].shape != want[k])
    if odd:
        raise ModelFileError(f"{path}: weights do not fit the recorded architecture ({', '.join(odd[:3])})")
    bad = [k for k, a in weights.items() if not np.issubdtype(a.dtype, np.floating) or not np.isfinite(a).all()]
    if bad:
        raise ModelFileError(f"{path}: weights are not finite floating-point numbers ({', '.join(bad[:3])})")
    net = NumpyPlacingNet(v, stride, hidden, (layout.rows, layout.columns), weights)
    meta = dict(meta)
    meta["_layout"] = layout
    meta["_error_head"] = head  # parsed and checked above (None: the model has none)
    return net, meta, weights
