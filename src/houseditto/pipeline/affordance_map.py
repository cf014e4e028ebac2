"""Scene-wide affordance by overlapping blocks.

The scan is voxel-downsampled to ``voxel_m`` (the training density), tiled by ``block_m`` square
columns every ``stride_m`` in x and y; each block is subsampled to ``n_points`` (as in training),
scored, and its logits spread to all the block's voxel points by 3-nearest-neighbour interpolation.
Overlapping blocks are averaged (in logit space, weighted towards block centres); the voxel scores
are finally copied to every original point by nearest neighbour. Output: (N,) probabilities.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.types import PointCloud


@dataclass(frozen=True)
class BlockConfig:
    voxel_m: float = 0.025
    block_m: float = 1.5
    stride_m: float = 1.0
    n_points: int = 2048
    batch_size: int = 8
    min_points: int = 64


def _axis_centres(lo: float, hi: float, cfg: BlockConfig) -> np.ndarray:
    if hi - lo <= cfg.block_m:
        return np.array([(lo + hi) / 2.0])
    n = int(np.ceil((hi - lo - cfg.block_m) / cfg.stride_m)) + 1
    return np.linspace(lo + cfg.block_m / 2, hi - cfg.block_m / 2, n)  # spacing ≤ stride, edges covered


def block_centres(xy: np.ndarray, cfg: BlockConfig) -> np.ndarray:
    """(K, 2) centres of the blocks tiling the bounding box of ``xy`` (M, 2)."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    gx, gy = _axis_centres(lo[0], hi[0], cfg), _axis_centres(lo[1], hi[1], cfg)
    return np.stack(np.meshgrid(gx, gy, indexing="ij"), -1).reshape(-1, 2)


def predict_affordance(model, cloud: PointCloud, cfg: BlockConfig = BlockConfig(),
                       progress: bool = False) -> np.ndarray:
    """(N,) float32 affordance probability of every point of ``cloud`` (world frame)."""
    import torch
    from scipy.spatial import cKDTree
    from tqdm import tqdm

    from houseditto.sim.camera import voxel_downsample

    vox = voxel_downsample(PointCloud(cloud.xyz, cloud.rgb), cfg.voxel_m)
    xyz, rgb = vox.xyz, vox.rgb
    logit_sum = np.zeros(len(xyz), np.float64)
    weight_sum = np.zeros(len(xyz), np.float64)
    rng = np.random.default_rng(0)
    blocks = []
    for c in block_centres(xyz[:, :2], cfg):
        inside = np.flatnonzero(np.all(np.abs(xyz[:, :2] - c) <= cfg.block_m / 2, axis=1))
        if len(inside) >= cfg.min_points:
            blocks.append((c, inside))
    model.eval()
    batches = [blocks[i:i + cfg.batch_size] for i in range(0, len(blocks), cfg.batch_size)]
    with torch.no_grad():
        for batch in tqdm(batches, desc="affordance", unit="batch", disable=not progress):
            picks, inputs = [], []
            for c, inside in batch:
                pick = inside[rng.choice(len(inside), cfg.n_points, replace=len(inside) < cfg.n_points)]
                local = xyz[pick] - np.array([c[0], c[1], 0.0], np.float32)
                picks.append(pick)
                inputs.append(np.concatenate([local, rgb[pick]], 1))
            logits = model(torch.from_numpy(np.stack(inputs).astype(np.float32))).numpy()
            for (c, inside), pick, lg in zip(batch, picks, logits):
                _, nn_idx = cKDTree(xyz[pick]).query(xyz[inside], k=3)
                spread = lg[nn_idx].mean(axis=1)
                off = np.abs(xyz[inside, :2] - c).max(axis=1) / (cfg.block_m / 2)
                w = np.clip(1.0 - off, 0.05, 1.0)  # trust block centres more than their edges
                logit_sum[inside] += w * spread
                weight_sum[inside] += w
    covered = weight_sum > 0
    prob_vox = np.zeros(len(xyz), np.float32)
    prob_vox[covered] = 1.0 / (1.0 + np.exp(-logit_sum[covered] / weight_sum[covered]))
    _, nearest = cKDTree(xyz).query(cloud.xyz)
    return prob_vox[nearest]
