"""Ditto-style articulation network: before/after clouds + contact heatmaps → dense joint predictions.

Inputs (object frame of the sample: metres, relative to the hotspot, z up): ``before`` / ``after``
(B, N, 6) xyz + rgb, ``contact_before`` / ``contact_after`` (B, 3). Each point carries a Gaussian
heatmap of its distance to its cloud's contact point (σ 5 cm before, 10 cm after, as in the paper).

A shared (siamese) PointNet++ set-abstraction encoder embeds both clouds; cross-attention between the
two coarsest point sets fuses them; feature propagation decodes per-point features for each cloud.
Dense heads on the *before* cloud predict joint type (revolute / prismatic), axis direction, the
offset from the point to its projection on the axis (revolute pivot) and the state change; a
segmentation head on both clouds predicts mobile vs static. Labels use the canonical sign: the axis
points so that the observed state change is positive.

Variants (:data:`VARIANTS`): ``full``; ``no-heatmap`` (the heat channel is zero: "w/o regularity");
``screwnet`` (one global screw — axis, moment, rotation, translation — from pooled features instead of
dense joint outputs; the segmentation head stays).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from houseditto.models.pointnet2 import FeaturePropagation, SetAbstractionMSG, SharedMLP

VARIANTS = ("full", "no-heatmap", "screwnet")
SIGMA_BEFORE_M, SIGMA_AFTER_M = 0.05, 0.10


@dataclass(frozen=True)
class ArticulationNetConfig:
    """Architecture of the articulation net (see the module docstring)."""

    variant: str = "full"
    """One of :data:`VARIANTS`: ``full``, ``no-heatmap`` (heat channel zeroed) or ``screwnet`` (one global screw)."""
    levels: tuple = (
        (256, (0.05, 0.1), (16, 32), ((32, 32, 64), (32, 48, 64))),
        (64, (0.15, 0.3), (16, 32), ((64, 96, 128), (64, 96, 128))),
        (16, (0.4, 0.8), (16, 16), ((128, 192, 256), (128, 192, 256))),
    )
    """Set-abstraction levels of the siamese encoder: (centroids, ball radii in m of the sample's
    object frame, neighbours per ball, MLP widths per ball)."""
    fp_widths: tuple = ((256, 256), (256, 128), (128, 128))
    """MLP widths of each feature-propagation stage, coarsest first."""
    attention_heads: int = 4
    """Heads of the cross-attention that fuses the before and after coarsest point sets."""
    head_width: int = 64
    """Width of the dense prediction heads."""

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ArticulationInputs:
    """What the net was trained to see; stored in its checkpoint's config and read back at run time."""

    n_points: int = 1024
    """Points drawn from each observation cloud (before and after alike)."""

    @classmethod
    def from_config(cls, config: dict) -> ArticulationInputs:
        """The inputs named in a stored training config (missing keys: the defaults above)."""
        from houseditto.weights import config_from_dict

        return config_from_dict(cls, config)


def contact_heatmap(xyz: torch.Tensor, contact: torch.Tensor, sigma: float) -> torch.Tensor:
    """(B, N) exp(−d² / 2σ²) of each point's distance to the contact (B, 3)."""
    d2 = ((xyz - contact[:, None, :]) ** 2).sum(-1)
    return torch.exp(-d2 / (2.0 * sigma * sigma))


