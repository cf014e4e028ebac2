"""``houseditto eval``: the paper's Tables I and II on held-out scenes, with every baseline.

Per scene (resumable: one JSON per scene under ``OUT/scenes/``):

* **Ours** — the full system (:func:`houseditto.pipeline.loop.explore_hotspots`) on the scan, the
  robot and the estimator wrapped so that every pull's simulator truth and every estimate's inputs
  are recorded (the system itself never sees truth).
* **Table I** (interaction): precision = fraction of an affordance model's first N NMS hotspots (ours:
  those the verifier's second look kept, as the system tries them) whose
  pulls (three directions, from the scanned state) moved a part (truth: > 15° / 5 cm), N = the number
  of hotspots ours tried — the same N for ours and the *annotation-style* baseline (ours' own loop
  skips hotspots on parts it has found, so its hit rate, also recorded, is lower by design);
  coverage = fraction of the scene's movable parts opened — prismatic > 5 cm, revolute > 15° and
  > 30° — by ours' exploration pulls alone (*ours w/o refinement*), including refinement (*ours*),
  or by the baseline's hotspot pulls.
* **Table II** (articulation), on every exploration interaction of ours (the same clouds for every
  method): ScrewNet-style, w/o heatmaps and ours w/o refinement (each network + geometric stage),
  and the classical geometric fit alone; *ours* = the refined part estimates, matched to the true
  parts (:mod:`houseditto.eval.scene_match`), IoU over every interaction ours made (exploration and
  refinement rounds: each round's segmentation on its own clouds).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.conventions import MOVED_PRISMATIC_M, MOVED_REVOLUTE_RAD
from houseditto.eval.metrics import joint_errors
from houseditto.eval.tables import benchmark_markdown, tables
from houseditto.io_utils import atomic_write_json
from houseditto.pipeline.system import SystemConfig
from houseditto.weights import packaged


@dataclass(frozen=True)
class BenchmarkConfig:
    """The benchmark's system and the weights of its baselines and ablations."""

    system: SystemConfig = field(default_factory=SystemConfig)
    """The system under test ("ours"), run on every scene."""
    annotation_weights: str = packaged("affordance_annotation.pt")
    """Affordance weights trained on annotation labels (the 3D AffordanceNet-style baseline)."""
    screwnet_weights: str = packaged("articulation_screwnet.pt")
    """Articulation weights of the ScrewNet-style baseline."""
    no_heatmap_weights: str = packaged("articulation_no-heatmap.pt")
    """Articulation weights of the w/o-heatmaps ablation."""


class RecordingRobot:
    """A :class:`~houseditto.sim.robot.SimRobot` that records, per tried hotspot (an *episode*,
    ended by :meth:`reset`), every pull's joint truth and every observation; and an ``estimate``
    hook for the estimator, so each estimate is stored with the clouds (and truth) it came from."""

    def __init__(self, robot):
        self.robot, self.episodes = robot, [self._episode()]

    @staticmethod
    def _episode() -> dict:
        return {"pulls": [], "estimates": []}

    def observe(self, centre, normal):
        return self.robot.observe(centre, normal)

    def pull(self, point, normal, direction, distance_m):
        q0 = self.robot.world.joint_positions()
        obs = self.robot.pull(point, normal, direction, distance_m)
        self.episodes[-1]["pulls"].append((q0, self.robot.world.joint_positions() - q0))
        return obs

    def reset(self):
        self.robot.reset()
        self.episodes.append(self._episode())

    def wrap(self, estimator):
        robot = self

        class _Recording:
            def estimate(self, interaction, centre):
                est = estimator.estimate(interaction, centre)
                ep = robot.episodes[-1]
                ep["estimates"].append({"interaction": interaction, "centre": centre, "estimate": est,
                                        "pull": ep["pulls"][-1], "pulls_so_far": len(ep["pulls"])})
                return est

        return _Recording()


def _thresholds(joints) -> np.ndarray:
    return np.array([MOVED_PRISMATIC_M if j.is_prismatic else MOVED_REVOLUTE_RAD for j in joints])


def _truth_of(record, joints) -> dict | None:
    """The part an interaction moved most (relative to the thresholds) and its joint, or None."""
    _, delta = record["pull"]
    if not len(joints):
        return None
    ratio = np.abs(delta) / _thresholds(joints)
    p = int(np.argmax(ratio))
    return None if ratio[p] < 0.2 else {"part": p, "joint": joints[p], "state": float(delta[p])}


def score_interaction(est, truth, before, after) -> dict:
    j = truth["joint"]
    mb, ma = before.truth.part_index == truth["part"], after.truth.part_index == truth["part"]
    centre = before.xyz[mb].mean(axis=0) if mb.any() else j.part_centre
    row = joint_errors(est, j.joint_type, j.axis, j.pivot, truth["state"], centre, mb, ma)
    row["category"] = j.category
    return row


