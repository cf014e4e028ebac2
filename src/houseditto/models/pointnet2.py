"""PointNet++ in pure PyTorch, vectorised over points (no CUDA extension, no torch-scatter).

Shapes: ``xyz`` (B, N, 3) float32 metres; features (B, N, C). The only Python loop is over the
``m`` iterations of farthest point sampling (each iteration is vectorised over B and N).
"""

from __future__ import annotations

from itertools import pairwise

import torch
from torch import nn


def farthest_point_sample(xyz: torch.Tensor, m: int, start: torch.Tensor | None = None) -> torch.Tensor:
    """(B, m) int64 indices of ``m`` farthest-point samples of ``xyz`` (B, N, 3).

    ``start`` (B,) picks the first point (default index 0, deterministic). Each iteration updates the
    squared distance to the newest centroid coordinate by coordinate, (x − cx)² + (y − cy)² + (z − cz)²,
    on contiguous (B, N) planes in preallocated buffers: exact differences (no |x|² − 2x·c + |c|²
    cancellation), ~3× faster on one thread than a batched matrix product of shape (N, 3) × (3, 1),
    and no thread hand-off per iteration — with two threads on a busy CPU that product ran 20–80× slower.
    """
    b, n, _ = xyz.shape
    m = min(m, n)
    planes = xyz.permute(2, 0, 1).contiguous()  # (3, B, N)
    idx = torch.zeros(b, m, dtype=torch.long, device=xyz.device)
    dist = torch.full((b, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    d, term = torch.empty_like(dist), torch.empty_like(dist)
    far = torch.zeros(b, dtype=torch.long, device=xyz.device) if start is None else start
    rows = torch.arange(b, device=xyz.device)
    for i in range(m):
        idx[:, i] = far
        c = xyz[rows, far]  # (B, 3)
        torch.sub(planes[0], c[:, 0:1], out=d).mul_(d)
        for axis in (1, 2):
            torch.sub(planes[axis], c[:, axis:axis + 1], out=term).mul_(term)
            d.add_(term)
        torch.minimum(dist, d, out=dist)
        far = dist.argmax(-1)
    return idx


def gather(points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Index the point axis: ``points`` (B, N, C), ``idx`` (B, ...) → (B, ..., C)."""
    b = points.shape[0]
    flat = idx.reshape(b, -1)
    out = torch.gather(points, 1, flat[..., None].expand(-1, -1, points.shape[-1]))
    return out.reshape(*idx.shape, points.shape[-1])


def square_distances(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """(B, M, N) squared distances between ``a`` (B, M, 3) and ``b`` (B, N, 3): |a|² − 2 a·b + |b|² in
    one batched matrix product (no square root, as ``cdist`` would take and ``pow`` undo)."""
    d = torch.baddbmm((a * a).sum(-1, keepdim=True), a, b.transpose(1, 2), alpha=-2.0)
    return d.add_((b * b).sum(-1)[:, None, :]).clamp_min_(0.0)


def nearest(k: int, xyz: torch.Tensor, centres: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``k`` nearest points of ``xyz`` (B, N, 3) to each centre (B, M, 3), nearest first: squared
    distances and indices, each (B, M, k)."""
    return torch.topk(square_distances(centres, xyz), min(k, xyz.shape[1]), dim=-1, largest=False)


def ball_from_nearest(radius: float, k: int, d2: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """(B, M, k) ball-query indices from the nearest neighbours (:func:`nearest`, at least ``k``): the
    first ``k``, those outside ``radius`` replaced by the nearest one."""
    d2, idx = d2[..., :k], idx[..., :k]
    return torch.where(d2 > radius * radius, idx[..., :1].expand_as(idx), idx)


def ball_query(radius: float, k: int, xyz: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """(B, M, k) indices of the ``k`` nearest points of ``xyz`` (B, N, 3) within ``radius`` of each
    centre (B, M, 3); slots with no further neighbour repeat the nearest one (always in the ball when
    the centre is one of the points)."""
    return ball_from_nearest(radius, k, *nearest(k, xyz, centres))


def three_nn_interpolate(xyz_dst: torch.Tensor, xyz_src: torch.Tensor, feats_src: torch.Tensor) -> torch.Tensor:
    """Features at ``xyz_dst`` (B, N, 3) by inverse-distance weighting of the 3 nearest of
    ``xyz_src`` (B, M, 3) carrying ``feats_src`` (B, M, C) → (B, N, C)."""
    dist, idx = nearest(3, xyz_src, xyz_dst)
    w = 1.0 / (dist + 1e-8)
    w = w / w.sum(-1, keepdim=True)
    return (gather(feats_src, idx) * w[..., None]).sum(-2)


class SharedMLP(nn.Module):
    """Linear + BatchNorm + ReLU layers over the last (channel) axis of a (..., C) tensor.

    Channel-last linear layers run ~1.7× faster on a CPU than the usual 1×1 convolutions. In eval mode
    each BatchNorm, an affine map of its running statistics, is folded into its linear layer's weight
    and bias (one matrix product with bias, the ReLU in place: no normalisation pass, no extra tensors).
    """

    def __init__(self, channels: list[int]):
        super().__init__()
        self.linears = nn.ModuleList(nn.Linear(a, b, bias=False) for a, b in pairwise(channels))
        self.norms = nn.ModuleList(nn.BatchNorm1d(b) for b in channels[1:])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = x.shape[:-1]
        for lin, bn in zip(self.linears, self.norms):
            if self.training:
                x = torch.relu(bn(lin(x).reshape(-1, lin.out_features))).reshape(*shape, lin.out_features)
            else:
                x = nn.functional.linear(x, *_fold_batch_norm(lin, bn)).relu_()
        return x


def _fold_batch_norm(lin: nn.Linear, bn: nn.BatchNorm1d) -> tuple[torch.Tensor, torch.Tensor]:
    """Weight and bias of ``bn(lin(x))`` in eval mode as one affine map (``lin`` has no bias)."""
    scale = bn.weight * torch.rsqrt(bn.running_var + bn.eps)
    return lin.weight * scale[:, None], bn.bias - bn.running_mean * scale


class SetAbstractionMSG(nn.Module):
    """Multi-scale set abstraction: ``m`` FPS centroids, a ball of (radius, k) per scale, a shared MLP
    on [xyz − centre (in units of the radius), features], max-pooled; scales concatenated."""

    def __init__(self, m: int, radii: list[float], ks: list[int], in_ch: int, widths: list[list[int]]):
        super().__init__()
        self.m, self.radii, self.ks = m, radii, ks
        self.mlps = nn.ModuleList(SharedMLP([in_ch + 3, *w]) for w in widths)
        self.out_ch = sum(w[-1] for w in widths)

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        centres = gather(xyz, farthest_point_sample(xyz, self.m))
        d2, near = nearest(max(self.ks), xyz, centres)  # one search serves every scale
        outs = []
        for radius, k, net in zip(self.radii, self.ks, self.mlps):
            idx = ball_from_nearest(radius, k, d2, near)
            local = (gather(xyz, idx) - centres[:, :, None, :]) / radius  # (B, M, k, 3)
            if feats is not None:
                local = torch.cat([local, gather(feats, idx)], -1)
            outs.append(net(local).max(-2).values)  # (B, M, C)
        return centres, torch.cat(outs, -1)


class FeaturePropagation(nn.Module):
    """Interpolate coarse features onto finer points, concatenate the skip features, shared MLP."""

    def __init__(self, in_ch: int, widths: list[int]):
        super().__init__()
        self.net = SharedMLP([in_ch, *widths])
        self.out_ch = widths[-1]

    def forward(self, xyz_fine, xyz_coarse, feats_fine, feats_coarse) -> torch.Tensor:
        h = three_nn_interpolate(xyz_fine, xyz_coarse, feats_coarse)
        if feats_fine is not None:
            h = torch.cat([h, feats_fine], -1)
        return self.net(h)


class PointNet2Seg(nn.Module):
    """PointNet++ MSG encoder–decoder giving per-point features.

    ``levels``: per set-abstraction level (centroids, radii (m), neighbours per radius, MLP widths per
    radius). Input: ``xyz`` (B, N, 3) and ``feats`` (B, N, C_in) (e.g. rgb); output (B, N, out_ch).
    """

    def __init__(self, in_ch: int, levels: list[tuple], fp_widths: list[list[int]]):
        super().__init__()
        self.sa = nn.ModuleList()
        ch, skips = in_ch, [in_ch]
        for m, radii, ks, widths in levels:
            layer = SetAbstractionMSG(m, radii, ks, ch, widths)
            self.sa.append(layer)
            ch = layer.out_ch
            skips.append(ch)
        self.fp = nn.ModuleList()
        for i, widths in enumerate(fp_widths):
            skip = skips[len(levels) - 1 - i]
            layer = FeaturePropagation(ch + skip, widths)
            self.fp.append(layer)
            ch = layer.out_ch
        self.out_ch = ch

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None) -> torch.Tensor:
        xyzs, featss = [xyz], [feats]
        for layer in self.sa:
            x, f = layer(xyzs[-1], featss[-1])
            xyzs.append(x)
            featss.append(f)
        h = featss[-1]
        for i, layer in enumerate(self.fp):
            fine = len(self.sa) - 1 - i
            h = layer(xyzs[fine], xyzs[fine + 1], featss[fine], h)
        return h
