"""``houseditto train articulation --variant {full,no-heatmap,screwnet}``: CPU-first training.

Per epoch: a pass over the articulation samples (augmented), then validation of the network alone
on held-out samples (:mod:`houseditto.eval.metrics`: IoU, axis errors, revolute position error at
the part, state errors, type accuracy). The stored samples are subsampled to 4096 points, too sparse
for the geometric stage's 1.5 cm inlier test; the geometric stage is evaluated on full-resolution
held-out interactions by ``benchmarks/articulation_eval.py``. Checkpoints ``last.pt`` every
epoch and ``best.pt`` on the best validation IoU; rerunning with the same ``--out`` resumes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.models.articulation import ArticulationInputs, ArticulationNetConfig
from houseditto.train.loop import RunConfig


@dataclass(frozen=True)
class ArticulationTrainConfig(RunConfig):
    """Training of the articulation net; ``n_points`` is stored in the checkpoint and read back at run time."""

    out: str = "runs/articulation_full"
    """Run folder: ``last.pt``, ``best.pt``, ``history.json`` (rerun with the same one to resume)."""
    epochs: int = 15
    """Epochs to train in all (a resumed run continues up to this)."""
    n_points: int = ArticulationInputs.n_points
    """Points per observation cloud."""
    val_samples: int = 120
    """Held-out samples the network alone is scored on after each epoch."""
    net: ArticulationNetConfig = field(default_factory=ArticulationNetConfig)
    """The network's architecture (``net.variant`` picks the ablation)."""


def collate(items: list[dict]) -> dict:
    import torch

    out = {k: torch.stack([it[k] for it in items]) for k in items[0] if k != "category"}
    out["category"] = [it["category"] for it in items]
    return out


def validate(model, dataset, n: int) -> dict:
    """Summary of the network alone over the first ``n`` samples of ``dataset`` (keys ``net_*``)."""
    from houseditto.eval.metrics import joint_errors, summarise
    from houseditto.pipeline.articulation import ArticulationEstimator
    from houseditto.robot import Interaction

    est_net = ArticulationEstimator(model, dataset.n_points, geometry=None)
    rows_net = []
    for i in range(min(n, len(dataset))):
        s = dataset[i]
        b, a = s["before"].numpy(), s["after"].numpy()
        interaction = Interaction.of_arrays(b[:, :3], b[:, 3:], a[:, :3], a[:, 3:], s["contact_before"].numpy(),
                                            s["contact_after"].numpy())
        truth = ("revolute" if int(s["joint_type"]) == 1 else "prismatic", s["axis"].numpy(), s["pivot"].numpy(),
                 float(s["state"]), b[s["before_mobile"].numpy() > 0.5, :3].mean(axis=0)
                 if s["before_mobile"].sum() > 0 else np.zeros(3),
                 s["before_mobile"].numpy() > 0.5, s["after_mobile"].numpy() > 0.5)
        rows_net.append(joint_errors(est_net.estimate(interaction, np.zeros(3)), *truth))
    return {f"net_{k}": v for k, v in summarise(rows_net).items()}


def train_articulation(cfg: ArticulationTrainConfig, progress: bool = True) -> list[dict]:
    import torch

    from houseditto.data.datasets import NO_AUGMENT, ArticulationSamples
    from houseditto.models.articulation import ArticulationNet, articulation_loss
    from houseditto.train.loop import fit

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    train_ds = ArticulationSamples(list(cfg.data), cfg.n_points, seed=cfg.seed)
    val_ds = ArticulationSamples(list(cfg.val), cfg.n_points, NO_AUGMENT, seed=cfg.seed + 1)
    model = ArticulationNet(cfg.net, ArticulationInputs(cfg.n_points))
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)

    def loss_fn(batch):
        pred = model(batch["before"], batch["after"], batch["contact_before"], batch["contact_after"])
        return articulation_loss(pred, batch, cfg.net.variant)

    return fit(cfg, out, model, opt, sched, train_ds, loss_fn, lambda: validate(model, val_ds, cfg.val_samples),
               "articulation", "net_iou", progress, collate_fn=collate)