def model_hotspots(scan, weights: str, cfg: BenchmarkConfig, verifier=None) -> list:
    """An affordance model's NMS hotspots on ``scan`` (with ``verifier``: those its second look keeps)."""
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.system import load_affordance, scene_hotspots

    scores = predict_affordance(load_affordance(weights), scan, cfg.system.block)
    return scene_hotspots(scan, scores, cfg.system, verifier)


def hotspot_pulls(robot, hotspots, cfg: BenchmarkConfig, n_tries: int) -> dict:
    """Tried hotspots, hits and per-joint openings of the first ``n_tries`` ``hotspots``, each pulled
    from the scanned state in the three directions (no skipping, no refinement): the affordance
    model's hotspot precision, comparable between models."""
    from houseditto.sim.judge import pull_each_way

    joints, ex = robot.world.joints, cfg.system.explore
    best, hits = np.zeros(len(joints)), 0
    robot.reset()
    q_scan = robot.world.joint_positions()

    def moved(_res) -> bool:
        """Whether the pull just made moved a part past the thresholds; every opening is kept."""
        nonlocal best
        opened = np.abs(robot.world.joint_positions() - q_scan)
        best = np.maximum(best, opened)
        return bool((opened > _thresholds(joints)).any())

    for h in hotspots[:n_tries]:
        pulls = pull_each_way(robot.world, robot.gripper, robot.scanned_state, h.point, h.normal, ex.directions,
                              ex.pull_m, stop_when=moved)
        hits += pulls[-1].observed.grasped and moved(pulls[-1])
    robot.reset()
    return {"tried": min(n_tries, len(hotspots)), "hits": hits, "opening": best.tolist()}


def evaluate_scene(scene_path, cfg: BenchmarkConfig) -> dict:
    """Everything the tables need from one scene (see module docstring)."""
    from houseditto.assets.scene_spec import load_scene
    from houseditto.eval.scene_match import evaluate_scene as match_scene
    from houseditto.pipeline.geometric import geometric_only
    from houseditto.pipeline.loop import explore_hotspots
    from houseditto.pipeline.system import load_estimator, load_verifier
    from houseditto.sim.robot import SimRobot

    s = cfg.system
    t0 = time.perf_counter()
    scene = load_scene(scene_path)
    with SimRobot(scene, s.scan, s.observe, seed=s.seed) as sim:
        scan = sim.scan()
        joints, q_scan = sim.world.joints, sim.world.joint_positions()
        hotspots = model_hotspots(scan, s.affordance_weights, cfg, load_verifier(s))
        robot = RecordingRobot(sim)
        ours = load_estimator(s)
        parts, log = explore_hotspots(robot, hotspots, robot.wrap(ours), s.explore)
        episodes = [e for e in robot.episodes if e["pulls"]]
        thresh = _thresholds(joints)
        open_explore, open_all, hits = np.zeros(len(joints)), np.zeros(len(joints)), 0
        for e in episodes:
            n_explore = e["estimates"][0]["pulls_so_far"] if e["estimates"] else len(e["pulls"])
            for i, (q0, delta) in enumerate(e["pulls"]):
                reached = np.abs(q0 + delta - q_scan)
                open_all = np.maximum(open_all, reached)
                if i < n_explore:
                    open_explore = np.maximum(open_explore, reached)
            hits += any((np.abs(d) > thresh).any() for _, d in e["pulls"][:n_explore])
        n = max(log.tried, 1)
        annotation = hotspot_pulls(sim, model_hotspots(scan, cfg.annotation_weights, cfg), cfg, n)
        own = hotspot_pulls(sim, hotspots, cfg, n)
        methods = {"ScrewNet-style": load_estimator(s, cfg.screwnet_weights, geometry=True),
                   "ours w/o heatmaps": load_estimator(s, cfg.no_heatmap_weights, geometry=True)}
        rows: dict[str, list] = {k: [] for k in (*methods, "ours w/o refinement", "classical geometric fit",
                                                 "ours, every round")}
        for e in episodes:
            for k, rec in enumerate(e["estimates"]):
                truth = _truth_of(rec, joints)
                if truth is None:
                    continue
                seen = rec["interaction"]
                before, after = seen.before.cloud, seen.after.cloud
                scored = score_interaction(rec["estimate"], truth, before, after)
                rows["ours, every round"].append(scored)
                if k > 0:
                    continue
                rows["ours w/o refinement"].append(scored)
                for name, m in methods.items():
                    rows[name].append(score_interaction(m.estimate(seen, rec["centre"]), truth, before, after))
                rows["classical geometric fit"].append(score_interaction(
                    geometric_only(before.xyz, after.xyz, seen.contact_before, seen.contact_after, eyes=seen.eyes),
                    truth, before, after))
        match = match_scene(parts, scan.xyz, scan.truth)
    return {"scene": scene.name,
            "parts": [{"name": j.name, "joint_type": j.joint_type, "category": j.category} for j in joints],
            "ours": {"tried": own["tried"], "hits": own["hits"], "loop_tried": log.tried, "loop_hits": hits,
                     "open_explore": open_explore.tolist(),
                     "open_all": open_all.tolist(), "match": {k: v for k, v in match.items() if k != "matches"}},
            "annotation": annotation, "table2": rows, "seconds": time.perf_counter() - t0}


