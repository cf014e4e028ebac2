"""Our PointNet++ layers against a straightforward pure-torch implementation of the same network.

    python benchmarks/pointnet_speed.py --out results/speed/pointnet.json

The network: an SSG segmentation net (4 set abstractions of 1024/256/64/16 centroids per 4096 points,
radii 0.1/0.2/0.4/0.8 m, 32 neighbours, the reference widths; 4 feature propagations), built once with
:class:`houseditto.models.pointnet2.PointNet2Seg` and once as *straightforward* code written here the
way PointNet++ is usually written without CUDA kernels: channels-first tensors and 1×1 ``Conv2d`` /
``Conv1d`` with ``BatchNorm2d`` / ``BatchNorm1d``, ball query by sorting every centre's distances to
all points, gathers by advanced indexing, interpolation from ``cdist``, farthest point sampling by
the distance to each new centroid. Same weights (copied), same inputs, same centroids (the same
sampling rule), outputs checked equal (max abs difference printed). Timings interleaved in one
process, the median of ``--repeats`` each: inference (``inference_mode``) and a training step
(forward, a loss, backward) at 2048, 4096 and 8192 points, batch 2, one torch thread; the ratio is
straightforward ÷ ours.
"""

from __future__ import annotations

import argparse
import time
from itertools import pairwise

import numpy as np
import torch
from torch import nn

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_json
from houseditto.models.pointnet2 import PointNet2Seg

RATIOS = (0.25, 0.0625, 0.015625, 0.00390625)
"""Centroids per input point at each level (1024/256/64/16 of 4096)."""
RADII, K = (0.1, 0.2, 0.4, 0.8), 32
WIDTHS = ((32, 32, 64), (64, 64, 128), (128, 128, 256), (256, 256, 512))
FP_WIDTHS = ((256, 256), (256, 256), (256, 128), (128, 128, 128))


def _levels(n: int) -> list[tuple]:
    return [(max(int(n * r), 1), [rad], [K], [list(w)]) for r, rad, w in zip(RATIOS, RADII, WIDTHS)]


def _fps(xyz: torch.Tensor, m: int) -> torch.Tensor:
    b, n, _ = xyz.shape
    idx = torch.zeros(b, m, dtype=torch.long)
    dist = torch.full((b, n), float("inf"))
    far = torch.zeros(b, dtype=torch.long)
    for i in range(m):
        idx[:, i] = far
        c = xyz[torch.arange(b), far]
        d = ((xyz - c[:, None, :]) ** 2).sum(-1)
        dist = torch.minimum(dist, d)
        far = dist.argmax(-1)
    return idx


