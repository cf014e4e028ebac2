"""Hotspot verifier: the scan window around one hotspot → one logit that pulling there moves a part.

Input: ``crops`` (B, P, 7) in the hotspot frame of :mod:`houseditto.pipeline.verifier` (xyz m, rgb,
height m) and ``normal_z`` (B,), the hotspot normal's vertical component. A PointNet++ MSG encoder
(two set abstractions, then one global) pooled to a vector, joined with ``normal_z`` and the
centre's own features (the points within ``centre_m`` of the hotspot: what the gripper touches),
then an MLP head. Loss: plain BCE (every crop is labelled).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from houseditto.models.pointnet2 import SetAbstractionMSG, SharedMLP
from houseditto.sim.sensing import TRAINING_SCAN


@dataclass(frozen=True)
class VerifierNetConfig:
    """``levels``: (centroids, radii m, neighbours, MLP widths) per set abstraction, as in the
    affordance net; the first is fine (5–10 cm balls of the full-density window) to see handles,
    seams and 2.5 cm steps. 1024-point crops: ~0.05 s per sample per training step on one core."""

    levels: tuple = (
        (128, (0.05, 0.1), (16, 32), ((16, 16, 32), (32, 32, 64))),
        (64, (0.15, 0.3), (16, 32), ((64, 64, 128), (64, 96, 128))),
    )
    """Set-abstraction levels: (centroids, ball radii in m of the hotspot frame, neighbours per
    ball, MLP widths per ball)."""
    global_widths: tuple = (256, 512)
    """MLP widths of the global set abstraction (max-pooled into one vector)."""
    centre_m: float = 0.1
    """First-level centroids within this distance of the hotspot (m) form the centre feature."""
    head_widths: tuple = (256, 64)
    """Hidden widths of the classification head."""
    dropout: float = 0.3
    """Dropout probability after each hidden layer of the head (training only)."""

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class VerifierInputs:
    """What the verifier was trained to see; stored in its checkpoint's config and read back at run
    time (:meth:`HotspotVerifier.from_checkpoint`)."""

    n_points: int = 1024
    """Points drawn from each hotspot window (with repeats when the window has fewer)."""
    voxel_m: float = TRAINING_SCAN.voxel_m
    """Voxel size (m) the scan is thinned to before cropping (the training scans' voxel)."""

    @classmethod
    def from_config(cls, config: dict) -> VerifierInputs:
        """The inputs named in a stored training config (missing keys: the defaults above)."""
        from houseditto.weights import config_from_dict

        return config_from_dict(cls, config)


class HotspotVerifier(nn.Module):
    """``inputs``: what the verifier was trained to see (defaults for a fresh, untrained net)."""

    def __init__(self, cfg: VerifierNetConfig = VerifierNetConfig(), inputs: VerifierInputs | None = None):
        super().__init__()
        self.cfg = cfg
        self.inputs = inputs or VerifierInputs()
        self.sa = nn.ModuleList()
        ch = 4
        for m, radii, ks, widths in cfg.levels:
            layer = SetAbstractionMSG(m, list(radii), list(ks), ch, [list(w) for w in widths])
            self.sa.append(layer)
            ch = layer.out_ch
        self.glob = SharedMLP([ch + 3, *cfg.global_widths])
        first = self.sa[0].out_ch
        layers, width = [], cfg.global_widths[-1] + first + 1
        for w in cfg.head_widths:
            layers += [nn.Linear(width, w), nn.ReLU(), nn.Dropout(cfg.dropout)]
            width = w
        self.head = nn.Sequential(*layers, nn.Linear(width, 1))

    def forward(self, crops: torch.Tensor, normal_z: torch.Tensor) -> torch.Tensor:
        """(B, P, 7), (B,) → (B,) logits."""
        return self.classify(self.embed(crops, normal_z))

    def classify(self, features: torch.Tensor) -> torch.Tensor:
        """(B, D) features (:meth:`embed`) → (B,) logits."""
        return self.head(features).squeeze(-1)

    def embed(self, crops: torch.Tensor, normal_z: torch.Tensor) -> torch.Tensor:
        """(B, P, 7), (B,) → (B, D) the head's input: the window's global feature, the hotspot's own
        feature and ``normal_z`` (what the test-time adaptation compares hotspots by)."""
        xyz = crops[..., :3].contiguous()
        feats = crops[..., 3:7]
        levels = []
        for layer in self.sa:
            xyz, feats = layer(xyz, feats)
            levels.append((xyz, feats))
        g = self.glob(torch.cat([xyz, feats], -1)).max(1).values
        xyz1, f1 = levels[0]
        near = (xyz1.norm(dim=-1) <= self.cfg.centre_m)[..., None]  # first-level centroids at the hotspot
        centre = torch.where(near, f1, torch.zeros_like(f1)).max(1).values
        return torch.cat([g, centre, normal_z[:, None]], -1)

    @classmethod
    def from_checkpoint(cls, path) -> HotspotVerifier:
        """The verifier in eval mode from a ``"verifier"`` checkpoint (checksummed when a
        ``SHA256SUMS`` sits beside it), architecture and inputs from its stored config."""
        from houseditto.weights import build_model

        return build_model(path, "verifier", cls, VerifierNetConfig, VerifierInputs)
