"""Why parts are missed: every true movable part of each scene traced through the loop.

    python benchmarks/miss_analysis.py --scenes-dir VALSET --out results/generalisation/miss_analysis

The shipped system (``houseditto run``'s loop, :class:`SystemConfig` defaults) runs on every scene
folder; beside it, simulator truth labels each candidate (the scan point a hotspot or coverage grasp
lies on) and each pull (the joints it moved past the Table I thresholds: 5 cm, 15°). Per true part
the record keeps: its scan points; hotspots and coverage grasps on it; tries on it (each phase);
tries, on it or elsewhere, whose pulls moved it; and whether the loop found it. Each missed part
gets the first stage that lost it:

* ``few points``: no hotspot and no coverage grasp on it, and fewer than ``--min-points`` scan points;
* ``no candidate``: no hotspot and no coverage grasp on it, though it has the points;
* ``not tried``: candidates on it, none tried (the loop stopped or skipped them);
* ``tried, never moved``: tried, but no pull anywhere moved it past the thresholds;
* ``moved, not found``: a pull moved it, the loop did not report it (estimate, merge or match).

Per scene one JSON under ``OUT/scenes/`` (resumable); the table pools the reasons over scenes.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from houseditto.eval.recording import RecordingRobot
from houseditto.io_utils import atomic_write_json, atomic_write_text

REASONS = ("few points", "no candidate", "not tried", "tried, never moved", "moved, not found")


class _TracingRobot(RecordingRobot):
    """The benchmark's recording robot (per try, ended by ``reset``: every pull's joint truth), also
    keeping each pull's grasp point."""

    def pull(self, point, normal, direction, distance_m):
        self.episodes[-1].setdefault("points", []).append(np.asarray(point, np.float64))
        return super().pull(point, normal, direction, distance_m)


def analyse_scene(scene_dir: str) -> dict:
    """The per-part trace of one scene (module docstring)."""
    import torch
    from scipy.spatial import cKDTree

    from houseditto.assets.scene_spec import load_scene
    from houseditto.eval.recording import thresholds
    from houseditto.eval.scene_match import evaluate_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.loop import explore_hotspots
    from houseditto.pipeline.system import (
        SystemConfig,
        load_affordance,
        load_estimator,
        load_verifier,
        scene_explore,
        scene_hotspots,
        scene_ranker,
        scene_regions,
        scene_tiles,
    )
    from houseditto.sim.robot import SimRobot

    torch.set_num_threads(1)
    cfg = SystemConfig()
    scene = load_scene(Path(scene_dir) / "scene.json")
    with SimRobot(scene, cfg.scan, cfg.observe, seed=cfg.seed) as sim:
        scan = sim.scan(False)
        verifier = load_verifier(cfg)
        scores = predict_affordance(load_affordance(cfg.affordance_weights), scan, cfg.block)
        hotspots = scene_hotspots(scan, scores, cfg, verifier)
        ranker = scene_ranker(scan, cfg, verifier)
        regions = scene_regions(scan, cfg)
        tiles = scene_tiles(scan, scores, cfg, verifier, ranker, regions) or []
        robot = _TracingRobot(sim)
        parts, log = explore_hotspots(robot, hotspots, load_estimator(cfg), scene_explore(scan, cfg), False, tiles,
                                      ranker, regions)
        joints = sim.world.joints
    tries = [{"point": e["points"][0], "moved": np.max([np.abs(d) for _, d in e["pulls"]], axis=0)}
             for e in robot.episodes if e["pulls"]]
    label = scan.truth.part_index
    tree = cKDTree(scan.xyz)

    def labels_at(points) -> list[int]:
        return [int(v) for v in label[tree.query(np.reshape(points, (-1, 3)))[1]]] if len(points) else []

    on_part = labels_at([t["point"] for t in tries])
    n_hot = len(tries) - log.coverage_tried
    found = set(evaluate_scene(parts, scan.xyz, scan.truth)["found"])
    thresh = thresholds(joints)
    grasp_labels = labels_at([g.point for t in tiles for g in t.grasps])
    hotspot_labels = labels_at([h.point for h in hotspots])
    rows = []
    for j, joint in enumerate(joints):
        tried_here = [k for k, p in enumerate(on_part) if p == j]
        moved_by = [k for k, t in enumerate(tries) if t["moved"][j] > thresh[j]]
        row = {"name": joint.name, "joint_type": joint.joint_type, "category": joint.category,
               "scan_points": int((label == j).sum()),
               "hotspots": hotspot_labels.count(j),
               "coverage_grasps": grasp_labels.count(j),
               "tried_hotspot_phase": sum(k < n_hot for k in tried_here),
               "tried_coverage_phase": sum(k >= n_hot for k in tried_here),
               "moved_by_tries": len(moved_by), "found": j in found}
        rows.append(row)
    return {"scene": Path(scene_dir).name, "scan_points": len(scan), "movable_fraction": float((label >= 0).mean()),
            "tries": len(tries), "coverage_tries": log.coverage_tried, "stop_reason": str(log.stop_reason),
            "tries_on_static": sum(p < 0 for p in on_part), "parts": rows}


