"""``place-by-touch fit-head``: give a trained model an error head (or a new one) fitted on samples
it was not trained on, without retraining it (docs/design.md 20)."""

from __future__ import annotations

import argparse
from pathlib import Path

from apps.cli.common import UserError, emit, out_file, say

MIN_SAMPLES = 200  # the head has hidden + 1 parameters; fewer samples fit noise
MIN_EACH = 10  # samples needed on each side of the error bound


def add_parser(sub) -> None:
    f = sub.add_parser("fit-head", help="fit a model's error head on fresh samples (no retraining)",
                       description="Fit the logistic error head of a trained network on a dataset it was not trained on "
                                   "(collected with another seed) and write the model with it.")
    f.add_argument("--model", type=Path, required=True, help="model file (.npz) from 'train'")
    f.add_argument("--data", type=Path, required=True, help="dataset file from 'collect', another seed than the training data's")
    f.add_argument("--out", type=Path, required=True, help="model file to write (may be --model itself with --force)")
    f.add_argument("--force", action="store_true", help="replace --out if it exists")
    f.add_argument("--json", action="store_true")
    f.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from estimators.error_head import (
        ERROR_BOUND,
        MAX_ERROR_PROBABILITY,
        fit_error_head,
        held_out_errors,
    )
    from estimators.model_io import MODEL_SUFFIX, ModelFileError, load_model, with_error_head
    from sim_harness.dataset import DatasetError, load_dataset

    out_file(a.out, "--out", suffix=MODEL_SUFFIX, overwrite=a.force)
    try:
        net, meta = load_model(a.model)
    except ModelFileError as exc:
        raise UserError(f"argument --model: {exc}", "bad_input") from None
    try:
        ds = load_dataset(a.data)
    except DatasetError as exc:
        raise UserError(f"argument --data: {exc}", "bad_input") from None
    sensor, trained_on = ds.meta.get("sensor") or {}, meta.get("dataset") or {}
    if sensor.get("name") != meta["sensor"].get("name") or tuple(ds["tactile"].shape[1:]) != meta["_layout"].shape:
        raise UserError(f"argument --data: recorded with sensor {sensor.get('name')!r} {tuple(ds['tactile'].shape[1:])}, "
                        f"the model reads {meta['sensor'].get('name')!r} {meta['_layout'].shape}", "bad_input")
    if ds.meta.get("seed") is not None and ds.meta.get("seed") == trained_on.get("seed"):
        raise UserError(f"argument --data: collected with seed {ds.meta['seed']}, the model's training data's seed: its "
                        "samples may be ones the network learnt; collect with another seed", "bad_input")
    if len(ds) < MIN_SAMPLES:
        raise UserError(f"argument --data: {len(ds)} samples; fitting the head needs at least {MIN_SAMPLES}", "bad_input")
    tactile = ds["tactile"] if net.variant != "ft" else None
    wrench = ds["wrench"] if net.variant != "tactile" else None
    feats, errors = held_out_errors(net, tactile, wrench, ds["R_WG"], ds["z_gt"])
    large = int((errors > ERROR_BOUND).sum())
    if min(large, len(errors) - large) < MIN_EACH:
        raise UserError(f"argument --data: {large} of {len(errors)} estimates are off by more than {ERROR_BOUND} rad: "
                        f"the head needs at least {MIN_EACH} on each side", "bad_input")
    head = fit_error_head(feats, errors)
    refused = head.probability(feats) > MAX_ERROR_PROBABILITY
    fitted_on = {"path": str(a.data), "seed": ds.meta.get("seed"), "samples": len(ds), "objects": sorted(set(ds.objects))}
    with_error_head(a.model, a.out, head, fitted_on)
    stats = {
        "model": str(a.model), "out": str(a.out), "variant": net.variant, "samples": len(ds),
        "mean_error": float(errors.mean()), "share_above_bound": large / len(errors), "bound": ERROR_BOUND,
        "max_error_probability": MAX_ERROR_PROBABILITY, "share_refused": float(refused.mean()),
        "mean_error_kept": float(errors[~refused].mean()) if (~refused).any() else None,
        "mean_error_refused": float(errors[refused].mean()) if refused.any() else None,
    }
    say(a)(f"fitted the error head of {a.model} on {len(ds)} samples of {a.data}")
    kept = "-" if stats["mean_error_kept"] is None else f"{stats['mean_error_kept']:.3f}"
    emit(stats, a.json, f"{net.variant}: mean error {errors.mean():.3f} rad, {100 * large / len(errors):.1f} % above "
                        f"{ERROR_BOUND} rad; the head refuses {100 * refused.mean():.1f} % (kept: mean error {kept} rad)"
                        f"\nwrote {a.out}")
    return 0
