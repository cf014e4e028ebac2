"""Scene-wide affordance by overlapping blocks.

The scan is voxel-downsampled to ``voxel_m`` (the training density), tiled by ``block_m`` square
columns every ``stride_m`` in x and y; each block is subsampled to ``n_points`` (as in training),
scored, and its logits spread to all the block's voxel points by ``neighbours``-nearest-neighbour
interpolation. Overlapping blocks are averaged (in logit space, weighted towards block centres); the
voxel scores are finally copied to every original point by nearest neighbour. Output: (N,)
probabilities. ``voxel_m``, ``block_m`` and ``n_points`` are the model's own (its checkpoint's
training config, :class:`~houseditto.models.affordance.AffordanceInputs`) unless set here.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.types import PointCloud


@dataclass(frozen=True)
class BlockConfig:
    """How the scene is tiled into network inputs (metres, world frame)."""

    voxel_m: float | None = None
    """Voxel size the scan is thinned to (m); ``None``: the model's training voxel."""
    block_m: float | None = None
    """Side of the square block columns in x, y (m); ``None``: the model's training block."""
    n_points: int | None = None
    """Points drawn per block; ``None``: the model's training count."""
    stride_m: float = 1.0
    """Largest spacing of block centres in x and y (m); blocks overlap where it is below ``block_m``."""
    batch_size: int = 4
    """Blocks per network call. Every block's scores are the same at any batch size (tested); on the
    demo apartment's scan (140k points, the shipped network) the map took 0.84-0.90 s at 4 against
    1.06-1.19 s at 8 on two threads of the 2-core machine, 1.23-1.53 against 1.41-1.50 s on one
    (interleaved in one process, 2026-12-25)."""
    min_points: int = 64
    """Blocks with fewer voxel points are skipped."""
    neighbours: int = 3
    """Sampled points whose logits are averaged onto each voxel point of a block."""
    edge_weight: float = 0.05
    """Weight of a block's logits at its edge (1 at its centre, falling linearly)."""
    seed: int = 0
    """Seed of the per-block point sampling."""

    def for_model(self, model) -> BlockConfig:
        """This config with ``voxel_m``, ``block_m`` and ``n_points`` filled from ``model.inputs``
        (a fresh :class:`~houseditto.models.affordance.AffordanceInputs` when it has none)."""
        inputs = getattr(model, "inputs", None)
        if inputs is None:
            from houseditto.models.affordance import AffordanceInputs

            inputs = AffordanceInputs()
        return replace(self, voxel_m=self.voxel_m or inputs.voxel_m, block_m=self.block_m or inputs.block_m,
                       n_points=self.n_points or inputs.n_points)


def _axis_centres(lo: float, hi: float, cfg: BlockConfig) -> np.ndarray:
    if hi - lo <= cfg.block_m:
        return np.array([(lo + hi) / 2.0])
    n = int(np.ceil((hi - lo - cfg.block_m) / cfg.stride_m)) + 1
    return np.linspace(lo + cfg.block_m / 2, hi - cfg.block_m / 2, n)  # spacing ≤ stride, edges covered


def block_centres(xy: np.ndarray, cfg: BlockConfig) -> np.ndarray:
    """(K, 2) centres (m, world x, y) of the blocks tiling the bounding box of ``xy`` (M, 2);
    ``cfg.block_m`` must be set (:meth:`BlockConfig.for_model`)."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    gx, gy = _axis_centres(lo[0], hi[0], cfg), _axis_centres(lo[1], hi[1], cfg)
    return np.stack(np.meshgrid(gx, gy, indexing="ij"), -1).reshape(-1, 2)


def predict_affordance(model, cloud: PointCloud, cfg: BlockConfig = BlockConfig(),
                       progress: bool = False) -> np.ndarray:
    """(N,) float32 affordance probability of every point of ``cloud`` (world frame); unset
    ``cfg`` fields are the model's (:meth:`BlockConfig.for_model`)."""
    import torch
    from scipy.spatial import cKDTree
    from tqdm import tqdm

    from houseditto.sim.camera import voxel_downsample

    cfg = cfg.for_model(model)
    vox = voxel_downsample(PointCloud(cloud.xyz, cloud.rgb), cfg.voxel_m)
    xyz, rgb = vox.xyz, vox.rgb
    logit_sum = np.zeros(len(xyz), np.float64)
    weight_sum = np.zeros(len(xyz), np.float64)
    rng = np.random.default_rng(cfg.seed)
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
                _, nn_idx = cKDTree(xyz[pick]).query(xyz[inside], k=cfg.neighbours)
                spread = lg[nn_idx].mean(axis=1)
                off = np.abs(xyz[inside, :2] - c).max(axis=1) / (cfg.block_m / 2)
                w = np.clip(1.0 - off, cfg.edge_weight, 1.0)  # trust block centres more than their edges
                logit_sum[inside] += w * spread
                weight_sum[inside] += w
    covered = weight_sum > 0
    prob_vox = np.zeros(len(xyz), np.float32)
    prob_vox[covered] = 1.0 / (1.0 + np.exp(-logit_sum[covered] / weight_sum[covered]))
    _, nearest = cKDTree(xyz).query(cloud.xyz)
    return prob_vox[nearest]
