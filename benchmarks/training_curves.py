"""Training curves of the shipped weights: loss and validation metric per epoch, one panel per model.

    python benchmarks/training_curves.py --weights weights --out docs/training_curves.png

Reads every ``*.history.json`` beside the weights (written by ``houseditto train``, one entry per
epoch) and draws the training loss (left axis) and the model's validation metric (right axis): the
affordance map's and the verifier's average precision on val (``val_ap``), the articulation network's
mobile-point IoU on val interactions with the geometric stage (``geo_iou``) or, for a network trained
without it, its own (``net_iou``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

METRICS = (("val_ap", "val AP"), ("geo_iou", "val IoU (+ geometry)"), ("net_iou", "val IoU (network)"))
"""The validation metric drawn for a model: the first of these its history has."""


def main(argv=None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default="weights")
    ap.add_argument("--out", default="docs/training_curves.png")
    args = ap.parse_args(argv)
    histories = {p.name.removesuffix(".history.json"): json.loads(p.read_text())
                 for p in sorted(Path(args.weights).glob("*.history.json"))}
    if not histories:
        raise SystemExit(f"{args.weights}: no *.history.json")
    cols = 3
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
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out} ({len(histories)} models)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
