"""Training the shipped models from a collected dataset: the variants, their loss curves and Table I.

Models are written only after training succeeded, each atomically (``estimators.model_io``), and
record the sensor profile the dataset was collected with.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

PAPER_TABLE1 = {"tactile": 0.03, "ft": 0.43, "tactile_ft": 0.05}  # rad, the paper's Table I
NAMES = {"tactile": "Tactile", "ft": "F/T", "tactile_ft": "Tactile + F/T"}


def plot_losses(res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = res.history
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(h["train"], lw=0.6, alpha=0.6, label="train (batch)")
    at = h["test_batch"]
    ax.plot(at, h["test"], lw=0.6, alpha=0.6, label=f"held-out (every {res.config.eval_every} batches)")
    ax.plot(at, h["test_running_mean"], lw=1.5, label=f"held-out, mean of last {res.config.window}")
    ax.axhline(res.best_test_loss, color="k", ls="--", lw=0.8, label=f"best running mean {res.best_test_loss:.4f} rad")
    ax.set_yscale("log")
    ax.set_xlabel("batch")
    ax.set_ylabel("angular loss (rad)")
    ax.set_title(f"{res.config.variant}: {res.config.epochs} epochs")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def train_variants(data_path: Path, variants: list[str], epochs: int, seed: int, out: Path, augment: bool = False,
                   progress: bool = True, plots: Path | None = None, on_line: Callable[[str], None] | None = None) -> dict:
    """Train each variant on one dataset; write <variant>.npz and <variant>_metrics.json to ``out``
    and <variant>_loss.png to ``plots`` (default: ``out``). Returns the metrics per variant."""
    from tqdm import tqdm

    from estimators.model_io import MODEL_SUFFIX, save_model
    from estimators.sensor_profile import parse_layout
    from estimators.train import TrainConfig, result_meta, train
    from sim_harness.dataset import DatasetError, load_dataset

    ds = load_dataset(data_path)
    sensor = ds.meta.get("sensor") or {}
    if "layout" not in sensor:
        raise DatasetError(f"{data_path}: the dataset records no sensor layout")
    layout = parse_layout(sensor["layout"], f"{data_path}: meta.sensor")
    if tuple(ds["tactile"].shape[1:]) != layout.shape:
        raise DatasetError(f"{data_path}: tactile arrays {ds['tactile'].shape[1:]} do not match the recorded layout {layout.shape}")
    results, trained = {}, {}
    for v in variants:  # train everything first: nothing is written unless all variants trained
        bar = tqdm(desc=f"train {v}", unit="batch", disable=not progress)

        def on_batch(step, total, loss, bar=bar):
            bar.total = total
            bar.update(1)
            bar.set_postfix(loss=f"{loss:.3f}")

        res = train(ds.arrays, TrainConfig(variant=v, epochs=epochs, seed=seed, augment=augment), on_batch)
        bar.close()
        trained[v] = res
    out.mkdir(parents=True, exist_ok=True)
    plots = plots or out
    plots.mkdir(parents=True, exist_ok=True)
    fingerprint = {k: sensor[k] for k in ("name", "layout", "raw_max", "inverted") if k in sensor}
    for v, res in trained.items():
        meta = result_meta(res, ds.meta, str(data_path))
        save_model(res.net, out / f"{v}{MODEL_SUFFIX}", meta, layout, fingerprint)
        (out / f"{v}_metrics.json").write_text(json.dumps(meta["metrics"], indent=2))
        plot_losses(res, plots / f"{v}_loss.png")
        results[v] = meta["metrics"]
    return results


def table1_markdown(results: dict, command: str, sensor: str) -> str:
    cols = [v for v in ("tactile", "ft", "tactile_ft") if v in results]
    lines = [
        "| | " + " | ".join(NAMES[c] for c in cols) + " |",
        "|---|" + "---|" * len(cols),
        f"| Test loss (rad), ours (simulation, sensor {sensor}) | "
        + " | ".join(f"{results[c]['best_test_loss_running_mean']:.3f}" for c in cols) + " |",
        "| Test loss (rad), paper (real robot) | " + " | ".join(f"{PAPER_TABLE1[c]:.2f}" for c in cols) + " |",
        "| Test loss of the kept weights, whole held-out set | "
        + " | ".join(f"{results[c]['test_loss_of_kept_weights']:.3f}" for c in cols) + " |",
        "| Training time (s, 2 CPU cores) | " + " | ".join(f"{results[c]['wall_time_s']:.0f}" for c in cols) + " |",
    ]
    return (
        "# Table I: held-out test loss by input modality\n\n"
        "Lowest running mean of the held-out loss over 10 consecutive evaluations (the paper: batches;\n"
        "since 2026-12-19 the held-out set is evaluated every 10 batches, `TrainConfig.eval_every`).\n"
        "Like the paper, this figure selects the checkpoint on the held-out split, so it is optimistic;\n"
        "the placing evaluation (docs/results.md) runs on fresh simulated episodes.\n\n"
        + "\n".join(lines)
        + f"\n\nRegenerate with:\n\n    {command}\n"
    )
