"""Affordance on held-out val scenes: simulated hotspot precision of each model, and inference time.

    python benchmarks/affordance_eval.py --models weights/affordance.pt weights/affordance_annotation.pt \
        --scenes 10 --out results/affordance_eval.json

For every val scene (seeds never used in training): scan with the default pipeline settings, predict
the affordance map, point NMS (score ≥ 0.5, 15 cm), pull every hotspot in the paper's three directions
and count it a success when a part moved > 15° / 5 cm. Also times inference on a 200k-point scan.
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
from houseditto.eval.hotspot_precision import judge_hotspots, precision
from houseditto.io_utils import atomic_write_json
from houseditto.pipeline.affordance_map import predict_affordance
from houseditto.pipeline.hotspots import find_hotspots
from houseditto.sim.sensing import scan_scene
from houseditto.sim.world import PyBulletWorld
from houseditto.train.affordance import load_affordance_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", nargs="+", required=True)
    ap.add_argument("--scenes", type=int, default=10, help="val scenes 0..N-1")
    ap.add_argument("--out", default="results/affordance_eval.json")
    args = ap.parse_args()
    models = {Path(m).stem: load_affordance_model(m) for m in args.models}
    per_model = {name: {"outcomes": [], "parts_found": 0, "parts": 0} for name in models}
    timing = None
    for i in range(args.scenes):
        seed = split_seed("val", i)
        with tempfile.TemporaryDirectory() as tmp, PyBulletWorld(load_scene(write_apartment(seed, tmp))) as world:
            scan = scan_scene(world)
            eyes = np.asarray(scan.meta["viewpoints"])
            for name, model in models.items():
                t = time.perf_counter()
                scores = predict_affordance(model, scan)
                dt = time.perf_counter() - t
                hotspots = find_hotspots(scan.xyz, scores, eyes)
                outcomes = judge_hotspots(world, hotspots)
                rec = per_model[name]
                rec["outcomes"] += [o.success for o in outcomes]
                rec["parts_found"] += len({o.moved_part for o in outcomes if o.success})
                rec["parts"] += len(world.joints)
                print(f"scene {seed}: {name:28s} {len(hotspots):3d} hotspots, precision {precision(outcomes):.2f}, "
                      f"inference {dt:.1f} s on {len(scan):,} points")
            if timing is None and len(scan) >= 200_000:
                sub = scan.subset(np.linspace(0, len(scan) - 1, 200_000).astype(int))
                t = time.perf_counter()
                predict_affordance(next(iter(models.values())), sub)
                timing = time.perf_counter() - t
    rows = []
    print(f"\n{'model':30s} {'hotspots':>9s} {'precision':>10s} {'parts moved':>12s}")
    for name, rec in per_model.items():
        p = float(np.mean(rec["outcomes"])) if rec["outcomes"] else float("nan")
        cov = rec["parts_found"] / max(rec["parts"], 1)
        rows.append({"model": name, "hotspots": len(rec["outcomes"]), "precision": p, "part_coverage": cov})
        print(f"{name:30s} {len(rec['outcomes']):9d} {p:10.3f} {cov:12.3f}")
    print(f"inference on a 200k-point scan: {timing:.1f} s" if timing else "no scan reached 200k points")
    atomic_write_json(args.out, {"val_scenes": args.scenes, "machine": platform.machine(), "rows": rows,
                                 "inference_200k_s": timing})


if __name__ == "__main__":
    main()