def _index(points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """(B, N, C) by (B, ...) → (B, ..., C), by advanced indexing."""
    batch = torch.arange(points.shape[0]).view(-1, *([1] * (idx.dim() - 1)))
    return points[batch, idx]


class _ConvStack(nn.Module):
    def __init__(self, channels, dims: int):
        super().__init__()
        conv, norm = (nn.Conv2d, nn.BatchNorm2d) if dims == 2 else (nn.Conv1d, nn.BatchNorm1d)
        self.convs = nn.ModuleList(conv(a, b, 1, bias=False) for a, b in pairwise(channels))
        self.norms = nn.ModuleList(norm(b) for b in channels[1:])

    def forward(self, x):
        for c, n in zip(self.convs, self.norms):
            x = torch.relu(n(c(x)))
        return x


class Straightforward(nn.Module):
    """The same SSG net, written the usual way (module docstring)."""

    def __init__(self, in_ch: int, levels, fp_widths):
        super().__init__()
        self.levels = levels
        self.sa, ch, skips = nn.ModuleList(), in_ch, [in_ch]
        for _, _, _, (w,) in levels:
            self.sa.append(_ConvStack([ch + 3, *w], 2))
            ch = w[-1]
            skips.append(ch)
        self.fp = nn.ModuleList()
        for i, w in enumerate(fp_widths):
            self.fp.append(_ConvStack([ch + skips[len(levels) - 1 - i], *w], 1))
            ch = w[-1]

    def forward(self, xyz, feats):
        xyzs, featss = [xyz], [feats]
        for (m, (radius,), (k,), _), net in zip(self.levels, self.sa):
            x, f = xyzs[-1], featss[-1]
            centres = _index(x, _fps(x, m))
            d2 = ((centres[:, :, None, :] - x[:, None, :, :]) ** 2).sum(-1)
            d2, order = torch.sort(d2, dim=-1)
            d2, order = d2[..., :k], order[..., :k]
            idx = torch.where(d2 > radius * radius, order[..., :1].expand_as(order), order)
            local = (_index(x, idx) - centres[:, :, None, :]) / radius
            local = torch.cat([local, _index(f, idx)], -1)
            h = net(local.permute(0, 3, 1, 2)).max(-1).values  # (B, C, M)
            xyzs.append(centres)
            featss.append(h.transpose(1, 2))
        h = featss[-1]
        for i, net in enumerate(self.fp):
            fine = len(self.levels) - 1 - i
            d = torch.cdist(xyzs[fine], xyzs[fine + 1]) ** 2
            dist, idx = torch.sort(d, dim=-1)
            w = 1.0 / (dist[..., :3] + 1e-8)
            w = w / w.sum(-1, keepdim=True)
            up = (_index(h, idx[..., :3]) * w[..., None]).sum(-2)
            h = net(torch.cat([up, featss[fine]], -1).transpose(1, 2)).transpose(1, 2)
        return h


def copy_weights(ours: PointNet2Seg, plain: Straightforward) -> None:
    stacks = [layer.mlps[0] for layer in ours.sa] + [layer.net for layer in ours.fp]
    for src, dst in zip(stacks, list(plain.sa) + list(plain.fp)):
        for lin, bn, conv, bn2 in zip(src.linears, src.norms, dst.convs, dst.norms):
            conv.weight.data.copy_(lin.weight.data.view(*conv.weight.shape))
            bn2.load_state_dict(bn.state_dict())


def _seconds(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def compare(n: int, repeats: int, batch: int = 2) -> dict:
    torch.manual_seed(0)
    levels = _levels(n)
    ours = PointNet2Seg(3, levels, [list(w) for w in FP_WIDTHS])
    plain = Straightforward(3, levels, FP_WIDTHS)
    copy_weights(ours, plain)
    xyz, feats = torch.rand(batch, n, 3) * 1.5, torch.rand(batch, n, 3)
    ours.eval(), plain.eval()
    with torch.inference_mode():
        diff = float((ours(xyz, feats) - plain(xyz, feats)).abs().max())
    row = {"points": n, "batch": batch, "max_abs_difference": diff}
    for mode in ("inference", "training step"):
        def step(net, mode=mode):
            if mode == "inference":
                with torch.inference_mode():
                    net(xyz, feats)
            else:
                net.zero_grad()
                net(xyz, feats).square().mean().backward()
        ours.train(mode != "inference"), plain.train(mode != "inference")
        t_ours, t_plain = [], []
        for _ in range(repeats):  # interleaved
            t_ours.append(_seconds(lambda: step(ours)))
            t_plain.append(_seconds(lambda: step(plain)))
        row[mode] = {"ours_s": float(np.median(t_ours)), "straightforward_s": float(np.median(t_plain)),
                     "ratio": float(np.median(t_plain) / np.median(t_ours))}
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed/pointnet.json")
    ap.add_argument("--points", default="2048,4096,8192")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    rows = [compare(int(n), args.repeats) for n in args.points.split(",")]
    print("| points | max abs diff | inference ours / straightforward (s) | ratio | training step ours / "
          "straightforward (s) | ratio |\n|---|---|---|---|---|---|")
    for r in rows:
        i, t = r["inference"], r["training step"]
        print(f"| {r['points']} | {r['max_abs_difference']:.1e} | {i['ours_s']:.3f} / {i['straightforward_s']:.3f} | "
              f"{i['ratio']:.2f}× | {t['ours_s']:.3f} / {t['straightforward_s']:.3f} | {t['ratio']:.2f}× |")
    atomic_write_json(args.out, {"rows": rows, "threads": 1, "commit": git_commit()})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
