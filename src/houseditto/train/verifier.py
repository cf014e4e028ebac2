"""``houseditto train verifier``: train the hotspot verifier on ``houseditto collect-verifier`` crops.

Per epoch: one pass over every training crop (augmented), then validation on the val crops: AP and
accuracy at 0.5, and what the system gains — per val scene, the precision of the hotspots the
verifier keeps (score ≥ 0.5, best first, at most ``max_hotspots``) beside that of the affordance net's
own first ``max_hotspots`` (the stored NMS order). Checkpoints every epoch (``last.pt``) and on best
val AP (``best.pt``); rerunning with the same ``--out`` resumes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.models.verifier import VerifierInputs, VerifierNetConfig
from houseditto.train.loop import RunConfig


@dataclass(frozen=True)
class VerifierTrainConfig(RunConfig):
    """Training of the hotspot verifier; ``n_points`` and ``voxel_m`` are stored in the checkpoint
    and read back at run time (:class:`~houseditto.models.verifier.VerifierInputs`)."""

    data: tuple[str, ...] = ("data/train_verifier",)
    """``houseditto collect-verifier`` folder(s) to train on."""
    val: tuple[str, ...] = ("data/val_verifier",)
    """``houseditto collect-verifier`` folder(s) to validate on."""
    out: str = "runs/verifier"
    """Run folder: ``last.pt``, ``best.pt``, ``history.json`` (rerun with the same one to resume)."""
    epochs: int = 5
    """Epochs to train in all (a resumed run continues up to this)."""
    batch_size: int = 16
    """Windows per optimiser step."""
    n_points: int = VerifierInputs.n_points
    """Points drawn from each hotspot window."""
    voxel_m: float = VerifierInputs.voxel_m
    """Voxel size the collected windows were thinned to (m); recorded so that inference thins a scan to it."""
    init: str = ""
    """Start from these weights (a checkpoint or shipped weights) instead of random; ignored on resume."""
    colour_free_p: float = 0.0
    """Probability that a training window's colours are removed (geometry and shading only)."""
    max_hotspots: int = 200
    """Hotspots kept per val scene when comparing the verifier's precision with the affordance order."""
    net: VerifierNetConfig = field(default_factory=VerifierNetConfig)
    """The network's architecture."""


def kept_precision(prob: np.ndarray, label: np.ndarray, scene: np.ndarray, max_hotspots: int,
                   min_score: float = 0.5) -> dict:
    """Precision and count of the hotspots kept by the verifier vs the affordance order, per scene
    (candidates stored in NMS order)."""
    kept_ok = kept = base_ok = base = 0
    for s in np.unique(scene):
        rows = np.flatnonzero(scene == s)
        base_rows = rows[:max_hotspots]
        base, base_ok = base + len(base_rows), base_ok + int(label[base_rows].sum())
        order = rows[np.argsort(-prob[rows], kind="stable")]
        chosen = order[prob[order] >= min_score][:max_hotspots]
        kept, kept_ok = kept + len(chosen), kept_ok + int(label[chosen].sum())
    return {"verified_precision": kept_ok / kept if kept else float("nan"), "verified_hotspots": kept,
            "verified_successes": kept_ok, "affordance_precision": base_ok / base if base else float("nan"),
            "affordance_hotspots": base, "affordance_successes": base_ok}


def evaluate_verifier(model, dataset, batch_size: int, max_hotspots: int) -> dict:
    import torch
    from torch.utils.data import DataLoader

    from houseditto.train.affordance import average_precision

    model.eval()
    probs = []
    with torch.no_grad():
        for b in DataLoader(dataset, batch_size=batch_size, shuffle=False):
            probs.append(torch.sigmoid(model(b["crop"], b["normal_z"])).numpy())
    p, y = np.concatenate(probs), dataset.data["label"].astype(np.int64)
    return {"val_ap": average_precision(p, y), "val_accuracy": float(((p >= 0.5) == (y == 1)).mean()),
            "val_crops": len(y), **kept_precision(p, y, dataset.data["scene"], max_hotspots)}


def train_verifier(cfg: VerifierTrainConfig, progress: bool = True) -> list[dict]:
    """Train (or resume) and return the per-epoch history."""
    import torch

    from houseditto.data.verifier_data import VerifierCrops
    from houseditto.models.verifier import HotspotVerifier
    from houseditto.train.loop import fit, set_seed

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    set_seed(cfg.seed)
    train_ds = VerifierCrops(list(cfg.data), cfg.n_points, augment=True, seed=cfg.seed, colour_free_p=cfg.colour_free_p)
    val_ds = VerifierCrops(list(cfg.val), cfg.n_points, augment=False, seed=cfg.seed + 1)
    model = HotspotVerifier(cfg.net, VerifierInputs(cfg.n_points, cfg.voxel_m))
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs)

    def loss_fn(b):
        return torch.nn.functional.binary_cross_entropy_with_logits(model(b["crop"], b["normal_z"]), b["label"]), {}

    def load_init():
        if cfg.init:
            from houseditto.weights import load_model

            model.load_state_dict(load_model(cfg.init, "verifier").state)

    return fit(cfg, out, model, opt, sched, train_ds, loss_fn,
               lambda: evaluate_verifier(model, val_ds, cfg.batch_size, cfg.max_hotspots), "verifier", "val_ap",
               progress, on_fresh_start=load_init)

