"""Articulation on held-out val interactions at full resolution: every variant, with and without the
geometric stage, and the classical geometric fit (the issue's Table II numbers).

    python benchmarks/articulation_eval.py --scenes 10 --out results/articulation_eval.json

For every val apartment (seeds never trained on) and each of its movable parts (up to ``--parts``):
observe the part, pull it open from a ground-truth grasp as the data collection does (0.3 m), observe
again — the *explore* interaction — then from that state a *refinement* pull (the mobile point
farthest from the axis, along ``u × r``, 5–40 cm, sometimes closing) and observe again. Clouds are
the full 1 cm observation clouds the system sees (not the 4096-point training subsamples), with the
positions of the cameras they were fused from, as the robot knows them. Each interaction is
estimated by every method; metrics (:mod:`houseditto.eval.metrics`): mobile IoU over both clouds,
axis angle error (deg), revolute position error at the part and line to line (m), state error
(deg / m), type accuracy, and seconds per interaction. A second table: the full model's
training-step time and accuracy (network alone) at 1024 / 2048 / 4096 input points.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import split_seed, write_apartment
from houseditto.assets.scene_spec import load_scene
from houseditto.data.exploration import CollectConfig, interaction_sample, refinement_sample
from houseditto.eval.metrics import joint_errors, summarise
from houseditto.io_utils import atomic_write_json
from houseditto.models.articulation import ArticulationNet
from houseditto.pipeline.articulation import ArticulationEstimator
from houseditto.pipeline.geometric import GeometryConfig, geometric_only
from houseditto.robot import Interaction
from houseditto.sim.gripper import FloatingBallGripper
from houseditto.sim.oracle import opening_grasps, part_front_normal
from houseditto.sim.sensing import observe_object
from houseditto.sim.world import PyBulletWorld
from houseditto.weights import packaged

VARIANTS = ("full", "no-heatmap", "screwnet")


def interactions(scenes: int, parts_per_scene: int, seed: int = 0):
    """Yield full-resolution explore + refinement samples (dicts, world frame) on val scenes."""
    cfg = replace(CollectConfig(), max_points=10**8)
    for i in range(scenes):
        rng = np.random.default_rng([seed, i])
        with tempfile.TemporaryDirectory() as tmp, \
                PyBulletWorld(load_scene(write_apartment(split_seed("val", i), tmp))) as world:
            gripper, start = FloatingBallGripper(world), world.save_state()
            order = rng.permutation(len(world.joints))[:parts_per_scene]
            for p in order:
                world.restore_state(start)
                joint = world.joints[p]
                look = observe_object(world, joint.part_centre, part_front_normal(world, joint), cfg.observe)
                for point, normal, direction in opening_grasps(look, int(p), joint)[:3]:
                    s = interaction_sample(world, gripper, int(p), point, normal, direction, cfg.pull_m, cfg,
                                           "explore", rng)
                    if s is not None and abs(s["state"]) > (0.05 if joint.is_prismatic else np.deg2rad(10)):
                        yield s
                        r = refinement_sample(world, gripper, int(p), s, cfg, rng)
                        if r is not None and abs(r["state"]) > (0.03 if joint.is_prismatic else np.deg2rad(5)):
                            yield r
                        break
                    world.restore_state(start)
            world.restore_state(start)


def score(est, s) -> dict:
    mb, ma = s["before_mobile"], s["after_mobile"]
    centre = s["before_xyz"][mb].mean(axis=0) if mb.any() else s["centre"]
    row = joint_errors(est, s["joint_type"], s["axis"], s["pivot"], s["state"], centre, mb, ma)
    row["category"], row["kind"] = s["category"], s["kind"]
    return row


def methods(model_paths: dict) -> dict:
    out = {}
    for v, path in model_paths.items():
        model = ArticulationNet.from_checkpoint(path)
        out[f"{v} (network)"] = ArticulationEstimator(model, 1024, geometry=None)
        out[f"{v} + geometry"] = ArticulationEstimator(model, 1024, GeometryConfig())
    return out


def estimate(method, s):
    eyes = (s["before_eyes"], s["after_eyes"])
    if method == "classical":
        return geometric_only(s["before_xyz"], s["after_xyz"], s["contact_before"], s["contact_after"], eyes=eyes)
    interaction = Interaction.of_arrays(s["before_xyz"], s["before_rgb"], s["after_xyz"], s["after_rgb"],
                                        s["contact_before"], s["contact_after"], eyes)
    return method.estimate(interaction, s["centre"])


COLUMNS = [("n", "n", "{:d}"), ("iou", "IoU", "{:.3f}"), ("prismatic_axis_deg_mean", "pri axis°", "{:.2f}"),
           ("revolute_axis_deg_mean", "rev axis°", "{:.2f}"), ("revolute_axis_deg_median", "rev axis° med", "{:.2f}"),
           ("revolute_pos_part_m_mean", "rev pos@part m", "{:.3f}"), ("revolute_pos_line_m_mean", "rev pos line m",
                                                                     "{:.3f}"),
           ("revolute_state_err_mean", "rev state°", "{:.2f}"), ("prismatic_state_err_mean", "pri state m", "{:.3f}"),
           ("type_acc", "type acc", "{:.3f}"), ("geometry_won", "geo won", "{:.2f}"), ("seconds", "s/interaction",
                                                                                     "{:.2f}")]


def table(rows: dict) -> str:
    head = f"{'method':26s}" + "".join(f"{c[1]:>15s}" for c in COLUMNS)
    lines = [head]
    for name, r in rows.items():
        cells = []
        for key, _, fmt in COLUMNS:
            v = r.get(key)
            cells.append(f"{fmt.format(v):>15s}" if v is not None and v == v else f"{'—':>15s}")
        lines.append(f"{name:26s}" + "".join(cells))
    return "\n".join(lines)


def point_tradeoff(path, samples) -> list[dict]:
    """Training-step time (batch 8, one thread) and network-only accuracy at 1024/2048/4096 points."""
    import torch

    from houseditto.models.articulation import articulation_loss

    torch.set_num_threads(1)
    model = ArticulationNet.from_checkpoint(path)
    out = []
    for n in (1024, 2048, 4096):
        est = ArticulationEstimator(model, n, geometry=None)
        summ = summarise([score(estimate(est, s), s) for s in samples])
        b = 8
        x = torch.randn(b, n, 6)
        c = torch.randn(b, 3)
        batch = {"before": x, "after": x, "before_mobile": torch.zeros(b, n), "after_mobile": torch.zeros(b, n),
                 "joint_type": torch.ones(b, dtype=torch.long), "axis": torch.tensor([[0.0, 0.0, 1.0]] * b),
                 "pivot": torch.zeros(b, 3), "state": torch.ones(b), "contact_before": c, "contact_after": c}
        model.train()
        t = time.perf_counter()
        for _ in range(3):
            loss, _ = articulation_loss(model(x, x, c, c), batch, model.cfg.variant)
            loss.backward()
        step = (time.perf_counter() - t) / 3
        model.eval()
        out.append({"points": n, "train_step_s_batch8": step, "epoch_min_2619_samples": step * 2619 / 8 / 60,
                    **{k: summ.get(k) for k in ("iou", "revolute_axis_deg_mean", "prismatic_axis_deg_mean")}})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=10, help="val apartments 0..N-1")
    ap.add_argument("--parts", type=int, default=6, help="parts per apartment")
    for v in VARIANTS:
        ap.add_argument(f"--{v}", default=packaged(f"articulation_{v}.pt"), help=f"{v} weights")
    ap.add_argument("--out", default="results/articulation_eval.json")
    args = ap.parse_args()
    given = {v: getattr(args, v.replace("-", "_")) for v in VARIANTS}
    paths = {v: p for v, p in given.items() if Path(p).exists()}
    ms = methods(paths)
    ms["classical geometric fit"] = "classical"
    rows = {name: [] for name in ms}
    seconds = {name: [] for name in ms}
    samples = []
    for s in interactions(args.scenes, args.parts):
        samples.append(s)
        for name, m in ms.items():
            t = time.perf_counter()
            est = estimate(m, s)
            seconds[name].append(time.perf_counter() - t)
            rows[name].append(score(est, s))
        print(f"interaction {len(samples)}: {s['category']} {s['joint_type']} ({s['kind']})", flush=True)
    summary = {}
    for name in ms:
        summ = summarise(rows[name])
        summ["geometry_won"] = float(np.mean([r["source"] == "geometry" for r in rows[name]]))
        summ["seconds"] = float(np.mean(seconds[name]))
        summary[name] = summ
    print()
    print(table(summary))
    tradeoff = point_tradeoff(paths["full"], samples[:40]) if "full" in paths else []
    if tradeoff:
        print(f"\n{'points':>8s}{'train step s (b=8)':>20s}{'epoch min':>11s}{'IoU':>8s}{'rev axis°':>11s}"
              f"{'pri axis°':>11s}")
        for t in tradeoff:
            print(f"{t['points']:8d}{t['train_step_s_batch8']:20.2f}{t['epoch_min_2619_samples']:11.1f}"
                  f"{t['iou']:8.3f}{t['revolute_axis_deg_mean'] or np.nan:11.2f}"
                  f"{t['prismatic_axis_deg_mean'] or np.nan:11.2f}")
    per_category = {}
    best = "full + geometry" if "full + geometry" in rows else next(iter(rows))
    for cat in sorted({r["category"] for r in rows[best]}):
        per_category[cat] = summarise([r for r in rows[best] if r["category"] == cat])
    atomic_write_json(args.out, {"val_scenes": args.scenes, "interactions": len(samples), "machine": platform.machine(),
                                 "methods": summary, "point_tradeoff": tradeoff,
                                 "per_category_full_geometry": per_category})
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
