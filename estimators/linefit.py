"""The paper's line-fitting baselines: PCA and Hough on the merged pad image.

Merged image = (left + right) / 2 with both pads in the sensor profile's canonical view (row index
along -z_G, column index along +x_G; for the Myrmex that is ``left + fliplr(right)``), values at or
below the noise threshold set to 0. Both baselines find the object's axis as a line in the pad
(x_G, z_G) plane and turn it into R^G_O' with z_O' along that line. A line has two directions; the
placing normal is taken as the one pointing towards the palm (z_G component <= 0): a placing
normal pointing away from the palm could not be aligned with the object below the wrist anyway.
They work at any resolution: an observation that names its layout is read in that layout.
"""

from __future__ import annotations

import numpy as np

from estimators.base import Estimator
from estimators.sensor_profile import PadLayout
from estimators.types import Estimate, Observation, Status, frame_from_normal, invalid, validate


def merge_pads(tactile: np.ndarray, threshold: float, layout: PadLayout) -> np.ndarray:
    """Merged, thresholded image (left + right) / 2 in the canonical view."""
    m = layout.merge(tactile)
    return np.where(m > threshold, m, 0.0)


def axis_to_normal(dx: float, dz: float) -> np.ndarray:
    """Placing normal in G from a line direction (dx, dz) in the pad plane (sign towards palm)."""
    v = np.array([dx, 0.0, dz], dtype=float)
    v /= np.linalg.norm(v)
    if v[2] > 0 or (v[2] == 0 and v[0] > 0):
        v = -v
    return v


def weighted_moments(img: np.ndarray, layout: PadLayout) -> tuple[np.ndarray, np.ndarray]:
    """(mean (x, z), 2x2 covariance) of a canonical image as a distribution over taxel centres (m)."""
    w = img / img.sum()
    X, Zc = layout.canonical_xz()
    mx, mz = float((w * X).sum()), float((w * Zc).sum())
    dx, dz = X - mx, Zc - mz
    C = np.array([[(w * dx * dx).sum(), (w * dx * dz).sum()], [(w * dx * dz).sum(), (w * dz * dz).sum()]])
    return np.array([mx, mz]), C


def elongation(C: np.ndarray) -> tuple[float, np.ndarray]:
    """(1 - lambda_min / lambda_max, major eigenvector) of a 2x2 covariance."""
    vals, vecs = np.linalg.eigh(C)
    if vals[1] <= 0:
        return 0.0, vecs[:, 1]
    return float(1.0 - max(vals[0], 0.0) / vals[1]), vecs[:, 1]


class _LineEstimator(Estimator):
    def __init__(self, threshold: float = 0.02, min_elongation: float = 0.35, min_taxels: int = 6,
                 layout: PadLayout | None = None):
        super().__init__(layout)
        if not (0 <= threshold < 1) or not (0 <= min_elongation <= 1):
            raise ValueError("threshold must be in [0, 1) and min_elongation in [0, 1]")
        self.threshold = threshold
        self.min_elongation = min_elongation
        self.min_taxels = min_taxels

    def _estimate(self, obs: Observation) -> Estimate:
        if (why := validate(obs, self.layout, any_layout=True)) is not None:
            return invalid(why, self.name)
        layout = obs.layout or self.layout
        img = merge_pads(obs.tactile, self.threshold, layout)
        n_on = int((img > 0).sum())
        if n_on == 0:
            return Estimate(Status.NO_CONTACT, reason=f"no taxel above the noise threshold {self.threshold}", estimator=self.name)
        if n_on < self.min_taxels:
            return Estimate(Status.LOW_CONFIDENCE, confidence=0.0, reason=f"only {n_on} taxels in contact", estimator=self.name)
        return self._fit(img, layout)

    def _fit(self, img: np.ndarray, layout: PadLayout) -> Estimate: ...

    def _result(self, direction, conf: float, what: str, extras: dict) -> Estimate:
        R = frame_from_normal(axis_to_normal(*direction))
        if conf < self.min_elongation:
            return Estimate(
                Status.LOW_CONFIDENCE, R, conf,
                f"{what}: contact pattern does not determine an axis (elongation {conf:.2f} < {self.min_elongation})",
                self.name, extras,
            )
        return Estimate(Status.OK, R, conf, "", self.name, extras)


class PCAEstimator(_LineEstimator):
    """First principal component of the force-weighted taxel distribution. Confidence: elongation
    1 - lambda2/lambda1 of the covariance (0 for a round blob or a pad-filling patch)."""

    name = "pca"

    def _fit(self, img: np.ndarray, layout: PadLayout) -> Estimate:
        _, C = weighted_moments(img, layout)
        conf, v = elongation(C)
        return self._result(v, conf, "pca", {"angle": float(np.arctan2(v[0], -v[1]))})


class HoughEstimator(_LineEstimator):
    """Strongest line of the Hough transform (scikit-image, 1 deg bins) of the binary image of taxels
    above the noise threshold, as in the paper, with two measured improvements (both switchable):
    ``thin`` skeletonises the binary band first, and ``refine`` re-fits the line by least squares
    to the pixels within one taxel of it. On the 1,600 training samples they cut the mean error from
    0.124 to 0.035 rad (cylinder) and from 0.352 to 0.136 rad (cuboid). Confidence: elongation of
    the binary image; fewer than ``min_votes`` votes on the best line is low confidence."""

    name = "hough"

    def __init__(
        self, threshold: float = 0.02, min_elongation: float = 0.35, min_votes: int = 7,
        thin: bool = True, refine: bool = True, layout: PadLayout | None = None,
    ):
        super().__init__(threshold, min_elongation, layout=layout)
        self.min_votes, self.thin, self.refine = min_votes, thin, refine
        self._angles = np.linspace(-np.pi / 2, np.pi / 2, 180, endpoint=False)

    def _fit(self, img: np.ndarray, layout: PadLayout) -> Estimate:
        from skimage.morphology import skeletonize
        from skimage.transform import hough_line

        binary = img > 0
        _, C = weighted_moments(binary.astype(float), layout)
        conf, _ = elongation(C)
        votes = int(hough_line(binary, theta=self._angles)[0].max())  # the paper's vote count
        pts = binary
        if self.thin:
            skel = skeletonize(binary)
            if skel.sum() >= self.min_votes:  # a line too thin to thin stays as it is
                pts = skel
        acc, angles, dists = hough_line(pts, theta=self._angles)
        i_rho, i_th = np.unravel_index(int(np.argmax(acc)), acc.shape)
        psi, rho = float(angles[i_th]), float(dists[i_rho])
        if self.refine:
            r, c = np.nonzero(pts)
            for _ in range(2):
                near = np.abs(c * np.cos(psi) + r * np.sin(psi) - rho) <= 1.0
                if near.sum() < 3:
                    break
                X = np.stack([c[near], r[near]], 1).astype(float)
                m = X.mean(0)
                v = np.linalg.eigh(np.cov((X - m).T))[1][:, 1]
                psi = float(np.arctan2(v[0], -v[1]))
                rho = float(m[0] * np.cos(psi) + m[1] * np.sin(psi))
        # skimage: x = column, y = row, line normal (cos psi, sin psi); line direction (-sin, cos)
        # in (column, row); column -> +x_G, row -> -z_G
        direction = (-np.sin(psi), -np.cos(psi))
        if votes < self.min_votes:
            R = frame_from_normal(axis_to_normal(*direction))
            return Estimate(Status.LOW_CONFIDENCE, R, conf, f"hough: best line has {votes} < {self.min_votes} votes", self.name)
        return self._result(direction, conf, "hough", {"votes": votes, "psi": psi})
