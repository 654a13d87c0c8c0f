"""The evaluation's PNG: success rate and angular error per object and method."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def error_bars(means: list[float], stds: list[float]) -> np.ndarray:
    """(2, n) lower and upper bar lengths: one standard deviation, the lower clipped at 0 rad (an
    angular error is never negative)."""
    m, sd = np.asarray(means, dtype=float), np.asarray(stds, dtype=float)
    return np.stack([np.minimum(sd, m), sd])


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    objs = list(summary["per_object"])
    methods = list(summary["methods"])
    x = np.arange(len(objs))
    w = 0.8 / max(1, len(methods))
    fig, axes = plt.subplots(2, 1, figsize=(max(8, 1.2 * len(objs) + 2), 7), sharex=True)
    for i, m in enumerate(methods):
        s = [summary["per_object"][o][m] for o in objs]
        axes[0].bar(x + i * w, [100 * (v["success_rate"] or 0) for v in s], w, label=m)
        means = [v["mean_angular_error"] or 0 for v in s]
        axes[1].bar(x + i * w, means, w, yerr=error_bars(means, [v["std_angular_error"] or 0 for v in s]), capsize=2)
    axes[0].set_ylabel("success (%)")
    axes[1].set_ylabel("angular error (rad)")
    axes[1].set_xticks(x + 0.4 - w / 2, objs, rotation=30, ha="right")
    axes[0].legend(ncol=len(methods), fontsize=8)
    for ax in axes:
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
