"""Is a tactile image like those a model was trained on? Pattern statistics with training bounds.

A network answers for any input, so a learned estimator refuses patterns that fall outside what its
training data held: per pad, the number of lit taxels (above ``LIT``) and the share of the pad's
reading that lies in its largest connected contact patch (8-neighbourhood). Sparse noise, single
hot taxels and scattered glitches fail these; a dead pad has no lit taxel at all. The bounds are the
training split's ``quantile`` per pad, stored in the model file (see ``estimators.train``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

LIT = 0.05
_EIGHT = np.ones((3, 3), dtype=bool)


def pad_patterns(tactile: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lit taxels per pad (2,), largest patch's share of each pad's reading (2,)) of one image."""
    t = np.asarray(tactile, dtype=float)
    lit = (t > LIT).reshape(2, -1).sum(axis=1)
    share = np.zeros(2)
    for p in (0, 1):
        lab, n = ndimage.label(t[p] > LIT, structure=_EIGHT)
        if n:
            mass = ndimage.sum(t[p], lab, range(1, n + 1))
            share[p] = float(np.max(mass) / max(np.sum(mass), 1e-12))
    return lit.astype(float), share


@dataclass(frozen=True)
class PatternBounds:
    """Lower bounds per pad (left, right) below which an image is unlike the training data."""

    min_lit: tuple[float, float]
    min_patch_share: tuple[float, float]

    @classmethod
    def from_images(cls, tactile: np.ndarray, quantile: float = 0.005) -> PatternBounds:
        stats = [pad_patterns(t) for t in np.asarray(tactile)]
        lit = np.array([s[0] for s in stats])
        share = np.array([s[1] for s in stats])
        return cls(tuple(float(v) for v in np.quantile(lit, quantile, axis=0)),
                   tuple(float(v) for v in np.quantile(share, quantile, axis=0)))

    @classmethod
    def from_dict(cls, d: dict) -> PatternBounds:
        lit, share = d["min_lit"], d["min_patch_share"]
        if not (len(lit) == 2 and len(share) == 2 and all(np.isfinite(v) and 0 <= v <= 1e4 for v in (*lit, *share))):
            raise ValueError("pattern bounds must be two finite non-negative numbers each")
        return cls((float(lit[0]), float(lit[1])), (float(share[0]), float(share[1])))

    def as_dict(self) -> dict:
        return {"min_lit": list(self.min_lit), "min_patch_share": list(self.min_patch_share)}

    def check(self, tactile: np.ndarray) -> str | None:
        """None if the image is within the bounds, else the reason."""
        lit, share = pad_patterns(tactile)
        for p, name in enumerate(("left", "right")):
            if lit[p] < self.min_lit[p]:
                return f"the {name} pad has {lit[p]:.0f} lit taxels, fewer than in 99.5 % of the training data ({self.min_lit[p]:.0f})"
            if share[p] < self.min_patch_share[p]:
                return (f"the {name} pad's contact is scattered (largest patch {100 * share[p]:.0f} % of its reading, "
                        f"training >= {100 * self.min_patch_share[p]:.0f} %): noise or glitches, not a contact")
        return None
