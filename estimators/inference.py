"""The trained network's forward pass in numpy: what the skill runs, without importing torch.

:class:`estimators.network.PlacingNet` (torch) is what trains; a model file holds its weights as
plain arrays (:mod:`estimators.model_io`) and :class:`NumpyPlacingNet` evaluates the same function
on them: Conv 3x3 (16) -> ReLU -> Conv 3x3 (32) -> ReLU -> flatten (channel, row, column order) for
the pads, the standardised wrench for the F/T variants, two hidden layers of ``hidden`` (ReLU;
dropout is the identity at inference), a 6D output turned into R^G_O' by Gram-Schmidt. Why not
torch at run time: importing it costs 1.5 s of a 5.7 s demo and most of a ROS node's start-up, for
two small convolutions (docs/design.md). ``tests/test_estimators.py`` holds it equal to the torch
module on random weights and inputs.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

VARIANTS = ("tactile", "tactile_ft", "ft")
KERNEL = 3  # px, both convolutions
CHANNELS = (2, 16, 32)  # the pads stacked, then the two convolutions' outputs
NORMALIZE_EPS = 1e-8  # as torch.nn.functional.normalize's default in PlacingNet's Gram-Schmidt


def conv_output(size: int, stride: int) -> int:
    """Length of one axis after a valid 3x3 convolution with ``stride``."""
    return (size - KERNEL) // stride + 1


def conv_grid(stride: int, pads: tuple[int, int]) -> tuple[int, int]:
    """(rows, columns) of the second convolution's output for pads of ``pads`` taxels."""
    rows, cols = (conv_output(conv_output(n, stride), stride) for n in pads)
    return rows, cols


def expected_shapes(variant: str, stride: int, hidden: int, pads: tuple[int, int]) -> dict[str, tuple[int, ...]]:
    """The weight arrays a model of this architecture holds, by name (PlacingNet's state_dict keys)."""
    shapes: dict[str, tuple[int, ...]] = {}
    n_feat = 0
    if variant != "ft":
        shapes.update({"conv.0.weight": (CHANNELS[1], CHANNELS[0], KERNEL, KERNEL), "conv.0.bias": (CHANNELS[1],),
                       "conv.2.weight": (CHANNELS[2], CHANNELS[1], KERNEL, KERNEL), "conv.2.bias": (CHANNELS[2],)})
        rows, cols = conv_grid(stride, pads)
        n_feat += CHANNELS[2] * rows * cols
    if variant != "tactile":
        n_feat += 6
    shapes.update({"ft_mean": (6,), "ft_std": (6,), "feat_mean": (hidden,), "feat_precision": (hidden, hidden),
                   "mlp.0.weight": (hidden, n_feat), "mlp.0.bias": (hidden,), "mlp.3.weight": (hidden, hidden),
                   "mlp.3.bias": (hidden,), "mlp.6.weight": (6, hidden), "mlp.6.bias": (6,)})
    return shapes


def _normalize(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), NORMALIZE_EPS)


def gram_schmidt(x6: np.ndarray) -> np.ndarray:
    """(B, 6) -> (B, 3, 3) proper rotations: x = a1/|a1|, z = x cross a2 normalised, y = z cross x."""
    x = _normalize(x6[:, :3])
    z = _normalize(np.cross(x, x6[:, 3:]))
    return np.stack([x, np.cross(z, x), z], axis=2)


class NumpyPlacingNet:
    """PlacingNet's inference on float32 arrays. ``weights``: name -> array, as
    :func:`expected_shapes` lists them (checked by the caller, :func:`estimators.model_io.load_model`)."""

    def __init__(self, variant: str, stride: int, hidden: int, pads: tuple[int, int], weights: Mapping[str, np.ndarray]):
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        self.variant, self.stride, self.hidden, self.pads = variant, stride, hidden, tuple(pads)
        self.w = {k: np.asarray(v, dtype=np.float32) for k, v in weights.items()}
        # Run-time layout: images channels-last (B, H, W, C), so that a convolution is one matrix
        # product of its unfolded 3x3 windows (im2col) and the first hidden layer takes the
        # features in (row, column, channel) order: its columns are permuted once, here.
        self._kernels = {}
        self._mlp0 = self.w["mlp.0.weight"].T.copy()  # (n_feat, hidden)
        if variant != "ft":
            for layer in ("conv.0", "conv.2"):
                k = self.w[f"{layer}.weight"]  # (out, in, 3, 3): unfolded windows are (in, 3, 3) per position
                self._kernels[layer] = np.ascontiguousarray(k.reshape(k.shape[0], -1).T)
            rows, cols = conv_grid(stride, pads)
            n_conv = CHANNELS[2] * rows * cols
            chw = np.arange(n_conv).reshape(CHANNELS[2], rows, cols)
            self._mlp0[:n_conv] = self._mlp0[:n_conv][chw.transpose(1, 2, 0).ravel()]

    def _conv_relu(self, x: np.ndarray, layer: str) -> np.ndarray:
        """(B, H, W, C_in) -> (B, H', W', C_out): valid 3x3 convolution with the stride, then ReLU."""
        s = self.stride
        win = sliding_window_view(x, (KERNEL, KERNEL), axis=(1, 2))[:, ::s, ::s]  # (B, H', W', C_in, 3, 3)
        b, h, w = win.shape[:3]
        y = win.reshape(b * h * w, -1) @ self._kernels[layer]
        y += self.w[f"{layer}.bias"]
        return np.maximum(y, 0.0, out=y).reshape(b, h, w, -1)

    def features(self, tactile: np.ndarray | None, wrench: np.ndarray | None) -> np.ndarray:
        """The last hidden layer's activations (B, hidden). tactile: (B, 2, rows, columns); wrench: (B, 6)."""
        feats = []
        if self.variant != "ft":
            x = np.asarray(tactile, dtype=np.float32).transpose(0, 2, 3, 1)
            x = self._conv_relu(self._conv_relu(x, "conv.0"), "conv.2")
            feats.append(x.reshape(x.shape[0], -1))
        if self.variant != "tactile":
            feats.append((np.asarray(wrench, dtype=np.float32) - self.w["ft_mean"]) / self.w["ft_std"])
        h = np.concatenate(feats, axis=1) if len(feats) > 1 else feats[0]
        h = np.maximum(h @ self._mlp0 + self.w["mlp.0.bias"], 0.0)
        return np.maximum(h @ self.w["mlp.3.weight"].T + self.w["mlp.3.bias"], 0.0)

    def rotation(self, feats: np.ndarray) -> np.ndarray:
        """(B, hidden) -> (B, 3, 3) R^G_O'."""
        return gram_schmidt(feats @ self.w["mlp.6.weight"].T + self.w["mlp.6.bias"])

    def __call__(self, tactile: np.ndarray | None, wrench: np.ndarray | None) -> np.ndarray:
        return self.rotation(self.features(tactile, wrench))

    def mahalanobis(self, feats: np.ndarray) -> np.ndarray:
        """(B,) distance of features from the training set's, in units of its spread."""
        d = feats - self.w["feat_mean"]
        return np.sqrt(np.maximum(np.einsum("bi,ij,bj->b", d, self.w["feat_precision"], d), 0.0))