def config_digest(cfg: BenchmarkConfig) -> str:
    """SHA-256 of the benchmark config and of every weight file it names: a per-scene result is
    reused on resume only when this matches (new weights or settings recompute the scene)."""
    import hashlib
    from dataclasses import asdict

    from houseditto.weights import sha256_of

    text = json.dumps(asdict(cfg), sort_keys=True, default=str)
    files = sorted({v for v in _strings(asdict(cfg)) if v.endswith(".pt") and Path(v).is_file()})
    return hashlib.sha256((text + "".join(sha256_of(p) for p in files)).encode()).hexdigest()


def _strings(d):
    for v in d.values() if isinstance(d, dict) else d:
        if isinstance(v, str):
            yield v
        elif isinstance(v, dict | list | tuple):
            yield from _strings(v)


def _evaluate_to(path, f, cfg: BenchmarkConfig, digest: str, one_thread: bool) -> dict:
    """One scene evaluated and written to ``f`` (atomically, stamped with the config ``digest``); a
    worker process computes with ``one_thread`` so that workers do not oversubscribe the cores."""
    import torch

    if one_thread:
        torch.set_num_threads(1)
    r = {**evaluate_scene(path, cfg), "config_digest": digest}
    atomic_write_json(f, r)
    return r


def run_benchmark(scene_paths: list, out_dir: str | Path, cfg: BenchmarkConfig = BenchmarkConfig(),
                  command: str = "", progress: bool = True, workers: int = 1) -> dict:
    """Evaluate every scene (resumable: ``out_dir/benchmark_scenes/NNN.json``, keyed by the scene's
    name and :func:`config_digest`; ``workers`` scenes at a time in separate processes), write ``benchmark.json`` and
    ``benchmark.md`` in ``out_dir``; returns the tables."""
    import platform
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    from tqdm import tqdm

    from houseditto.assets.scene_spec import load_scene
    from houseditto.io_utils import atomic_write_text

    out = Path(out_dir)
    (out / "benchmark_scenes").mkdir(parents=True, exist_ok=True)
    results: dict[int, dict] = {}
    todo = []
    t0 = time.perf_counter()
    digest = config_digest(cfg)
    for i, path in enumerate(scene_paths):
        f = out / "benchmark_scenes" / f"{i:03d}.json"
        done = json.loads(f.read_text()) if f.exists() else {}
        if done.get("scene") == load_scene(path).name and done.get("config_digest") == digest:
            results[i] = done
        else:
            todo.append((i, path, f))
    bar = tqdm(total=len(scene_paths), initial=len(results), desc="eval", unit="scene", disable=not progress)
    if workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(min(workers, len(todo)), mp_context=get_context("spawn")) as pool:
            jobs = {pool.submit(_evaluate_to, path, f, cfg, digest, True): i for i, path, f in todo}
            for job in as_completed(jobs):
                results[jobs[job]] = job.result()
                bar.update()
    else:
        for i, path, f in todo:
            results[i] = _evaluate_to(path, f, cfg, digest, False)
            bar.update()
    bar.close()
    ordered = [results[i] for i in sorted(results)]
    t = tables(ordered)
    meta = {"scenes": len(ordered), "source": command or "scene list", "machine": platform.machine(),
            "minutes": (time.perf_counter() - t0) / 60.0, "workers": workers,
            "scene_minutes": sum(r["seconds"] for r in ordered) / 60.0, "command": command}
    previous = out / "benchmark.json"
    if not todo and previous.exists():  # nothing new computed: keep the wall clock of the run that did it
        old = json.loads(previous.read_text()).get("meta", {})
        meta.update({k: old[k] for k in ("minutes", "workers") if k in old})
    atomic_write_json(out / "benchmark.json", {**t, "meta": meta})
    atomic_write_text(out / "benchmark.md", benchmark_markdown(t, meta))
    return t