class ArticulationNet(nn.Module):
    """``inputs``: what the net was trained to see (defaults for a fresh, untrained net)."""

    def __init__(self, cfg: ArticulationNetConfig = ArticulationNetConfig(), inputs: ArticulationInputs | None = None):
        super().__init__()
        if cfg.variant not in VARIANTS:
            raise ValueError(f"unknown variant {cfg.variant!r}; choose from {', '.join(VARIANTS)}")
        self.cfg = cfg
        self.inputs = inputs or ArticulationInputs()
        in_ch = 4  # rgb + contact heatmap
        self.sa = nn.ModuleList()
        ch, skips = in_ch, [in_ch]
        for m, radii, ks, widths in cfg.levels:
            layer = SetAbstractionMSG(m, list(radii), list(ks), ch, [list(w) for w in widths])
            self.sa.append(layer)
            ch = layer.out_ch
            skips.append(ch)
        self.attn = nn.MultiheadAttention(ch, cfg.attention_heads, batch_first=True)
        self.fuse = SharedMLP([2 * ch, ch])
        self.fp = nn.ModuleList()
        for i, widths in enumerate(cfg.fp_widths):
            layer = FeaturePropagation(ch + skips[len(cfg.levels) - 1 - i], list(widths))
            self.fp.append(layer)
            ch = layer.out_ch
        w = cfg.head_width
        self.seg_head = nn.Sequential(SharedMLP([ch, w]), nn.Linear(w, 1))
        if cfg.variant == "screwnet":
            coarse = self.sa[-1].out_ch
            self.screw_head = nn.Sequential(SharedMLP([2 * coarse, 256, 128]), nn.Linear(128, 2 + 3 + 3 + 2))
        else:
            self.joint_head = nn.Sequential(SharedMLP([ch, w]), nn.Linear(w, 2 + 3 + 3 + 1))

    def _encode(self, pts: torch.Tensor, contact: torch.Tensor, sigma: float):
        xyz = pts[..., :3].contiguous()
        heat = contact_heatmap(xyz, contact, sigma)
        if self.cfg.variant == "no-heatmap":
            heat = torch.zeros_like(heat)
        feats = torch.cat([pts[..., 3:6], heat[..., None]], -1)
        xyzs, featss = [xyz], [feats]
        for layer in self.sa:
            x, f = layer(xyzs[-1], featss[-1])
            xyzs.append(x)
            featss.append(f)
        return xyzs, featss

    def _decode(self, xyzs, featss, coarse: torch.Tensor) -> torch.Tensor:
        h = coarse
        for i, layer in enumerate(self.fp):
            fine = len(self.sa) - 1 - i
            h = layer(xyzs[fine], xyzs[fine + 1], featss[fine], h)
        return h

    def forward(self, before, after, contact_before, contact_after) -> dict:
        """Returns logits / raw outputs; see :func:`articulation_loss` for their meaning."""
        xb, fb = self._encode(before, contact_before, SIGMA_BEFORE_M)
        xa, fa = self._encode(after, contact_after, SIGMA_AFTER_M)
        cb, ca = fb[-1], fa[-1]
        ab, _ = self.attn(cb, ca, ca)  # before attends to after
        aa, _ = self.attn(ca, cb, cb)
        fused_b = self.fuse(torch.cat([cb, ab], -1))
        fused_a = self.fuse(torch.cat([ca, aa], -1))
        hb = self._decode(xb, fb, fused_b)
        ha = self._decode(xa, fa, fused_a)
        out = {"seg_before": self.seg_head(hb).squeeze(-1), "seg_after": self.seg_head(ha).squeeze(-1)}
        if self.cfg.variant == "screwnet":
            g = torch.cat([fused_b.max(1).values, fused_a.max(1).values], -1)
            s = self.screw_head(g)
            out.update(type_logits=s[:, :2], axis=s[:, 2:5], moment=s[:, 5:8], rotation=s[:, 8], translation=s[:, 9])
        else:
            j = self.joint_head(hb)
            out.update(type_logits=j[..., :2], axis=j[..., 2:5], offset=j[..., 5:8], state=j[..., 8])
        return out

    @classmethod
    def from_checkpoint(cls, path) -> ArticulationNet:
        """The net in eval mode from an ``"articulation"`` checkpoint (checksummed when a
        ``SHA256SUMS`` sits beside it), architecture and inputs from its stored config."""
        from houseditto.weights import build_model

        return build_model(path, "articulation", cls, ArticulationNetConfig, ArticulationInputs)


def canonical_labels(batch: dict) -> dict:
    """Flip axis (and state) so that the state change is ≥ 0; per-point pivot offsets of ``before``."""
    sign = torch.where(batch["state"] < 0, -1.0, 1.0)
    axis = batch["axis"] * sign[:, None]
    state = batch["state"].abs()
    xyz = batch["before"][..., :3]
    rel = xyz - batch["pivot"][:, None, :]
    along = (rel * axis[:, None, :]).sum(-1, keepdim=True)
    offset = (batch["pivot"][:, None, :] + along * axis[:, None, :]) - xyz  # point → its foot on the axis
    return {"axis": axis, "state": state, "offset": offset}


def articulation_loss(out: dict, batch: dict, variant: str) -> tuple[torch.Tensor, dict]:
    """BCE segmentation (both clouds) + CE joint type + cosine axis + L1 offset and state (Ditto)."""
    f = nn.functional
    lab = canonical_labels(batch)
    seg = f.binary_cross_entropy_with_logits(out["seg_before"], batch["before_mobile"]) + \
        f.binary_cross_entropy_with_logits(out["seg_after"], batch["after_mobile"])
    jt = batch["joint_type"]
    rev = jt == 1
    if variant == "screwnet":
        typ = f.cross_entropy(out["type_logits"], jt)
        axis = nn.functional.normalize(out["axis"], dim=-1)
        ax = (1.0 - (axis * lab["axis"]).sum(-1)).mean()
        moment_true = torch.cross(batch["pivot"], lab["axis"], dim=-1)  # Plücker moment q × u
        mom = (f.l1_loss(out["moment"][rev], moment_true[rev], reduction="sum") / rev.sum().clamp(min=1))
        rot = f.l1_loss(out["rotation"], torch.where(rev, lab["state"], 0.0))
        tra = f.l1_loss(out["translation"], torch.where(rev, 0.0, lab["state"]))
        total = seg + typ + ax + mom + rot + tra
        return total, {"seg": seg.item(), "type": typ.item(), "axis": ax.item(), "moment": mom.item(),
                       "state": (rot + tra).item()}
    w = batch["before_mobile"]  # joint losses over mobile points of the before cloud
    wsum = w.sum().clamp(min=1.0)
    n = out["type_logits"].shape[1]
    typ = (f.cross_entropy(out["type_logits"].reshape(-1, 2), jt[:, None].expand(-1, n).reshape(-1),
                           reduction="none").reshape(w.shape) * w).sum() / wsum
    axis = nn.functional.normalize(out["axis"], dim=-1)
    ax = ((1.0 - (axis * lab["axis"][:, None, :]).sum(-1)) * w).sum() / wsum
    wr = w * rev[:, None].float()
    off = ((out["offset"] - lab["offset"]).abs().sum(-1) * wr).sum() / wr.sum().clamp(min=1.0)
    st = ((out["state"] - lab["state"][:, None]).abs() * w).sum() / wsum
    total = seg + typ + ax + off + st
    return total, {"seg": seg.item(), "type": typ.item(), "axis": ax.item(), "offset": off.item(), "state": st.item()}
