"""Affordance on held-out val scenes: simulated hotspot precision of each model, and inference time.

    python benchmarks/affordance_eval.py --models weights/affordance.pt weights/affordance_annotation.pt \
        --verifier weights/verifier.pt --scenes 4 --out results/affordance_eval.json

For every val scene (seeds never used in training): scan as ``houseditto run`` does (320×240 renders,
2.5 cm voxels, the affordance training density), predict
the affordance map, point NMS (score ≥ 0.5, 15 cm), pull every hotspot in the paper's three directions
and count it a success when a part moved > 15° / 5 cm. NMS keeps points in descending score order, so
the hotspots at a higher threshold are exactly the kept ones scoring above it: one set of pulls gives
precision at every threshold. With ``--verifier``, the first model is also scored with the
verifier's second look (``pipeline/verifier.py``: its 400 best NMS candidates, those the verifier
scores ≥ 0.5 kept, best first, at most 200); its thresholds apply to the verifier's score. Val
scenes 20 and on are the verifier's own validation set; keep ``--scenes`` ≤ 20. Also times
inference on a 200k-point scan (a dense 640×480 / 1.5 cm scan of the first val scene, cut to 200k
points).
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import split_seed, write_apartment
from houseditto.assets.scene_spec import load_scene
from houseditto.io_utils import atomic_write_json
from houseditto.pipeline.affordance_map import predict_affordance
from houseditto.pipeline.hotspots import NMSConfig, find_hotspots
from houseditto.pipeline.system import load_affordance
from houseditto.pipeline.verifier import find_verified_hotspots
from houseditto.sim.judge import judge_hotspots, precision
from houseditto.sim.sensing import TRAINING_SCAN, scan_scene
from houseditto.sim.world import PyBulletWorld


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", required=True)
    ap.add_argument("--verifier", default=None, help="hotspot verifier weights: also score the first model with it")
    ap.add_argument("--scenes", type=int, default=4, help="val scenes 0..N-1 (≤ 20)")
    ap.add_argument("--out", default="results/affordance_eval.json")
    args = ap.parse_args()
    models = {Path(m).stem: load_affordance(m) for m in args.models}
    first = next(iter(models))
    verifier = None
    if args.verifier:
        from houseditto.models.verifier import HotspotVerifier

        verifier = HotspotVerifier.from_checkpoint(args.verifier)
    names = [*models, *([f"{first} + {Path(args.verifier).stem}"] if verifier else [])]
    thresholds = (0.5, 0.6, 0.7, 0.8, 0.9)
    per_model = {name: {"outcomes": [], "scores": [], "found": {t: 0 for t in thresholds}, "parts": 0}
                 for name in names}
    timing = None
    for i in range(args.scenes):
        seed = split_seed("val", i)
        with tempfile.TemporaryDirectory() as tmp, PyBulletWorld(load_scene(write_apartment(seed, tmp))) as world:
            scan = scan_scene(world, TRAINING_SCAN)
            eyes = np.asarray(scan.meta["viewpoints"])
            judged = {}  # scan point index → outcome (the pull depends on the point and its normal only)
            for name in names:
                t = time.perf_counter()
                if name in models:
                    scores = predict_affordance(models[name], scan)
                    hotspots = find_hotspots(scan.xyz, scores, eyes)
                    if name == first:
                        first_scores = scores
                else:
                    hotspots = find_verified_hotspots(verifier, scan.xyz, scan.rgb, first_scores, eyes, NMSConfig())
                dt = time.perf_counter() - t
                todo = [h for h in hotspots if h.index not in judged]
                judged.update({h.index: o for h, o in zip(todo, judge_hotspots(world, todo))})
                outcomes = [judged[h.index] for h in hotspots]
                rec = per_model[name]
                rec["outcomes"] += [o.success for o in outcomes]
                rec["scores"] += [h.score for h in hotspots]
                for t in thresholds:
                    rec["found"][t] += len({o.moved_part for o, h in zip(outcomes, hotspots)
                                            if o.success and h.score >= t})
                rec["parts"] += len(world.joints)
                print(f"scene {seed}: {name:28s} {len(hotspots):3d} hotspots, precision {precision(outcomes):.2f}, "
                      f"inference {dt:.1f} s on {len(scan):,} points")
            if timing is None:  # a dense scan (640×480, 1.5 cm) cut to 200k points, for the timing
                dense = scan_scene(world)
                if len(dense) >= 200_000:
                    sub = dense.subset(np.linspace(0, len(dense) - 1, 200_000).astype(int))
                    t = time.perf_counter()
                    predict_affordance(next(iter(models.values())), sub)
                    timing = time.perf_counter() - t
    rows = []
    print(f"\n{'model':30s} {'min score':>9s} {'hotspots':>9s} {'precision':>10s} {'parts moved':>12s}")
    for name, rec in per_model.items():
        ok, sc = np.asarray(rec["outcomes"], bool), np.asarray(rec["scores"])
        for t in thresholds:
            keep = sc >= t
            p = float(ok[keep].mean()) if keep.any() else float("nan")
            cov = rec["found"][t] / max(rec["parts"], 1)
            rows.append({"model": name, "min_score": t, "hotspots": int(keep.sum()), "precision": p,
                         "part_coverage": cov})
            print(f"{name:30s} {t:9.1f} {int(keep.sum()):9d} {p:10.3f} {cov:12.3f}")
    print(f"inference on a 200k-point scan: {timing:.1f} s" if timing else "no scan reached 200k points")
    atomic_write_json(args.out, {"val_scenes": args.scenes, "machine": platform.machine(), "rows": rows,
                                 "inference_200k_s": timing})


if __name__ == "__main__":
    main()
