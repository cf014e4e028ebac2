"""Shipping a training run's checkpoint as compact weights (loading lives in :mod:`houseditto.weights`).

A run writes ``last.pt`` / ``best.pt`` (:mod:`houseditto.train.loop`); :func:`ship_checkpoint` copies
one into the packaged weights folder with float16 tensors, and
:func:`houseditto.weights.write_sha256sums` rewrites the ``SHA256SUMS`` beside it.
"""

from __future__ import annotations

from pathlib import Path

from houseditto.weights import load_checkpoint, save_checkpoint


def ship_checkpoint(src: str | Path, dst: str | Path, resumable: bool = False) -> None:
    """Copy a run checkpoint into the weights folder compactly: float tensors stored as float16
    (loading casts them back into the float32 model and optimizer), the optimizer and scheduler kept
    only when ``resumable``. Rewrite ``SHA256SUMS`` afterwards (:func:`houseditto.weights.write_sha256sums`)."""
    import torch

    def half(x):
        if isinstance(x, torch.Tensor):
            return x.half() if x.is_floating_point() else x
        if isinstance(x, dict):  # Adam's step counts stay exact
            return {k: v if k == "step" else half(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return type(x)(half(v) for v in x)
        return x

    ck = load_checkpoint(src)
    keep = {"model", "config", "history", "kind", "epoch"} | ({"optimizer", "scheduler"} if resumable else set())
    save_checkpoint(dst, {k: (half(v) if k in ("model", "optimizer") else v) for k, v in ck.items() if k in keep})
