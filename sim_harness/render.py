"""Offscreen pictures (TinyRenderer): scene snapshots, pad images, the demo's storyboard."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from estimators.sensor_profile import default_layout
from sim_harness.world import SimWorld, p


def snapshot(world: SimWorld, width: int = 400, height: int = 300, target=None, distance: float = 1.0,
             yaw: float = 50.0, pitch: float = -12.0) -> np.ndarray:
    """RGB image (H, W, 3) uint8 of the scene, looking at the gripper."""
    if target is None:
        target = world.tcp_pose()[:3, 3] - np.array([0.0, 0.0, 0.12])
    view = p.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch, 0, 2, physicsClientId=world.cid)
    proj = p.computeProjectionMatrixFOV(50, width / height, 0.05, 5.0, physicsClientId=world.cid)
    _, _, rgb, _, _ = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=world.cid)
    return np.asarray(rgb, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def _pads_axes(axes, tactile: np.ndarray, z_p_G, z_gt_G, layout) -> None:
    """Both pads and their merge, each in the canonical view (up = +z_G, right = +x_G)."""
    left, right = layout.canonical(tactile[0], 0), layout.canonical(tactile[1], 1)
    merged = layout.merge(tactile)
    c = (np.array(merged.shape[::-1]) - 1) / 2
    for ax, img, title in zip(axes, (left, right, merged), ("left pad", "right pad (as seen from the left)", "merged"), strict=True):
        ax.imshow(img, cmap="magma", vmin=0, vmax=max(0.05, float(tactile.max())))
        ax.set_title(title, fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    ax = axes[2]
    for z, colour, label in ((z_gt_G, "cyan", "ground truth"), (z_p_G, "lime", "estimate")):
        if z is None:
            continue
        # canonical view: column -> +x_G, row -> -z_G
        dx, dy = z[0], -z[2]
        n = np.hypot(dx, dy) or 1.0
        r = 0.9 * min(c)
        ax.annotate("", xy=(c[0] + r * dx / n, c[1] + r * dy / n), xytext=(c[0], c[1]),
                    arrowprops={"arrowstyle": "->", "color": colour, "lw": 2})
        ax.plot([], [], color=colour, label=label)
    if z_p_G is not None or z_gt_G is not None:
        ax.legend(fontsize=6, loc="lower right")


def save_pads(path: str | Path, tactile: np.ndarray, z_p_G=None, z_gt_G=None, title: str = "", layout=None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(8, 3))
    _pads_axes(axes, tactile, z_p_G, z_gt_G, layout or default_layout())
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def save_storyboard(path: str | Path, frames: list[tuple[str, np.ndarray]], tactile=None, z_p_G=None, z_gt_G=None,
                    title: str = "", layout=None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(frames)
    rows = 2 if tactile is not None else 1
    fig = plt.figure(figsize=(3.2 * max(n, 3), 2.8 * rows + 0.4), layout="constrained")
    cols = 12 if n <= 6 else 2 * n
    grid = fig.add_gridspec(rows, cols)
    span = cols // max(n, 1)
    for i, (label, img) in enumerate(frames):
        ax = fig.add_subplot(grid[0, i * span : (i + 1) * span])
        ax.imshow(img)
        ax.set_title(label, fontsize=9)
        ax.axis("off")
    if tactile is not None:
        w = cols // 3
        axes = [fig.add_subplot(grid[1, w * i : w * (i + 1)]) for i in range(3)]
        _pads_axes(axes, tactile, z_p_G, z_gt_G, layout or default_layout())
    fig.suptitle(title, fontsize=10)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)
