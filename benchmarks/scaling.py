"""Scaling curves: what the system's stages cost as their inputs grow (issue 19).

    python benchmarks/scaling.py --out results/speed/scaling

Four curves, wall clock on one torch thread (medians of ``--repeats`` where a stage is cheap enough to
repeat), written to ``OUT/scaling.json`` and drawn in ``OUT/scaling.png``:

1. **points per object**: one interaction (the widest door of val apartment 0, observed with 4 mm
   voxels, pulled open as the oracle grasps it), both clouds randomly subsampled to 4k-64k points; the
   estimate (articulation network + geometric stage, :class:`~houseditto.pipeline.articulation.ArticulationEstimator`).
2. **points per scene**: a 6-room val apartment scanned with 8 mm voxels, randomly subsampled to
   50k-1M points; the affordance map (:func:`~houseditto.pipeline.affordance_map.predict_affordance`)
   and the verified hotspots (:func:`~houseditto.pipeline.system.scene_hotspots`).
3. **apartment size**: val apartments of 1-6 rooms, as ``houseditto run`` takes them: scene build,
   scan, map + verified hotspots.
4. **per-interaction cost against part size**: every movable part of val apartment 0, grasped as the
   oracle does: observe, pull, observe, estimate, against the part's size (its bounding-box diagonal
   in the closed scene, m).

Timings are of this machine under whatever else it runs: read the slopes, not the seconds.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_json

OBJECT_POINTS = (4_000, 8_000, 16_000, 32_000, 64_000)
SCENE_POINTS = (50_000, 100_000, 200_000, 500_000, 1_000_000)
ROOMS = (1, 2, 3, 4, 5, 6)


def _median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def _interaction(robot, joint, pull_m: float):
    """Observe, pull as the oracle grasps ``joint``'s part, observe: the :class:`Interaction` (or None
    when no grasp moved it) and the seconds of each step."""
    from houseditto.robot import Interaction
    from houseditto.sim.oracle import opening_grasps, part_front_normal
    from houseditto.sim.sensing import observe_object

    normal = part_front_normal(robot.world, joint)
    look = observe_object(robot.world, joint.part_centre, normal, robot.observe_cfg)
    for point, n, direction in opening_grasps(look, robot.world.joints.index(joint), joint)[:3]:
        robot.reset()
        t0 = time.perf_counter()
        before = robot.observe(point, n)
        t1 = time.perf_counter()
        pulled = robot.pull(point, n, direction, pull_m)
        t2 = time.perf_counter()
        after = robot.observe(point, n)
        t3 = time.perf_counter()
        if pulled.grasped and pulled.gripper_displacement_m > 0.05:
            return (Interaction(before, after, pulled.contact_before, pulled.contact_after),
                    {"observe_s": (t1 - t0) + (t3 - t2), "pull_s": t2 - t1})
    return None, {}


def _subsampled(interaction, n: int, rng):
    from houseditto.robot import Interaction, Observation
    from houseditto.types import PointCloud

    def sub(obs):
        c = obs.cloud
        pick = rng.choice(len(c), min(n, len(c)), replace=False)
        return Observation(PointCloud(c.xyz[pick], c.rgb[pick]), obs.eyes)

    return Interaction(sub(interaction.before), sub(interaction.after), interaction.contact_before,
                       interaction.contact_after)


def _part_size(world, joint) -> float:
    lo, hi = world.pb.getAABB(world.bodies[joint.object_index], joint.link_index, physicsClientId=world.cid)
    return float(np.linalg.norm(np.subtract(hi, lo)))


def points_per_object(cfg, estimator, repeats: int) -> list[dict]:
    from houseditto.assets.apartment import split_seed, write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.sim.robot import SimRobot

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(write_apartment(split_seed("val", 0), tmp))
        with SimRobot(scene, cfg.scan, replace(cfg.observe, voxel_m=0.004)) as robot:
            doors = sorted((j for j in robot.world.joints if not j.is_prismatic),
                           key=lambda j: -_part_size(robot.world, j))
            interaction = next(i for i, _ in (_interaction(robot, j, cfg.explore.pull_m) for j in doors) if i)
    rng = np.random.default_rng(0)
    for n in OBJECT_POINTS:
        sample = _subsampled(interaction, n, rng)
        s = _median_seconds(lambda sample=sample: estimator.estimate(sample, sample.contact_before), repeats)
        rows.append({"points": len(sample.before.cloud), "estimate_s": s})
        print(f"points per object {rows[-1]['points']:>7,}: estimate {s:.2f} s")
    return rows


def points_per_scene(cfg, affordance, verifier) -> list[dict]:
    from houseditto.assets.apartment import split_seed, write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.system import scene_hotspots
    from houseditto.sim.sensing import scan_scene
    from houseditto.sim.world import PyBulletWorld
    from houseditto.types import ScenePointCloud

    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(write_apartment(split_seed("val", 1), tmp, n_rooms=6))
        with PyBulletWorld(scene) as world:
            scan = scan_scene(world, replace(cfg.scan, voxel_m=0.008))
    rng, rows = np.random.default_rng(0), []
    for n in SCENE_POINTS:
        pick = rng.choice(len(scan), min(n, len(scan)), replace=False)
        sub = ScenePointCloud(scan.xyz[pick], scan.rgb[pick], None, scan.meta)
        t = time.perf_counter()
        scores = predict_affordance(affordance, sub, cfg.block)
        t1 = time.perf_counter()
        hotspots = scene_hotspots(sub, scores, cfg, verifier)
        t2 = time.perf_counter()
        rows.append({"points": len(sub), "affordance_map_s": t1 - t, "hotspots_s": t2 - t1,
                     "hotspots": len(hotspots)})
        print(f"points per scene {len(sub):>9,}: map {t1 - t:.1f} s, hotspots {t2 - t1:.1f} s")
    return rows


def apartment_size(cfg, affordance, verifier) -> list[dict]:
    from houseditto.assets.apartment import split_seed, write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.system import scene_hotspots
    from houseditto.sim.sensing import scan_scene
    from houseditto.sim.world import PyBulletWorld

    rows = []
    for rooms in ROOMS:
        with tempfile.TemporaryDirectory() as tmp:
            scene = load_scene(write_apartment(split_seed("val", 2), tmp, n_rooms=rooms))
            t0 = time.perf_counter()
            with PyBulletWorld(scene) as world:
                t1 = time.perf_counter()
                scan = scan_scene(world, cfg.scan)
                t2 = time.perf_counter()
                joints = len(world.joints)
            scores = predict_affordance(affordance, scan, cfg.block)
            scene_hotspots(scan, scores, cfg, verifier)
            t3 = time.perf_counter()
        rows.append({"rooms": rooms, "movable_parts": joints, "scan_points": len(scan), "build_s": t1 - t0,
                     "scan_s": t2 - t1, "map_and_hotspots_s": t3 - t2})
        print(f"{rooms} rooms ({joints} parts, {len(scan):,} points): build {t1 - t0:.1f} s, scan {t2 - t1:.1f} s, "
              f"map + hotspots {t3 - t2:.1f} s")
    return rows


def interaction_cost(cfg, estimator) -> list[dict]:
    from houseditto.assets.apartment import split_seed, write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.sim.robot import SimRobot

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        scene = load_scene(write_apartment(split_seed("val", 0), tmp))
        with SimRobot(scene, cfg.scan, cfg.observe) as robot:
            for joint in robot.world.joints:
                size = _part_size(robot.world, joint)
                interaction, steps = _interaction(robot, joint, cfg.explore.pull_m)
                if interaction is None:
                    continue
                t = time.perf_counter()
                estimator.estimate(interaction, interaction.contact_before)
                steps["estimate_s"] = time.perf_counter() - t
                rows.append({"part": joint.name, "joint_type": joint.joint_type, "size_m": size,
                             "points": len(interaction.before.cloud), **steps,
                             "total_s": sum(steps.values())})
                print(f"{joint.name:40s} {size:.2f} m {rows[-1]['points']:>6,} pts: {rows[-1]['total_s']:.2f} s")
    return rows


def plot(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 4, figsize=(18, 4))
    o = result["points_per_object"]
    ax[0].loglog([r["points"] for r in o], [r["estimate_s"] for r in o], "o-")
    ax[0].set(xlabel="points per cloud", ylabel="s", title="estimate (network + geometric stage)")
    s = result["points_per_scene"]
    for key, label in (("affordance_map_s", "affordance map"), ("hotspots_s", "NMS + verifier")):
        ax[1].loglog([r["points"] for r in s], [r[key] for r in s], "o-", label=label)
    ax[1].set(xlabel="points in the scan", ylabel="s", title="scene map")
    ax[1].legend()
    a = result["apartment_size"]
    for key, label in (("build_s", "scene build"), ("scan_s", "scan"), ("map_and_hotspots_s", "map + hotspots")):
        ax[2].plot([r["rooms"] for r in a], [r[key] for r in a], "o-", label=label)
    ax[2].set(xlabel="rooms", ylabel="s", title="apartment size")
    ax[2].legend()
    i = result["interaction_cost"]
    for jt, marker in (("revolute", "o"), ("prismatic", "s")):
        rows = [r for r in i if r["joint_type"] == jt]
        ax[3].plot([r["size_m"] for r in rows], [r["total_s"] for r in rows], marker, label=jt)
    ax[3].set(xlabel="part size (bounding-box diagonal, m)", ylabel="s",
              title="one interaction (2 observes, pull, estimate)")
    ax[3].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    import torch

    from houseditto.pipeline.system import SystemConfig, load_affordance, load_estimator, load_verifier

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed/scaling")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each estimate (median)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = SystemConfig()
    estimator, affordance, verifier = load_estimator(cfg), load_affordance(cfg.affordance_weights), load_verifier(cfg)
    result = {"commit": git_commit(), "points_per_object": points_per_object(cfg, estimator, args.repeats),
              "interaction_cost": interaction_cost(cfg, estimator),
              "apartment_size": apartment_size(cfg, affordance, verifier),
              "points_per_scene": points_per_scene(cfg, affordance, verifier)}
    atomic_write_json(out / "scaling.json", result)
    plot(result, out / "scaling.png")
    print(f"wrote {out / 'scaling.json'} and {out / 'scaling.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
