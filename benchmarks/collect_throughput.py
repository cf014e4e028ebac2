"""Data-collection throughput on 2 cores: interactions per minute, scenes per hour, and the time the
default training set (train 0:240 + val 0:30) takes.

    python benchmarks/collect_throughput.py [--scenes 6] [--workers 2] [--out results/collect_throughput.json]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import split_seed
from houseditto.data.collect import collect
from houseditto.data.storage import load_shard
from houseditto.io_utils import atomic_write_json

DEFAULT_SET = {"train": 240, "val": 30}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--first", type=int, default=1000, help="first train-split scene index (outside 0:240)")
    ap.add_argument("--out", default="results/collect_throughput.json")
    args = ap.parse_args()
    seeds = [split_seed("train", args.first + i) for i in range(args.scenes)]
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        m = collect(tmp, "train", seeds, workers=args.workers, progress=False)
        wall = time.perf_counter() - t
        pulls = 0
        for s in seeds:  # pulls simulated: every grasped try and direction, plus one per articulation sample
            z = load_shard(Path(tmp), s)
            pulls += int(z["aff_try_grasped"].sum()) + len(z["art_state"])
    c = m["counts"]
    per_scene = wall / max(c["scenes"], 1)
    default_minutes = per_scene * sum(DEFAULT_SET.values()) / 60.0
    rows = {"scenes": c["scenes"], "wall_s": wall, "pulls": pulls, "articulation_samples": c["articulation_samples"],
            "interactions_per_min": pulls / wall * 60.0, "scenes_per_hour": 3600.0 / per_scene,
            "default_set_minutes": default_minutes, "workers": args.workers}
    print(f"{'scenes':28s} {c['scenes']}")
    print(f"{'wall time (s)':28s} {wall:.1f}")
    print(f"{'pulls simulated':28s} {pulls}  ({rows['interactions_per_min']:.0f} per minute)")
    print(f"{'articulation samples':28s} {c['articulation_samples']}")
    print(f"{'scenes per hour':28s} {rows['scenes_per_hour']:.0f}")
    print(f"{'default set (270 scenes)':28s} {default_minutes:.0f} min")
    atomic_write_json(args.out, {k: (float(v) if isinstance(v, np.floating) else v) for k, v in rows.items()})


if __name__ == "__main__":
    main()
