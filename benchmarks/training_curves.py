"""Training curves of the shipped weights: loss and validation metric per epoch, one panel per model.

    python benchmarks/training_curves.py --weights weights --out docs/training_curves.png

Reads every ``*.history.json`` beside the weights (written by ``houseditto train``, one entry per
epoch) and draws them with :func:`houseditto.viz.curves.training_figure` (the training loss on the
left axis, the model's validation metric on the right).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from houseditto.viz.curves import training_figure


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", default="weights")
    ap.add_argument("--out", default="docs/training_curves.png")
    args = ap.parse_args(argv)
    histories = {p.name.removesuffix(".history.json"): json.loads(p.read_text())
                 for p in sorted(Path(args.weights).glob("*.history.json"))}
    if not histories:
        raise SystemExit(f"{args.weights}: no *.history.json")
    if training_figure(histories, args.out) is None:
        raise SystemExit("the curves need matplotlib: pip install 'houseditto[bench]'")
    print(f"wrote {args.out} ({len(histories)} models)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
