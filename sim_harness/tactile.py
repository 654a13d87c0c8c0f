"""Simulated Myrmex pads: geometric pressure images from rays, and the sensor model.

Taxel layout (both pads 16 x 16, 5 mm pitch, frame axes = G axes, see motion.description):
  row r (0..15)    : z_G = (7.5 - r) * 5 mm   (row 0 at the fingertips)
  column c (0..15) : left pad  x_G = (c - 7.5) * 5 mm
                     right pad x_G = -(c - 7.5) * 5 mm  (the pads are identical sensors facing each
                     other, so the right pad's columns run along -x_G)
Hence ``np.fliplr(right)`` is aligned with ``left`` (the baselines' merge) and, in that merged image,
up (decreasing row) is +z_G and right (increasing column) is +x_G.

Pressure model: from every pad point a ray travels along the pad's inward normal; the gap between
pad surface and object (negative where pybullet lets the soft pad penetrate) becomes a virtual
indentation max(0, compliance - gap) (a Winkler foundation); the per-taxel indentation (averaged over
``supersample``^2 rays) is scaled so that the image sums to the pad's contact force. Rays are
intersected analytically with cylinders and boxes in numpy (no pybullet ray casts).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from motion.description import PAD_TAXELS, TAXEL_PITCH


@dataclass(frozen=True)
class Primitive:
    """A convex piece of an object: kind 'cylinder' (radius, half_height) or 'box' (half extents),
    posed in the object frame O by (R_OP, p_OP)."""

    kind: str
    dims: tuple[float, ...]
    R_OP: np.ndarray
    p_OP: np.ndarray


def pad_points(supersample: int, side: int) -> np.ndarray:
    """Ray origins on a pad surface in the pad (finger link) frame, (16*16*k*k, 3), ordered
    row-major over taxels then sub-samples. ``side`` = +1 left pad, -1 right pad."""
    k = supersample
    sub = (np.arange(k) + 0.5) / k - 0.5  # offsets in taxel units
    idx = np.arange(PAD_TAXELS)
    r = idx[:, None, None, None] + sub[None, None, :, None]
    c = idx[None, :, None, None] + sub[None, None, None, :]
    r = np.broadcast_to(r, (PAD_TAXELS, PAD_TAXELS, k, k))
    c = np.broadcast_to(c, (PAD_TAXELS, PAD_TAXELS, k, k))
    x = side * (c - 7.5) * TAXEL_PITCH
    z = (7.5 - r) * TAXEL_PITCH
    pts = np.stack([x, np.zeros_like(x), z], axis=-1)
    return pts.reshape(-1, 3)


def _slab(o: np.ndarray, d: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Entry/exit parameters of rays o + t d (scalar direction component d) through |x| <= h."""
    if abs(d) < 1e-12:
        inside = np.abs(o) <= h
        return np.where(inside, -np.inf, np.inf), np.where(inside, np.inf, -np.inf)
    t1 = (-h - o) / d
    t2 = (h - o) / d
    return (t1, t2) if d > 0 else (t2, t1)


def _ray_box(o: np.ndarray, d: np.ndarray, h) -> tuple[np.ndarray, np.ndarray]:
    tn, tf = _slab(o[:, 0], d[0], h[0])
    for k in (1, 2):
        a, b = _slab(o[:, k], d[k], h[k])
        tn, tf = np.maximum(tn, a), np.minimum(tf, b)
    return tn, tf


def _ray_cylinder(o: np.ndarray, d: np.ndarray, r: float, hh: float) -> tuple[np.ndarray, np.ndarray]:
    """Cylinder about z_P of radius r and half height hh; d is one direction for all rays."""
    a = d[0] ** 2 + d[1] ** 2
    c = o[:, 0] ** 2 + o[:, 1] ** 2 - r * r
    if a < 1e-12:
        inside = c <= 0
        tn, tf = np.where(inside, -np.inf, np.inf), np.where(inside, np.inf, -np.inf)
    else:
        b = 2 * (o[:, 0] * d[0] + o[:, 1] * d[1])
        disc = b * b - 4 * a * c
        sq = np.sqrt(np.maximum(disc, 0.0))
        miss = disc < 0
        tn = np.where(miss, np.inf, (-b - sq) / (2 * a))
        tf = np.where(miss, -np.inf, (-b + sq) / (2 * a))
    z1, z2 = _slab(o[:, 2], d[2], hh)
    return np.maximum(tn, z1), np.minimum(tf, z2)


def ray_gaps(
    origins_W: np.ndarray, direction_W: np.ndarray, R_WO: np.ndarray, p_WO: np.ndarray, prims: list[Primitive]
) -> np.ndarray:
    """Signed distance along the ray from each origin to the object's first surface (negative when
    the origin is inside the object, +inf when the ray misses or the object is behind)."""
    gap = np.full(len(origins_W), np.inf)
    for pr in prims:
        R = R_WO @ pr.R_OP
        p = p_WO + R_WO @ pr.p_OP
        o = (origins_W - p) @ R  # = R^T (x - p) row-wise
        d = R.T @ direction_W
        if pr.kind == "box":
            tn, tf = _ray_box(o, d, np.asarray(pr.dims))
        else:
            tn, tf = _ray_cylinder(o, d, pr.dims[0], pr.dims[1])
        hit = (tn <= tf) & (tf > 0)
        gap = np.where(hit, np.minimum(gap, tn), gap)
    return gap


