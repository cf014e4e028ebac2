"""``houseditto train affordance``: train the affordance net on collected blocks, CPU first.

Per epoch: one pass over ``blocks_per_scene`` random blocks of every training scene (augmented),
then validation on fixed val blocks — AP and F1 at 0.5 over the *tried* val points (what matters is
whether pulling moves a part, for both label styles), and a hotspot-precision proxy: whole-scene
prediction on val scans, point NMS, and the fraction of hotspots whose nearest tried point (within
5 cm) moved a part. Checkpoints every epoch (``last.pt``) and on best val AP (``best.pt``); rerunning
with the same ``--out`` resumes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.models.affordance import AffordanceInputs, AffordanceNetConfig
from houseditto.train.loop import RunConfig


@dataclass(frozen=True)
class AffordanceTrainConfig(RunConfig):
    """Training of the affordance net; ``n_points``, ``block_m`` and ``voxel_m`` are stored in the
    checkpoint and read back at run time (:class:`~houseditto.models.affordance.AffordanceInputs`)."""

    out: str = "runs/affordance"
    """Run folder: ``last.pt``, ``best.pt``, ``history.json`` (rerun with the same one to resume)."""
    label: str = "tried"
    """Label style, one of ``tried`` (pull outcomes only), ``tried-static`` (plus every static point
    as a known negative: a pull on static geometry cannot move a part) or ``annotation`` (every part
    point positive)."""
    mined: tuple[str, ...] = ()
    """Hard-example folders (``houseditto mine``) whose pull outcomes join the training tries."""
    init: str = ""
    """Start from these weights (a checkpoint or shipped weights) instead of random; ignored on resume."""
    n_points: int = AffordanceInputs.n_points
    """Points per training block."""
    block_m: float = AffordanceInputs.block_m
    """Side of the square training blocks (m)."""
    voxel_m: float = AffordanceInputs.voxel_m
    """Voxel size of the training scans (m); recorded so that inference thins a scan to it."""
    blocks_per_scene: int = 16
    """Random blocks drawn from each training scene per epoch."""
    colour_free_p: float = 0.0
    """Probability that a training block's colours are removed (geometry and shading only)."""
    val_blocks_per_scene: int = 6
    """Fixed validation blocks per val scene."""
    val_scenes_for_hotspots: int = 3
    """Val scenes (per val folder) scored whole for the hotspot-precision proxy."""
    net: AffordanceNetConfig = field(default_factory=AffordanceNetConfig)
    """The network's architecture."""


def average_precision(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the precision–recall curve (step-wise), labels in {0, 1}."""
    order = np.argsort(-scores, kind="stable")
    y = labels[order].astype(np.float64)
    if y.sum() == 0:
        return float("nan")
    tp = np.cumsum(y)
    precision = tp / np.arange(1, len(y) + 1)
    return float((precision * y).sum() / y.sum())


def f1_at(scores: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> float:
    pred = scores >= threshold
    tp = float((pred & (labels == 1)).sum())
    denom = pred.sum() + (labels == 1).sum()
    return 2 * tp / denom if denom else float("nan")


def evaluate_blocks(model, loader) -> dict:
    import torch

    model.eval()
    scores, labels = [], []
    with torch.no_grad():
        for batch in loader:
            prob = torch.sigmoid(model(batch["points"]))
            mask = batch["labels"] >= 0
            scores.append(prob[mask].numpy())
            labels.append(batch["labels"][mask].numpy())
    s, y = np.concatenate(scores), np.concatenate(labels)
    return {"val_ap": average_precision(s, y), "val_f1": f1_at(s, y), "val_points": len(y),
            "val_positive_fraction": float(y.mean()) if len(y) else float("nan")}


def hotspot_precision_proxy(model, val_roots, n_scenes: int) -> dict:
    """Hotspots on val scans judged by the nearest tried point within 5 cm (no simulation)."""
    from scipy.spatial import cKDTree

    from houseditto.data.storage import dataset_seeds, load_shard
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import point_nms
    from houseditto.types import PointCloud

    hits = judged = total = 0
    for root in val_roots:
        for seed in dataset_seeds(root)[:n_scenes]:
            z = load_shard(Path(root), seed)
            prob = predict_affordance(model, PointCloud(z["aff_xyz"], z["aff_rgb"]))
            keep = point_nms(z["aff_xyz"], prob)
            total += len(keep)
            tried = z["aff_xyz"][z["aff_try_index"]]
            if len(keep) == 0:
                continue
            d, j = cKDTree(tried).query(z["aff_xyz"][keep])
            near = d < 0.05
            judged += int(near.sum())
            hits += int(z["aff_try_label"][j[near]].sum())
    return {"hotspots": total, "hotspots_judged": judged,
            "hotspot_precision_proxy": hits / judged if judged else float("nan")}


def train_affordance(cfg: AffordanceTrainConfig, progress: bool = True) -> list[dict]:
    """Train (or resume) and return the per-epoch history."""
    import torch
    from torch.utils.data import DataLoader

    from houseditto.data.datasets import NO_AUGMENT, AffordanceBlocks, Augment
    from houseditto.models.affordance import AffordanceNet, bce_dice_loss
    from houseditto.train.loop import fit, set_seed

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    set_seed(cfg.seed)
    train_ds = AffordanceBlocks(list(cfg.data), cfg.n_points, cfg.block_m, cfg.blocks_per_scene,
                                Augment(colour_free_p=cfg.colour_free_p), seed=cfg.seed, label=cfg.label,
                                mined=cfg.mined)
    val_ds = AffordanceBlocks(list(cfg.val), cfg.n_points, cfg.block_m, cfg.val_blocks_per_scene, NO_AUGMENT,
                              seed=cfg.seed + 1)
    val_loader = DataLoader(val_ds, batch_size=cfg.batch_size, shuffle=False)
    model = AffordanceNet(cfg.net, AffordanceInputs(cfg.n_points, cfg.block_m, cfg.voxel_m))
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)

    def load_init():
        if cfg.init:
            from houseditto.weights import load_model

            model.load_state_dict(load_model(cfg.init, "affordance").state)

    return fit(cfg, out, model, opt, sched, train_ds, lambda b: (bce_dice_loss(model(b["points"]), b["labels"]), {}),
               lambda: {**evaluate_blocks(model, val_loader),
                        **hotspot_precision_proxy(model, cfg.val, cfg.val_scenes_for_hotspots)},
               "affordance", "val_ap", progress, on_fresh_start=load_init)

