"""The paper's real-robot figures (Tables II and III): (success %, mean angular error, std)."""

from __future__ import annotations

PAPER = {
    "cylinder": {"mocap": (90, None, None), "tactile": (95, 0.06, 0.03), "tactile_ft": (90, 0.08, 0.04), "ft": (15, 0.38, 0.26), "pca": (90, 0.07, 0.02), "hough": (80, 0.09, 0.04)},
    "cuboid": {"mocap": (95, None, None), "tactile": (85, 0.17, 0.12), "tactile_ft": (75, 0.16, 0.19), "ft": (25, 0.39, 0.32), "pca": (10, 0.83, 0.42), "hough": (10, 0.76, 0.37)},
    "pringles": {"tactile": (90, 0.07, 0.03), "tactile_ft": (85, 0.13, 0.20), "pca": (90, 0.08, 0.06), "hough": (85, 0.11, 0.06)},
    "glue_bottle": {"tactile": (85, 0.08, 0.04), "tactile_ft": (80, 0.09, 0.04), "pca": (90, 0.07, 0.03), "hough": (80, 0.10, 0.03)},
    "tabasco": {"tactile": (85, 0.10, 0.13), "tactile_ft": (70, 0.16, 0.10), "pca": (15, 0.79, 0.61), "hough": (60, 0.20, 0.30)},
    "mallow_pop": {"tactile": (80, 0.16, 0.10), "tactile_ft": (70, 0.14, 0.10), "pca": (20, 0.70, 0.45), "hough": (50, 0.35, 0.37)},
    "cheez_it": {"tactile": (80, 0.10, 0.06), "tactile_ft": (85, 0.05, 0.06), "pca": (80, 0.09, 0.05), "hough": (70, 0.12, 0.08)},
    "shampoo": {"tactile": (85, 0.06, 0.03), "tactile_ft": (75, 0.10, 0.06), "pca": (75, 0.08, 0.0), "hough": (70, 0.16, 0.32)},
    "lipstick": {"tactile": (90, None, None), "tactile_ft": (80, None, None), "pca": (85, None, None), "hough": (80, None, None)},
}
PAPER_AVERAGE = {
    "train": {"mocap": (92.5, None, None), "tactile": (90, 0.11, 0.08), "tactile_ft": (87.5, 0.12, 0.08), "ft": (20, 0.38, 0.29), "pca": (50, 0.45, 0.22), "hough": (45, 0.42, 0.21)},
    "unseen": {"tactile": (85, 0.09, 0.07), "tactile_ft": (77, 0.12, 0.10), "pca": (65, 0.30, 0.24), "hough": (70, 0.17, 0.17)},
}
