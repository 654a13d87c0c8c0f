"""Does the network know when it is wrong? A logistic head on its last hidden layer.

The out-of-distribution check (Mahalanobis distance of the features) refuses inputs unlike the
training data. It does not refuse an *ambiguous* input that the training data contains: a face
larger than the pads, or a pattern that the pads' misalignment shapes more than the object, gets a
confident average answer that can be 1 rad off. This head is fitted after training, on the
held-out split the network did not learn from: logistic regression of "the angle between the
estimated and the true placing normal exceeds ``bound`` rad" on the standardised features. At run
time ``estimators.learned`` refuses an estimate whose probability of such an error is above its
``max_error_probability``. Pure numpy; stored in the model file's metadata (a model without it is
not checked).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

MAX_ERROR_PROBABILITY = 0.5  # the estimator's default refusal level (estimators.learned)
ERROR_BOUND = 0.2  # rad: an estimate this far off tips a 5 x 5 x 19 cm box (tips beyond ~0.26 rad)
L2 = 1e-2  # ridge penalty of the logistic fit (on standardised features)
ITERATIONS = 50  # Newton steps (converges in < 20 on 2,880 x 128)


@dataclass(frozen=True)
class ErrorHead:
    """p(error > bound | features) = sigmoid(((f - mean) / scale) . weights + bias)."""

    bound: float
    mean: np.ndarray
    scale: np.ndarray
    weights: np.ndarray
    bias: float

    def probability(self, feats: np.ndarray) -> np.ndarray:
        """(B, hidden) features -> (B,) probability that the estimate is off by more than ``bound``."""
        z = ((np.asarray(feats, dtype=float) - self.mean) / self.scale) @ self.weights + self.bias
        return 1.0 / (1.0 + np.exp(-np.clip(z, -50.0, 50.0)))

    def as_dict(self) -> dict:
        return {"bound": self.bound, "mean": self.mean.tolist(), "scale": self.scale.tolist(),
                "weights": self.weights.tolist(), "bias": self.bias}

    @classmethod
    def from_dict(cls, d: Mapping) -> ErrorHead:
        """Raises ValueError (KeyError, TypeError) unless mean, scale and weights are finite vectors of
        one length, the scales positive and bound and bias finite."""
        arrays = [np.asarray(d[k], dtype=float) for k in ("mean", "scale", "weights")]
        if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 1:
            raise ValueError("error head: mean, scale and weights must be vectors of one length")
        bound, bias = float(d["bound"]), float(d["bias"])
        if not all(np.all(np.isfinite(a)) for a in arrays) or not np.all(arrays[1] > 0) or not np.isfinite([bound, bias]).all():
            raise ValueError("error head: values must be finite and scales positive")
        return cls(bound, *arrays, bias)


def fit_error_head(feats: np.ndarray, errors: np.ndarray, bound: float = ERROR_BOUND) -> ErrorHead:
    """Fit on features (N, hidden) and angular errors (N,) rad of held-out samples (Newton's
    method on the L2-penalised log-likelihood)."""
    f = np.asarray(feats, dtype=float)
    y = (np.asarray(errors, dtype=float) > bound).astype(float)
    mean, scale = f.mean(0), np.maximum(f.std(0), 1e-6)
    X = np.hstack([(f - mean) / scale, np.ones((len(f), 1))])
    w = np.zeros(X.shape[1])
    w[-1] = np.log((y.mean() + 1e-3) / (1 - y.mean() + 1e-3))
    penalty = np.full(X.shape[1], L2 * len(f))
    penalty[-1] = 0.0
    for _ in range(ITERATIONS):
        p = 1.0 / (1.0 + np.exp(-np.clip(X @ w, -50.0, 50.0)))
        grad = X.T @ (p - y) + penalty * w
        H = (X * (p * (1 - p))[:, None]).T @ X + np.diag(penalty + 1e-9)
        step = np.linalg.solve(H, grad)
        w -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return ErrorHead(bound, mean, scale, w[:-1], float(w[-1]))


def held_out_errors(net, tactile: np.ndarray | None, wrench: np.ndarray | None, R_WG: np.ndarray, z_gt_W: np.ndarray,
                    batch: int = 512) -> tuple[np.ndarray, np.ndarray]:
    """Features (N, hidden) and angular errors (N,) rad of ``net`` (an
    ``estimators.inference.NumpyPlacingNet``) on samples it was not trained on: tactile (N, 2, rows,
    columns) or None, wrench (N, 6) in G or None, R_WG (N, 3, 3), true placing normals z_gt_W (N, 3)
    in W. The error is the paper's metric, as in training."""
    n = len(R_WG)
    feats, errors = [], []
    for i in range(0, n, batch):
        t = None if tactile is None else np.asarray(tactile[i : i + batch], dtype=np.float32)
        w = None if wrench is None else np.asarray(wrench[i : i + batch], dtype=np.float32)
        f = net.features(t, w)
        z_est = np.einsum("bij,bj->bi", np.asarray(R_WG[i : i + batch], dtype=float), net.rotation(f)[:, :, 2].astype(float))
        z = np.asarray(z_gt_W[i : i + batch], dtype=float)
        z = z / np.linalg.norm(z, axis=1, keepdims=True)
        cross = np.linalg.norm(np.cross(z_est, z), axis=1)
        feats.append(f.astype(float))
        errors.append(np.arctan2(cross, np.einsum("bi,bi->b", z_est, z)))
    return np.concatenate(feats), np.concatenate(errors)
