"""The pad's electronics: per-taxel forces (N) -> normalised readings in [0, 1], as the driver gives.

Stages, in order: foam crosstalk (Gaussian spread, sigma in taxels, force leaving the pad edge is
lost); transfer curve; per-pad gain and per-taxel gain spread; static offsets of unloaded taxels;
read noise (``noise_std + noise_relative * reading``); stuck taxels; clipping and quantisation to
``bits``. Two transfer curves: ``hyperbolic`` (the piezo-resistive voltage divider of the Myrmex,
``f / (f + half_scale_force)``: half scale at ``half_scale_force`` N, saturating towards 1) and
``linear`` (``f / full_scale_force`` with a soft knee above ``saturation_knee``: the ideal model).
Per-sensor draws (gains, offsets) are fixed by ``seed``; noise comes from a running stream.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StuckTaxel:
    pad: int  # 0 left, 1 right
    row: int
    column: int
    value: float  # reading in [0, 1], whatever the load


@dataclass(frozen=True)
class ReadoutConfig:
    transfer: str = "hyperbolic"  # hyperbolic | linear
    half_scale_force: float = 0.16  # N (hyperbolic)
    full_scale_force: float = 1.5  # N (linear)
    saturation_knee: float = 1.0  # linear only; 1 = hard clip
    pad_gain: tuple[float, float] = (1.0, 1.0)
    gain_spread: float = 0.08
    crosstalk_sigma: float = 0.0  # taxels
    offset_fraction: float = 0.0
    offset_range: tuple[float, float] = (0.02, 0.05)
    noise_std: float = 0.0
    noise_relative: float = 0.0
    stuck: tuple[StuckTaxel, ...] = ()
    dead_fraction: float = 0.0
    bits: int = 12


def _gauss_kernel(sigma: float) -> np.ndarray:
    r = max(1, int(np.ceil(2.5 * sigma)))
    x = np.arange(-r, r + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def spread(img: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Separable convolution over the last two axes with zero padding (terms summed in kernel order)."""
    r = len(kernel) // 2
    n, h, w = img.shape
    p = np.zeros((n, h + 2 * r, w + 2 * r))
    p[:, r : r + h, r : r + w] = img
    tmp = kernel[0] * p[:, :, 0:w]
    for i in range(1, len(kernel)):
        tmp += kernel[i] * p[:, :, i : i + w]
    out = kernel[0] * tmp[:, 0:h, :]
    for i in range(1, len(kernel)):
        out += kernel[i] * tmp[:, i : i + h, :]
    return out


class Readout:
    """One physical pair of pads (its gains, offsets and stuck taxels are fixed at construction)."""

    def __init__(self, config: ReadoutConfig, shape: tuple[int, int, int], seed: int = 0):
        self.config = config
        self.shape = shape
        rng = np.random.default_rng(seed)
        c = config
        self.gain = np.clip(1.0 + c.gain_spread * rng.standard_normal(shape), 0.5, 1.5)
        self.gain *= np.asarray(c.pad_gain, dtype=float)[:, None, None]
        lo, hi = c.offset_range
        self.offset = np.where(rng.random(shape) < c.offset_fraction, rng.uniform(lo, hi, shape), 0.0)
        self.alive = rng.random(shape) >= c.dead_fraction
        self._kernel = _gauss_kernel(c.crosstalk_sigma) if c.crosstalk_sigma > 0 else None
        self._noise = np.random.default_rng(seed + 1)
        self._levels = (1 << c.bits) - 1

    def reseed_noise(self, seed: int) -> None:
        """Restart the read-noise stream (gains, offsets and stuck taxels stay)."""
        self._noise = np.random.default_rng(seed)

    def transfer(self, forces: np.ndarray) -> np.ndarray:
        c = self.config
        f = np.maximum(np.asarray(forces, dtype=float), 0.0)
        if c.transfer == "hyperbolic":
            return f / (f + c.half_scale_force)
        x = f / c.full_scale_force
        if c.saturation_knee < 1.0:
            k = c.saturation_knee
            x = np.where(x > k, k + (1 - k) * np.tanh((x - k) / (1 - k)), x)
        return x

    def read(self, forces: np.ndarray) -> np.ndarray:
        """forces (2, rows, columns) in N -> float32 readings in [0, 1]."""
        c = self.config
        f = np.asarray(forces, dtype=float)
        if self._kernel is not None and f.any():  # spreading nothing gives exactly nothing
            f = spread(f, self._kernel)
        x = self.transfer(f) * self.gain + self.offset
        if c.noise_std > 0 or c.noise_relative > 0:
            x = x + (c.noise_std + c.noise_relative * x) * self._noise.standard_normal(x.shape)
        x = np.clip(x, 0.0, 1.0) * self.alive
        for s in c.stuck:
            x[s.pad, s.row, s.column] = s.value
        return (np.round(x * self._levels) / self._levels).astype(np.float32)
