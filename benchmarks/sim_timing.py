"""Simulator timings: a 3-room apartment scan and one full interaction (observe, pull, observe).

    python benchmarks/sim_timing.py [--out results/sim_timing.json] [--trials 10]

Prints a table and writes JSON. Targets (issue 2): scan ≤ 60 s, interaction ≤ 1.5 s on 2 cores.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import generate_apartment, split_seed, write_apartment
from houseditto.assets.scene_spec import load_scene
from houseditto.io_utils import atomic_write_json
from houseditto.sim.gripper import FloatingBallGripper
from houseditto.sim.oracle import opening_grasps, part_front_normal
from houseditto.sim.sensing import observe_object, scan_scene
from houseditto.sim.world import PyBulletWorld


def three_room_seed() -> int:
    for i in range(1000):
        seed = split_seed("dev-test", i)
        if len(generate_apartment(seed)[0]) == 3:
            return seed
    raise RuntimeError("no 3-room apartment in the first 1000 dev-test seeds")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/sim_timing.json")
    ap.add_argument("--trials", type=int, default=10)
    args = ap.parse_args()
    seed = three_room_seed()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        path = write_apartment(seed, tmp)
        rows.append(("generate + write apartment", time.perf_counter() - t, ""))
        t = time.perf_counter()
        world = PyBulletWorld(load_scene(path))
        rows.append(("load into PyBullet", time.perf_counter() - t, f"{len(world.joints)} movable joints"))
        t = time.perf_counter()
        scan = scan_scene(world)
        rows.append(("scan (3 rooms)", time.perf_counter() - t,
                     f"{scan.meta['renders']} renders 640x480, {len(scan):,} points"))
        gripper = FloatingBallGripper(world)
        start = world.save_state()
        times, parts = [], np.random.default_rng(0).permutation(len(world.joints))[: args.trials]
        for k in parts:
            joint = world.joints[k]
            world.restore_state(start)
            t = time.perf_counter()
            before = observe_object(world, joint.part_centre, part_front_normal(world, joint))
            grasps = opening_grasps(before, int(k), joint, limit=1)
            if grasps:
                gripper.pull(*grasps[0])
            observe_object(world, joint.part_centre, part_front_normal(world, joint))
            times.append(time.perf_counter() - t)
        rows.append(("interaction: observe + pull + observe", float(np.median(times)),
                     f"median of {len(times)}, max {max(times):.2f} s"))
        world.close()
    print(f"{'step':42s} {'seconds':>8s}  notes")
    for name, sec, note in rows:
        print(f"{name:42s} {sec:8.2f}  {note}")
    atomic_write_json(Path(args.out), {"seed": seed, "machine": platform.processor() or platform.machine(),
                                       "rows": [{"step": n, "seconds": s, "notes": x} for n, s, x in rows]})


if __name__ == "__main__":
    main()
