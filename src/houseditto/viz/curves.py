"""Training curves (PNG): the training loss and the validation metric per epoch, one panel per model.

``houseditto train`` draws its run's ``history.png`` after every epoch (:func:`houseditto.train.loop.fit`);
``benchmarks/training_curves.py`` draws every shipped model's in one figure. The validation metric is
the first of :data:`METRICS` that most of a history's epochs have: the affordance map's and the
verifier's average precision on val (``val_ap``), the articulation network's mobile-point IoU on val
interactions with the geometric stage (``geo_iou``) or, for a network trained without it, its own
(``net_iou``). Needs matplotlib (the ``bench`` or ``dev`` extra); without it no picture is drawn.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

log = logging.getLogger("houseditto")

METRICS = (("val_ap", "val AP"), ("geo_iou", "val IoU (+ geometry)"), ("net_iou", "val IoU (network)"))
"""The validation metric drawn for a model: the first of these its history has."""
COLUMNS = 3
"""Panels per row."""


def training_figure(histories: dict[str, list[dict]], path: str | Path) -> Path | None:
    """Draw ``histories`` (model name → its per-epoch entries, as in ``history.json``: ``epoch``,
    ``train_loss`` and the metrics) to ``path`` (PNG); returns the path, or None without matplotlib
    or without any epoch."""
    histories = {name: hist for name, hist in histories.items() if hist}
    if not histories:
        return None
    try:
        import matplotlib
    except ImportError:
        log.info("no training curves: they need matplotlib (pip install 'houseditto[bench]')")
        return None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    from houseditto.io_utils import atomic_write_png

    cols = min(COLUMNS, len(histories))
    rows = math.ceil(len(histories) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False)
    for ax, (name, hist) in zip(axes.ravel(), histories.items()):
        epochs = [h["epoch"] for h in hist]
        ax.plot(epochs, [h["train_loss"] for h in hist], "o-", color="tab:blue", label="train loss")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("epoch", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        key, label = next(((k, lab) for k, lab in METRICS if sum(k in h for h in hist) > len(hist) / 2), (None, None))
        if key:
            right = ax.twinx()
            right.plot(epochs, [h.get(key, float("nan")) for h in hist], "s--", color="tab:orange", label=label)
            right.set_ylabel(label, fontsize=8, color="tab:orange")
            right.tick_params(labelsize=7)
        ax.set_ylabel("train loss", fontsize=8, color="tab:blue")
    for ax in axes.ravel()[len(histories):]:
        ax.axis("off")
    fig.tight_layout()
    return atomic_write_png(path, fig)
