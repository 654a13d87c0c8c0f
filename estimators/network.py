"""The paper's network (Sec. IV-A) and its loss.

Tactile branch: the two pads stacked as channels (2, rows, columns) -> Conv 3x3 (16) -> ReLU ->
Conv 3x3 (32) -> ReLU -> flatten. F/T branch (optional): the wrench standardised with the training
set's mean and std (unscaled N next to [0, 1] taxels is a known weakness of the authors' code). The
features (concatenated) feed an MLP with two hidden layers of 128 (ReLU, dropout 0.2) that outputs
the 6D rotation representation of Zhou et al. 2019, turned into R^G_O' by Gram-Schmidt.

Plausibility: the buffers ``feat_mean``/``feat_precision`` hold the training set's statistics of
the last hidden layer; :meth:`PlacingNet.mahalanobis` measures how far an input's features lie from
them (``estimators.learned`` refuses inputs beyond the training set's ``ood_quantile``).
"""

from __future__ import annotations

import torch
from torch import nn

from estimators.inference import VARIANTS  # the variants' one owner is torch-free


def gram_schmidt(x6: torch.Tensor) -> torch.Tensor:
    """(B, 6) -> (B, 3, 3) proper rotations: x = a1/|a1|, z = x cross a2 normalised, y = z cross x."""
    a1, a2 = x6[:, :3], x6[:, 3:]
    x = nn.functional.normalize(a1, dim=1, eps=1e-8)
    z = nn.functional.normalize(torch.cross(x, a2, dim=1), dim=1, eps=1e-8)
    y = torch.cross(z, x, dim=1)
    return torch.stack([x, y, z], dim=2)


def angular_loss(R_GO: torch.Tensor, R_WG: torch.Tensor, z_gt: torch.Tensor) -> torch.Tensor:
    """Per-sample arccos((R^W_G R z) . z_gt) in rad, computed as atan2(|a x b|, a . b), which equals
    it for unit vectors and has finite gradients at 0 and pi (arccos has none at +-1)."""
    z_pred = torch.bmm(R_WG, R_GO[:, :, 2:3]).squeeze(2)
    z_gt = nn.functional.normalize(z_gt, dim=1)
    cross = torch.linalg.cross(z_pred, z_gt, dim=1)
    sin = torch.sqrt((cross * cross).sum(1) + 1e-12)
    return torch.atan2(sin, (z_pred * z_gt).sum(1))


class PlacingNet(nn.Module):
    """variant: tactile | tactile_ft | ft; ``pads``: (rows, columns) of one pad (default: the
    default sensor profile's). stride: of both
    convolutions (the paper does not say; the authors' code uses 2). ``ft_mean``/``ft_std`` and the
    feature statistics are buffers saved with the weights."""

    def __init__(self, variant: str = "tactile", stride: int = 2, hidden: int = 128, dropout: float = 0.2,
                 pads: tuple[int, int] | None = None):
        super().__init__()
        if variant not in VARIANTS:
            raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
        if pads is None:
            from estimators.sensor_profile import default_layout

            pads = (default_layout().rows, default_layout().columns)
        self.variant, self.stride, self.hidden, self.pads = variant, stride, hidden, tuple(pads)
        n_feat = 0
        if variant != "ft":
            self.conv = nn.Sequential(
                nn.Conv2d(2, 16, 3, stride=stride), nn.ReLU(), nn.Conv2d(16, 32, 3, stride=stride), nn.ReLU(), nn.Flatten()
            )
            with torch.no_grad():
                n_feat += self.conv(torch.zeros(1, 2, *self.pads)).shape[1]
        if variant != "tactile":
            n_feat += 6
        self.register_buffer("ft_mean", torch.zeros(6))
        self.register_buffer("ft_std", torch.ones(6))
        self.register_buffer("feat_mean", torch.zeros(hidden))
        self.register_buffer("feat_precision", torch.eye(hidden))
        self.mlp = nn.Sequential(
            nn.Linear(n_feat, hidden), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(hidden, hidden), nn.ReLU(), nn.Dropout(dropout),
            nn.Linear(hidden, 6),
        )
        with torch.no_grad():  # start near the identity rotation
            self.mlp[-1].bias.copy_(torch.tensor([1.0, 0, 0, 0, 1.0, 0]))

    def features(self, tactile: torch.Tensor | None, wrench: torch.Tensor | None) -> torch.Tensor:
        """The last hidden layer's activations (B, hidden)."""
        feats = []
        if self.variant != "ft":
            feats.append(self.conv(tactile))
        if self.variant != "tactile":
            feats.append((wrench - self.ft_mean) / self.ft_std)
        return self.mlp[:-1](torch.cat(feats, dim=1))

    def forward(self, tactile: torch.Tensor | None, wrench: torch.Tensor | None) -> torch.Tensor:
        return gram_schmidt(self.mlp[-1](self.features(tactile, wrench)))

    def mahalanobis(self, feats: torch.Tensor) -> torch.Tensor:
        """(B,) distance of features from the training set's, in units of its spread."""
        d = feats - self.feat_mean
        return torch.sqrt(torch.clamp(torch.einsum("bi,ij,bj->b", d, self.feat_precision, d), min=0.0))

    @torch.no_grad()
    def fit_feature_statistics(self, tactile: torch.Tensor, wrench: torch.Tensor, shrinkage: float = 0.1) -> torch.Tensor:
        """Store the features' mean and (shrunk) precision of a data set; returns its distances."""
        self.eval()
        f = self.features(tactile, wrench).double()
        mean = f.mean(0)
        cov = torch.cov((f - mean).T)
        cov = cov + shrinkage * torch.diagonal(cov).mean().clamp_min(1e-8) * torch.eye(cov.shape[0], dtype=cov.dtype)
        self.feat_mean.copy_(mean.float())
        self.feat_precision.copy_(torch.linalg.inv(cov).float())
        return self.mahalanobis(f.float())
