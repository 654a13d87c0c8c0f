"""``place-by-touch train``: the paper's network in its variants, from a collected dataset."""

from __future__ import annotations

import argparse
from pathlib import Path

from apps.cli.common import UserError, emit, out_dir, out_file, positive_int, say, seed

MIN_SAMPLES = 10


def add_parser(sub) -> None:
    t = sub.add_parser("train", help="train the network (paper protocol) and write model files and Table I",
                       description="Train tactile / tactile_ft / ft models; models record the dataset's sensor profile.")
    t.add_argument("--data", type=Path, required=True, help="dataset file from 'collect'")
    t.add_argument("--variant", choices=["tactile", "tactile_ft", "ft", "all"], default="tactile")
    t.add_argument("--epochs", type=positive_int, default=40)
    t.add_argument("--seed", type=seed, default=0)
    t.add_argument("--no-augment", action="store_true", help="no sensor-nuisance augmentation (default: on, see docs/design.md)")
    t.add_argument("--out", type=Path, default=Path("out/models"), help="folder for <variant>.npz")
    t.add_argument("--plots", type=Path, default=None, help="folder for the loss curves (default: --out)")
    t.add_argument("--table", type=Path, default=None, help="also write Table I (Markdown) here")
    t.add_argument("--force", action="store_true", help="replace existing model files in --out")
    t.add_argument("--json", action="store_true")
    t.add_argument("--no-progress", action="store_true")
    t.set_defaults(func=run)


def run(a: argparse.Namespace) -> int:
    from estimators.inference import VARIANTS
    from estimators.model_io import MODEL_SUFFIX
    from sim_harness.dataset import DatasetError, load_dataset

    variants = list(VARIANTS) if a.variant == "all" else [a.variant]
    try:
        ds = load_dataset(a.data)
    except DatasetError as exc:
        raise UserError(f"argument --data: {exc}", "bad_input") from None
    if len(ds) < MIN_SAMPLES:
        raise UserError(f"argument --data: {len(ds)} samples; training needs at least {MIN_SAMPLES}", "bad_input")
    out = out_dir(a.out)
    existing = [v for v in variants if (out / f"{v}{MODEL_SUFFIX}").exists()]
    if existing and not a.force:
        raise UserError(f"argument --out: {out} already holds {', '.join(f'{v}{MODEL_SUFFIX}' for v in existing)} (use --force to replace)", "bad_output")
    if a.table is not None:
        out_file(a.table, "--table", suffix=".md")
    if a.plots is not None:
        out_dir(a.plots, "--plots")
    from sim_harness.training import table1_markdown, train_variants

    say(a)(f"training {', '.join(variants)} on {len(ds)} samples ({a.data})")
    results = train_variants(a.data, variants, a.epochs, a.seed, out, not a.no_augment, not a.no_progress, a.plots)
    if a.table:
        a.table.parent.mkdir(parents=True, exist_ok=True)
        sensor = (ds.meta.get("sensor") or {}).get("name", "?")
        a.table.write_text(table1_markdown(results, "make models", sensor))
    lines = [f"{v:11s} held-out loss {r['best_test_loss_running_mean']:.4f} rad in {r['wall_time_s']:.0f} s" for v, r in results.items()]
    emit({"variants": results, "out": str(out)}, a.json, "\n".join(lines) + f"\nwrote {out}")
    return 0
