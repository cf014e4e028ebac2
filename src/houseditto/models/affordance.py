"""Affordance network: xyz + rgb → per-point logit that pulling there moves a part.

Input layout: ``points`` (B, N, 6) — xyz in metres relative to the block centre in x, y (z is the
height above the floor), rgb in [0, 1]. The height is also fed as a feature, since set abstraction
only sees local coordinates. Loss: BCE + Dice over labelled points only (label −1 = never tried).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from houseditto.models.pointnet2 import PointNet2Seg, SharedMLP
from houseditto.sim.sensing import TRAINING_SCAN


@dataclass(frozen=True)
class AffordanceNetConfig:
    """Architecture; ``levels``: (centroids, radii m, neighbours, MLP widths) per set abstraction.

    The reference MSG uses 1024/256/64/16 centroids for 4096 points; for 2048-point blocks we keep its
    4× ratio (512/128/32/8): ~0.08 s per sample per training step on one core, 4× cheaper.
    """

    levels: tuple = (
        (512, (0.05, 0.1), (16, 32), ((16, 16, 32), (32, 32, 64))),
        (128, (0.1, 0.2), (16, 32), ((64, 64, 96), (64, 96, 128))),
        (32, (0.2, 0.4), (16, 32), ((128, 128, 192), (128, 128, 192))),
        (8, (0.4, 0.8), (8, 8), ((192, 192, 256), (192, 192, 256))),
    )
    """Set-abstraction levels, coarsest last: (centroids, ball radii in m of the block frame,
    neighbours per ball, MLP widths per ball)."""
    fp_widths: tuple = ((256, 256), (256, 128), (128, 128), (128, 128))
    """MLP widths of each feature-propagation (upsampling) stage, coarsest first."""
    head_width: int = 64
    """Width of the per-point head before the logit."""
    dropout: float = 0.3
    """Dropout probability in the head (training only)."""

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class AffordanceInputs:
    """What the network was trained to see; stored in its checkpoint's config and read back at run time
    (:meth:`AffordanceNet.from_checkpoint`), so the scene-wide map tiles the scan the same way."""

    n_points: int = 2048
    """Points drawn from each block (with repeats when a block has fewer)."""
    block_m: float = 1.5
    """Side of the square block columns in x, y (m, world frame)."""
    voxel_m: float = TRAINING_SCAN.voxel_m
    """Voxel size (m) the training scans were downsampled to; a scan is thinned to it first."""

    @classmethod
    def from_config(cls, config: dict) -> AffordanceInputs:
        """The inputs named in a stored training config (missing keys: the defaults above)."""
        from houseditto.weights import config_from_dict

        return config_from_dict(cls, config)


class AffordanceNet(nn.Module):
    """``inputs``: what the net was trained to see (defaults for a fresh, untrained net)."""

    def __init__(self, cfg: AffordanceNetConfig = AffordanceNetConfig(), inputs: AffordanceInputs | None = None):
        super().__init__()
        self.cfg = cfg
        self.inputs = inputs or AffordanceInputs()
        levels = [(m, list(r), list(k), [list(w) for w in ws]) for m, r, k, ws in cfg.levels]
        self.backbone = PointNet2Seg(4, levels, [list(w) for w in cfg.fp_widths])
        self.head = nn.Sequential(SharedMLP([self.backbone.out_ch, cfg.head_width]), nn.Dropout(cfg.dropout),
                                  nn.Linear(cfg.head_width, 1))

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """(B, N, 6) → (B, N) logits."""
        xyz = points[..., :3].contiguous()
        feats = torch.cat([points[..., 3:6], points[..., 2:3]], -1)
        h = self.backbone(xyz, feats)
        return self.head(h).squeeze(-1)

    @classmethod
    def from_checkpoint(cls, path) -> AffordanceNet:
        """The net in eval mode from an ``"affordance"`` checkpoint (checksummed when a
        ``SHA256SUMS`` sits beside it), architecture and inputs from its stored config."""
        from houseditto.weights import build_model

        return build_model(path, "affordance", cls, AffordanceNetConfig, AffordanceInputs)


INFERRED_NEGATIVE = 2
"""Label of a point never tried whose outcome is known to be 'does not move' (static geometry)."""


def bce_dice_loss(logits: torch.Tensor, labels: torch.Tensor, dice_weight: float = 1.0,
                  inferred_weight: float = 0.3) -> torch.Tensor:
    """BCE + soft Dice over tried points (labels 0 / 1), as in 3D AffordanceNet; labels −1 are ignored.

    Points labelled :data:`INFERRED_NEGATIVE` add a separate BCE towards 0 weighted by
    ``inferred_weight``: they outnumber the tried points ~100 to 1, and in the tried terms they would
    drown the positives.
    """
    tried = (labels == 0) | (labels == 1)
    loss = logits.sum() * 0.0
    if tried.any():
        z, y = logits[tried], labels[tried].float()
        p = torch.sigmoid(z)
        dice = 1.0 - (2.0 * (p * y).sum() + 1.0) / (p.sum() + y.sum() + 1.0)
        loss = loss + nn.functional.binary_cross_entropy_with_logits(z, y) + dice_weight * dice
    inferred = labels == INFERRED_NEGATIVE
    if inferred.any():
        z = logits[inferred]
        loss = loss + inferred_weight * nn.functional.binary_cross_entropy_with_logits(z, torch.zeros_like(z))
    return loss
