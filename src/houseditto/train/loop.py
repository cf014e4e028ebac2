"""What every training run shares: resuming from ``last.pt`` and saving an epoch.

Run folder: ``last.pt`` (model, optimizer, scheduler, epoch, config, history — resumable),
``best.pt`` (model of the best epoch by ``best_key``), ``history.json`` (per-epoch metrics).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from houseditto.io_utils import atomic_write_json
from houseditto.train.checkpoint import load_checkpoint, save_checkpoint


@dataclass(frozen=True)
class RunConfig:
    """The fields every training run has: data and val dataset folders, run folder, schedule, seed,
    torch threads (0: torch's default) and a wall-clock limit in minutes (0: none)."""

    data: tuple[str, ...] = ("data/train",)
    val: tuple[str, ...] = ("data/val",)
    out: str = "runs/run"
    epochs: int = 12
    batch_size: int = 8
    lr: float = 1e-3
    weight_decay: float = 1e-4
    seed: int = 0
    threads: int = 0
    max_minutes: float = 0.0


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
    if progress:
        from tqdm import tqdm

        tqdm.write(json.dumps({k: round(v, 4) if isinstance(v, float) else v for k, v in metrics.items()}))


def resume(out: Path, model, opt, sched) -> tuple[list[dict], int]:
    """Load ``out/last.pt`` into the objects if it exists; (history, finished epochs)."""
    if not (out / "last.pt").exists():
        return [], 0
    ck = load_checkpoint(out / "last.pt")
    model.load_state_dict(ck["model"])
    opt.load_state_dict(ck["optimizer"])
    sched.load_state_dict(ck["scheduler"])
    return ck["history"], ck["epoch"]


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
