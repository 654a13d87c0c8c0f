"""The statistics that compare real and simulated pad images (one image pair -> one row).

Taxels above ``LIT`` (0.05, the authors' robot threshold) count as lit. Per pair: lit taxels,
peak and summed reading per pad; the right/left summed ratio; the IoU of the two pads' lit areas
overlaid in the canonical view (left on mirrored right); the angle (deg, 0..90) between the two
pads' principal axes, each fitted alone; whether the authors' Hough baseline finds a line (OpenCV
semantics: 1 taxel, 1 deg, a line needs more than 7 votes on the merged binary image). The noise
floor is the median over taxels of the frame-to-frame read noise of a still grasp.
"""

from __future__ import annotations

import numpy as np

from estimators.sensor_profile import PadLayout

LIT = 0.05
HOUGH_VOTES = 7  # cv2.HoughLines(..., 1, pi/180, 7): a line needs more than 7 votes
PAD_STATS = ("lit", "peak", "sum")
PAIR_STATS = ("ratio", "iou", "axis_deg", "hough_no_line")
STATISTICS = tuple(f"{s}_{p}" for s in PAD_STATS for p in ("left", "right")) + PAIR_STATS
_THETAS = np.deg2rad(np.arange(180))


def principal_angle(img: np.ndarray) -> float:
    """Angle (rad, image axes: column right, row down) of the weighted principal axis."""
    w = img / img.sum()
    r, c = np.mgrid[0 : img.shape[0], 0 : img.shape[1]]
    mr, mc = (w * r).sum(), (w * c).sum()
    C = np.array([[(w * (c - mc) ** 2).sum(), (w * (r - mr) * (c - mc)).sum()],
                  [(w * (r - mr) * (c - mc)).sum(), (w * (r - mr) ** 2).sum()]])
    v = np.linalg.eigh(C)[1][:, 1]
    return float(np.arctan2(v[1], v[0]))


def line_angle_difference(a: float, b: float) -> float:
    """Angle between two undirected lines (rad, 0..pi/2)."""
    d = abs(a - b) % np.pi
    return min(d, np.pi - d)


def hough_votes(binary: np.ndarray) -> int:
    """Votes of the strongest line (rho step 1 taxel, theta step 1 deg), as OpenCV counts them."""
    r, c = np.nonzero(binary)
    if len(r) == 0:
        return 0
    rho = np.round(c[:, None] * np.cos(_THETAS) + r[:, None] * np.sin(_THETAS)).astype(int)
    rho -= rho.min(axis=0)
    return int(max(np.bincount(rho[:, j]).max() for j in range(rho.shape[1])))


def pair_statistics(tactile: np.ndarray, layout: PadLayout) -> dict[str, float]:
    """All per-pair statistics of one (2, rows, columns) image, pads in the canonical view."""
    left, right = layout.canonical(tactile[0], 0), layout.canonical(tactile[1], 1)
    bl, br = left > LIT, right > LIT
    out: dict[str, float] = {}
    for name, img, lit in (("left", left, bl), ("right", right, br)):
        out[f"lit_{name}"] = float(lit.sum())
        out[f"peak_{name}"] = float(img.max())
        out[f"sum_{name}"] = float(img.sum())
    out["ratio"] = float(right.sum() / max(left.sum(), 1e-6))
    out["iou"] = float((bl & br).sum() / max(1, (bl | br).sum()))
    if bl.sum() >= 2 and br.sum() >= 2:
        a = principal_angle(np.where(bl, left, 0.0))
        b = principal_angle(np.where(br, right, 0.0))
        out["axis_deg"] = float(np.degrees(line_angle_difference(a, b)))
    else:
        out["axis_deg"] = float("nan")
    out["hough_no_line"] = float(hough_votes((left + right) / 2 > LIT) <= HOUGH_VOTES)
    return out


def noise_floor(frames: np.ndarray) -> float:
    """Median over taxels of the frame-to-frame read noise (std of differences / sqrt 2) of a
    still sequence (T, ...)."""
    f = np.asarray(frames, dtype=float)
    return float(np.median(np.diff(f, axis=0).std(axis=0) / np.sqrt(2)))


def summarise(rows: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    """Per statistic: p10, median, p90 (rates: the mean, with a binomial 80 % band)."""
    out = {}
    for k in STATISTICS:
        v = np.array([r[k] for r in rows], dtype=float)
        v = v[np.isfinite(v)]
        if len(v) == 0:
            out[k] = {"p10": float("nan"), "median": float("nan"), "p90": float("nan"), "n": 0}
        elif k == "hough_no_line":
            m = float(v.mean())
            half = 1.2816 * np.sqrt(max(m * (1 - m), 0.25 / len(v)) / len(v))
            out[k] = {"p10": max(0.0, m - half), "median": m, "p90": min(1.0, m + half), "n": len(v)}
        else:
            out[k] = {"p10": float(np.percentile(v, 10)), "median": float(np.median(v)), "p90": float(np.percentile(v, 90)), "n": len(v)}
    return out
