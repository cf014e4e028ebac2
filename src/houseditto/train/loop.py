"""What every training run shares: resuming from ``last.pt`` and saving an epoch.

Run folder: ``last.pt`` (model, optimizer, scheduler, epoch, config, history — resumable),
``best.pt`` (model of the best epoch by ``best_key``), ``history.json`` (per-epoch metrics) and
``history.png`` (their curves, :func:`houseditto.viz.curves.training_figure`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from houseditto.io_utils import atomic_write_json
from houseditto.viz.curves import training_figure
from houseditto.weights import load_checkpoint, save_checkpoint


@dataclass(frozen=True)
class RunConfig:
    """The fields every training run has."""

    data: tuple[str, ...] = ("data/train",)
    """Training dataset folder(s)."""
    val: tuple[str, ...] = ("data/val",)
    """Validation dataset folder(s)."""
    out: str = "runs/run"
    """Run folder: ``last.pt``, ``best.pt``, ``history.json`` (rerun with the same one to resume)."""
    epochs: int = 12
    """Epochs to train in all (a resumed run continues up to this)."""
    batch_size: int = 8
    """Samples per optimiser step."""
    lr: float = 1e-3
    """AdamW learning rate at the start of the cosine schedule."""
    weight_decay: float = 1e-4
    """AdamW weight decay."""
    seed: int = 0
    """Seed of initialisation, sampling, augmentation and the epoch order."""
    threads: int = 0
    """Torch threads (0: torch's default)."""
    max_minutes: float = 0.0
    """Stop after the epoch that passes this wall-clock time (min; 0: no limit)."""


EPOCHS_PER_SEED = 1000
"""Epoch seeds of different run seeds never meet within this many epochs."""


def set_seed(seed: int) -> None:
    """Seed Python's and torch's generators (numpy randomness is drawn from explicit Generators)."""
    import random

    import torch

    random.seed(seed)
    torch.manual_seed(seed)


def epoch_seed(seed: int, epoch: int) -> int:
    """The seed of one epoch's randomness (shuffling, dropout): a function of the run's seed and the
    epoch alone, so that resuming after epoch k trains epoch k + 1 exactly as a straight run does."""
    return seed * EPOCHS_PER_SEED + epoch


def train_epoch(model, opt, loader, loss_fn, desc: str, progress: bool) -> float:
    """One pass: ``loss_fn(batch) → (loss, {name: float})``; returns the mean loss."""
    import numpy as np
    from tqdm import tqdm

    model.train()
    losses = []
    bar = tqdm(loader, desc=desc, unit="batch", disable=not progress)
    for batch in bar:
        loss, parts = loss_fn(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
        bar.set_postfix(loss=f"{np.mean(losses[-20:]):.3f}", **{k: f"{v:.3f}" for k, v in parts.items()})
    return float(np.mean(losses)) if losses else float("nan")


def log_epoch(metrics: dict, progress: bool) -> None:
    """One JSON line of the epoch's metrics on the ``houseditto`` logger (INFO) when ``progress``."""
    if progress:
        from houseditto.logs import log

        log.info(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in metrics.items()}))


def resume(out: Path, model, opt, sched) -> tuple[list[dict], int]:
    """Load ``out/last.pt`` into the objects if it exists; (history, finished epochs)."""
    if not (out / "last.pt").exists():
        return [], 0
    ck = load_checkpoint(out / "last.pt")
    model.load_state_dict(ck["model"])
    opt.load_state_dict(ck["optimizer"])
    sched.load_state_dict(ck["scheduler"])
    return ck["history"], ck["epoch"]


def fit(cfg: RunConfig, out: Path, model, opt, sched, train_ds, loss_fn, validate, kind: str, best_key: str,
        progress: bool, collate_fn=None, on_fresh_start=None) -> list[dict]:
    """The epoch loop every training shares: resume from ``out/last.pt`` (else call
    ``on_fresh_start()``, e.g. to load initial weights), then per epoch a shuffled pass
    (``loss_fn(batch) → (loss, {name: float})``; the order a function of seed and epoch), a scheduler
    step, ``validate() → {metric: value}`` in eval mode, and the bookkeeping of :func:`save_epoch`;
    stops after the epoch that passes ``cfg.max_minutes``. Returns the history."""
    import time
    from dataclasses import asdict

    import torch
    from torch.utils.data import DataLoader

    config = json.loads(json.dumps(asdict(cfg)))
    history, start = resume(out, model, opt, sched)
    if start == 0 and on_fresh_start is not None:
        on_fresh_start()
    t0 = time.time()
    for epoch in range(start, cfg.epochs):
        set_seed(epoch_seed(cfg.seed, epoch))  # dropout and the like: a resumed run draws what a straight one does
        train_ds.set_epoch(epoch)
        gen = torch.Generator().manual_seed(epoch_seed(cfg.seed, epoch))
        loader = DataLoader(train_ds, batch_size=cfg.batch_size, shuffle=True, generator=gen, drop_last=True,
                            collate_fn=collate_fn)
        train_loss = train_epoch(model, opt, loader, loss_fn, f"epoch {epoch + 1}/{cfg.epochs}", progress)
        sched.step()
        model.eval()
        metrics = {"epoch": epoch + 1, "train_loss": train_loss, "lr": sched.get_last_lr()[0],
                   "minutes": (time.time() - t0) / 60.0, **validate()}
        history.append(metrics)
        save_epoch(out, model, opt, sched, config, history, kind, best_key)
        log_epoch(metrics, progress)
        if cfg.max_minutes and (time.time() - t0) / 60.0 > cfg.max_minutes:
            break
    return history


def save_epoch(out: Path, model, opt, sched, config: dict, history: list[dict], kind: str, best_key: str) -> None:
    """Append-only bookkeeping after an epoch (``history[-1]`` is the epoch just finished)."""
    history[-1] = json.loads(json.dumps(history[-1]))  # plain floats: loadable with weights_only
    epoch = history[-1]["epoch"]
    state = {"model": model.state_dict(), "optimizer": opt.state_dict(), "scheduler": sched.state_dict(),
             "epoch": epoch, "config": config, "history": history, "kind": kind}
    save_checkpoint(out / "last.pt", state)
    scores = [h.get(best_key, -math.inf) for h in history]
    scores = [-math.inf if s != s else s for s in scores]  # NaN never wins
    if scores[-1] >= max(scores):
        save_checkpoint(out / "best.pt", {k: state[k] for k in ("model", "config", "history", "epoch", "kind")})
    atomic_write_json(out / "history.json", history)
    training_figure({f"{kind} ({out.name})": history}, out / "history.png")