def _reason(row: dict, min_points: int) -> str:
    if row["moved_by_tries"]:
        return REASONS[4]
    if row["tried_hotspot_phase"] + row["tried_coverage_phase"]:
        return REASONS[3]
    if row["hotspots"] + row["coverage_grasps"]:
        return REASONS[2]
    return REASONS[0] if row["scan_points"] < min_points else REASONS[1]


def report(out: Path, min_points: int) -> str:
    records = [json.loads(p.read_text()) for p in sorted((out / "scenes").glob("*.json"))]
    parts = [p | {"scene": r["scene"], "reason": None if p["found"] else _reason(p, min_points)}
             for r in records for p in r["parts"]]
    missed = [p for p in parts if not p["found"]]
    count = Counter(p["reason"] for p in missed)
    lines = [f"{len(records)} scenes, {len(parts)} true parts, {len(parts) - len(missed)} found, {len(missed)} missed",
             "", "| first stage that lost it | parts | prismatic | revolute |", "|---|---|---|---|"]
    for reason in REASONS:
        sel = [p for p in missed if p["reason"] == reason]
        lines.append(f"| {reason} | {len(sel)} | {sum(p['joint_type'] == 'prismatic' for p in sel)} | "
                     f"{sum(p['joint_type'] == 'revolute' for p in sel)} |")
    lines += ["", "| scene | part | type | category | scan points | hotspots | coverage grasps | tried (hotspot / "
              "coverage phase) | tries that moved it | reason |", "|---|---|---|---|---|---|---|---|---|---|"]
    for p in missed:
        lines.append(f"| {p['scene']} | {p['name']} | {p['joint_type']} | {p['category']} | {p['scan_points']} | "
                     f"{p['hotspots']} | {p['coverage_grasps']} | {p['tried_hotspot_phase']} / "
                     f"{p['tried_coverage_phase']} | {p['moved_by_tries']} | {p['reason']} |")
    text = "\n".join(lines) + "\n"
    atomic_write_text(out / "miss_analysis.md", text)
    atomic_write_json(out / "miss_analysis.json", {"reasons": {r: count.get(r, 0) for r in REASONS},
                                                    "missed": missed, "scenes": len(records), "parts": len(parts)})
    return text


def _job(args: tuple[str, str]) -> str:
    scene, out_file = args
    record = analyse_scene(scene)
    atomic_write_json(out_file, record)
    found = sum(p["found"] for p in record["parts"])
    return f"{record['scene']}: {found}/{len(record['parts'])} found, {record['tries']} tries"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes-dir", required=True, help="a folder of scene folders (each with scene.json)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--scenes", default="", help="comma-separated scene folder names (default: all)")
    ap.add_argument("--min-points", type=int, default=200, help="'few points' below this many scan points")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    root, out = Path(args.scenes_dir), Path(args.out)
    scenes = sorted(p.parent for p in root.glob("*/scene.json"))
    if args.scenes:
        scenes = [s for s in scenes if s.name in args.scenes.split(",")]
    if not scenes:
        print(f"{root}: no scene folders", file=sys.stderr)
        return 2
    jobs = [(str(s), str(out / "scenes" / f"{s.name}.json")) for s in scenes
            if not (out / "scenes" / f"{s.name}.json").exists()]
    from tqdm import tqdm

    from houseditto.workers import worker_pool

    with worker_pool(args.workers) as pool:
        for line in tqdm(pool.map(_job, jobs), total=len(jobs), desc="miss analysis", unit="scene"):
            tqdm.write(line)
    print(report(out, args.min_points))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