def indentation_image(gaps: np.ndarray, supersample: int, compliance: float) -> np.ndarray:
    """Per-taxel mean virtual indentation (m), (16, 16), from the rays' gaps."""
    ind = np.clip(compliance - gaps, 0.0, 3.0 * compliance)
    k2 = supersample * supersample
    return ind.reshape(PAD_TAXELS, PAD_TAXELS, k2).mean(axis=2)


def force_image(indentation: np.ndarray, pad_force: float) -> np.ndarray:
    """Per-taxel force (N): the indentation pattern scaled so that it sums to ``pad_force``."""
    s = float(indentation.sum())
    if s <= 0.0 or pad_force <= 0.0:
        return np.zeros_like(indentation)
    return indentation * (pad_force / s)


@dataclass(frozen=True)
class SensorConfig:
    """Myrmex sensor model. Forces in N, images normalised to [0, 1] (1 = full scale).

    full_scale_force: force on one taxel that reads 4095 (1.0).
    shear_crosstalk: fraction of the tangential (friction) load carried by the pads that the foam
        sensor reads as pressure; it is what makes a table contact visible while the grip force is
        held constant.
    blur_sigma: neighbouring-taxel crosstalk, Gaussian sigma in taxels.
    gain_spread: per-taxel gain ~ N(1, gain_spread), fixed per sensor (seeded).
    noise_std: additive Gaussian read noise per frame (normalised units; 0.004 ~ 16 raw counts).
    saturation_knee: above this value the response compresses smoothly towards 1.
    dead_taxel_fraction: taxels that always read 0.
    bits: quantisation (12 for Myrmex).
    compliance: virtual indentation depth of the pad foam (m); supersample: rays per taxel side.
    """

    full_scale_force: float = 1.5
    shear_crosstalk: float = 0.3
    blur_sigma: float = 0.6
    gain_spread: float = 0.08
    noise_std: float = 0.004
    saturation_knee: float = 0.8
    dead_taxel_fraction: float = 0.0
    bits: int = 12
    compliance: float = 1.0e-3
    supersample: int = 4

    def __post_init__(self):
        for k, v in asdict(self).items():
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"SensorConfig.{k} must be finite and >= 0, got {v}")
        if self.full_scale_force <= 0 or self.compliance <= 0:
            raise ValueError("full_scale_force and compliance must be positive")
        if not (0 < self.saturation_knee <= 1) or not (0 <= self.dead_taxel_fraction < 1):
            raise ValueError("saturation_knee must be in (0, 1], dead_taxel_fraction in [0, 1)")
        if not (1 <= self.bits <= 16) or not (1 <= self.supersample <= 8):
            raise ValueError("bits must be in 1..16 and supersample in 1..8")

    @classmethod
    def ideal(cls) -> SensorConfig:
        """No blur, gain spread, noise or saturation: the geometric image, quantised."""
        return cls(blur_sigma=0.0, gain_spread=0.0, noise_std=0.0, saturation_knee=1.0)


def _gauss_kernel(sigma: float) -> np.ndarray:
    r = max(1, int(np.ceil(2.5 * sigma)))
    x = np.arange(-r, r + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return k / k.sum()


def _blur(img: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """Separable convolution with zero padding (force spreading off the pad edge is lost)."""
    r = len(kernel) // 2
    p = np.pad(img, ((0, 0), (r, r), (r, r)))
    n = img.shape[-1]
    tmp = sum(kernel[i] * p[:, :, i : i + n] for i in range(len(kernel)))
    return sum(kernel[i] * tmp[:, i : i + n, :] for i in range(len(kernel)))


class SensorModel:
    """Turns per-taxel forces of both pads (2, 16, 16) into normalised, noisy 12-bit readings.
    Per-sensor gains and dead taxels are drawn once from ``seed``; noise from a running stream."""

    def __init__(self, config: SensorConfig = SensorConfig(), seed: int = 0):
        self.config = config
        rng = np.random.default_rng(seed)
        shape = (2, PAD_TAXELS, PAD_TAXELS)
        self.gain = np.clip(1.0 + config.gain_spread * rng.standard_normal(shape), 0.5, 1.5)
        self.alive = rng.random(shape) >= config.dead_taxel_fraction
        self._kernel = _gauss_kernel(config.blur_sigma) if config.blur_sigma > 0 else None
        self._noise = np.random.default_rng(seed + 1)

    def reseed_noise(self, seed: int) -> None:
        """Restart the read-noise stream (gains and dead taxels stay), for reproducible episodes."""
        self._noise = np.random.default_rng(seed)

    def read(self, forces: np.ndarray) -> np.ndarray:
        """forces (2, 16, 16) in N -> float32 readings in [0, 1]."""
        c = self.config
        x = np.asarray(forces, dtype=float) / c.full_scale_force
        if self._kernel is not None:
            x = _blur(x, self._kernel)
        x = x * self.gain
        if c.noise_std > 0:
            x = x + c.noise_std * self._noise.standard_normal(x.shape)
        if c.saturation_knee < 1.0:
            k = c.saturation_knee
            x = np.where(x > k, k + (1 - k) * np.tanh((x - k) / (1 - k)), x)
        x = np.clip(x, 0.0, 1.0) * self.alive
        levels = (1 << c.bits) - 1
        return (np.round(x * levels) / levels).astype(np.float32)
