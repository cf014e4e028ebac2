"""``houseditto eval``: the paper's Tables I and II on a split's scenes, with every baseline.

Per scene (resumable: one JSON per scene under ``OUT/benchmark_scenes/``, stamped with the config
digest and provenance, :mod:`houseditto.eval.provenance`):

* **Ours** — the full system (:func:`houseditto.pipeline.loop.explore_hotspots` over the verified
  hotspots of the self-supervised affordance map) on the scan, the robot and the estimator wrapped so
  that every pull's simulator truth and every estimate's inputs are recorded (the system itself never
  sees truth; :mod:`houseditto.eval.recording`).
* **The annotation-style map through the same loop** — the affordance net trained on annotation labels
  (the 3D AffordanceNet-style baseline), its NMS hotspots given to ours' loop (spread order, skipping,
  refinement, ours' articulation estimator) once with the verifier off and once with it on: the
  coverage difference is the difference between the maps, not between policies. With exact sensing a
  hotspot an earlier loop tried is answered from that try, not tried again
  (:class:`~houseditto.eval.recording.SharedTries`: the same outcome, bit for bit).
* **Precision at N** of each loop's hotspot list: its first ``precision_top_n`` hotspots per scene,
  pulled from the scanned state (:func:`~houseditto.eval.recording.hotspot_pulls`).
* **Table II**, on every exploration interaction of ours (the same clouds for every method):
  ScrewNet-style, w/o heatmaps and ours w/o refinement (each network + geometric stage), and the
  classical geometric fit alone; ours' every round, and its refined parts matched to the true parts
  (:mod:`houseditto.eval.scene_match`).

Definitions of every reported number: :mod:`houseditto.eval.tables`. The aggregate
(``OUT/benchmark.json``, ``OUT/benchmark.md``) is rebuilt from the per-scene files alone
(:mod:`houseditto.eval.report`).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.errors import HousedittoError
from houseditto.eval.executors import ExecutorConfig, run_jobs
from houseditto.eval.provenance import RESULT_FORMAT, provenance
from houseditto.eval.recording import (
    RecordingRobot,
    SharedTries,
    hotspot_pulls,
    loop_openings,
    score_interaction,
    truth_of,
)
from houseditto.eval.report import SCENES_DIR, write_report
from houseditto.io_utils import atomic_write_json
from houseditto.pipeline.geometric import FitMemo
from houseditto.pipeline.system import SystemConfig
from houseditto.weights import packaged

OURS, ANNOTATION, ANNOTATION_VERIFIED = "ours", "annotation-style", "annotation-style + verifier"
"""The loops run on every scene (keys of a per-scene result's ``loops`` and ``precision_at_n.lists``)."""


@dataclass(frozen=True)
class BenchmarkConfig:
    """The benchmark's system, the weights of its baselines and ablations, and its one count."""

    system: SystemConfig = field(default_factory=SystemConfig)
    """The system under test ("ours"), run on every scene."""
    annotation_weights: str = packaged("affordance_annotation.pt")
    """Affordance weights trained on annotation labels (the 3D AffordanceNet-style baseline)."""
    baseline_verifier_weights: str = packaged("verifier.pt")
    """The verifier of the baseline's verifier-on loop (the shipped one, whatever ``system`` uses; '' for
    none, which makes that loop the verifier-off one)."""
    screwnet_weights: str = packaged("articulation_screwnet.pt")
    """Articulation weights of the ScrewNet-style baseline."""
    no_heatmap_weights: str = packaged("articulation_no-heatmap.pt")
    """Articulation weights of the w/o-heatmaps ablation."""
    baselines: bool = True
    """Run the annotation-style map's two loops too (off: ours alone, about a third of the time; Table I
    then has ours' rows only)."""
    precision_top_n: int = 50
    """N of Table I's precision at N: the first N hotspots per scene of every method's list (paper-style
    top-N, the same for every method and independent of how far ours' loop went)."""


def _hotspots(scan, weights: str, cfg: BenchmarkConfig, verifiers: dict) -> tuple[dict, np.ndarray]:
    """An affordance model's hotspots on ``scan`` for each verifier in ``verifiers`` (name → model or
    None), and its map (N,)."""
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.system import load_affordance, scene_hotspots

    scores = predict_affordance(load_affordance(weights), scan, cfg.system.block)
    return {name: scene_hotspots(scan, scores, cfg.system, v) for name, v in verifiers.items()}, scores


def _run_loop(sim, hotspots, scores, cfg: BenchmarkConfig, scan, q_scan, verifier, regions, fits=None,
              tries: SharedTries | None = None) -> tuple[dict, list]:
    """Ours' loop over ``hotspots`` (then the coverage tiles of the map ``scores``) with a fresh
    estimator, the tiles scored and the test-time re-ranking done by ``verifier`` (None: the map's
    order, no re-ranking): its counts, openings and part matches, and the recorded episodes (tried
    hotspots that pulled). ``regions``: the scan's planar regions
    (:func:`~houseditto.pipeline.system.scene_regions`, a function of the scan alone: computed once
    for the scene's loops; 9 s of val apartment 0's scan). ``fits``: the scene's
    :class:`~houseditto.pipeline.geometric.FitMemo`, when Table II will estimate these episodes again;
    ``tries``: the scene's tries shared by its loops (None: every hotspot is tried)."""
    from houseditto.eval.scene_match import evaluate_scene as match_scene
    from houseditto.pipeline.loop import explore_hotspots
    from houseditto.pipeline.system import load_estimator, scene_explore, scene_ranker, scene_tiles

    robot = RecordingRobot(sim)
    ranker = scene_ranker(scan, cfg.system, verifier)
    tiles = scene_tiles(scan, scores, cfg.system, verifier, ranker, regions)
    parts, log = explore_hotspots(robot, hotspots, robot.wrap(load_estimator(cfg.system, memo=fits)),
                                  scene_explore(scan, cfg.system), tiles=tiles, ranker=ranker, regions=regions,
                                  memo=None if tries is None else tries.recorded_by(robot))
    sim.reset()
    episodes = [e for e in robot.episodes if e["pulls"]]
    match = match_scene(parts, scan.xyz, scan.truth)
    return {"tried": log.tried, "hotspots": len(hotspots), "stop_reason": str(log.stop_reason),
            "coverage_tried": log.coverage_tried, "coverage_new_parts": log.coverage_parts,
            "new_part_at_try": log.new_part_at, "coverage_new_part_at_try": log.coverage_new_part_at,
            **loop_openings(episodes, sim.world.joints, q_scan),
            "match": {k: v for k, v in match.items() if k != "matches"}}, episodes


def _table2(episodes, joints, cfg: BenchmarkConfig, fits=None) -> dict:
    """Table II rows of every estimate ours made (see module docstring); ``fits``: the
    :class:`~houseditto.pipeline.geometric.FitMemo` ours' loop estimated with (every method fits each
    interaction's change-detection candidate: the same fit, made once)."""
    from houseditto.pipeline.geometric import geometric_only
    from houseditto.pipeline.system import load_estimator

    s = cfg.system
    methods = {"ScrewNet-style": load_estimator(s, cfg.screwnet_weights, geometry=True, memo=fits),
               "ours w/o heatmaps": load_estimator(s, cfg.no_heatmap_weights, geometry=True, memo=fits)}
    rows: dict[str, list] = {k: [] for k in (*methods, "ours w/o refinement", "classical geometric fit",
                                             "ours, every round")}
    for e in episodes:
        for k, rec in enumerate(e["estimates"]):
            truth = truth_of(rec, joints)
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
                geometric_only(before.xyz, after.xyz, seen.contact_before, seen.contact_after, eyes=seen.eyes,
                               memo=fits),
                truth, before, after))
    return rows


def evaluate_scene(scene_path, cfg: BenchmarkConfig) -> dict:
    """Everything the tables need from one scene (see module docstring), without provenance."""
    from houseditto.assets.scene_spec import load_scene
    from houseditto.models.verifier import HotspotVerifier
    from houseditto.pipeline.smoothing import smooth_scan
    from houseditto.pipeline.system import load_verifier, scene_regions
    from houseditto.sim.camera import noise_model
    from houseditto.sim.robot import SimRobot

    s = cfg.system
    t0 = time.perf_counter()
    scene = load_scene(scene_path)
    with SimRobot(scene, s.scan, s.observe, noise=noise_model(s.noise), seed=s.seed) as sim:
        scan = smooth_scan(sim.scan(), s.smooth, s.scan)  # as `houseditto run` does (an exact scan is left as it is)
        joints, q_scan = sim.world.joints, sim.world.joint_positions()
        verifier = load_verifier(s)
        lists, scores = _hotspots(scan, s.affordance_weights, cfg, {OURS: verifier})
        baseline_verifier = (HotspotVerifier.from_checkpoint(cfg.baseline_verifier_weights)
                             if cfg.baseline_verifier_weights and cfg.baselines else None)
        baseline_scores = None
        if cfg.baselines:
            baseline, baseline_scores = _hotspots(scan, cfg.annotation_weights, cfg,
                                                 {ANNOTATION: None, ANNOTATION_VERIFIED: baseline_verifier})
            lists |= baseline
        fits = FitMemo()  # ours' loop and Table II fit each exploration interaction's changed points alike
        tries = SharedTries() if sim.noise is None else None  # noisy looks differ: each loop tries anew
        regions = scene_regions(scan, s)
        loops = {}
        loops[OURS], episodes = _run_loop(sim, lists[OURS], scores, cfg, scan, q_scan, verifier, regions, fits,
                                          tries)
        precision = {k: hotspot_pulls(sim, v, s.explore, cfg.precision_top_n) for k, v in lists.items()}
        for name, v in ((ANNOTATION, None), (ANNOTATION_VERIFIED, baseline_verifier)) if cfg.baselines else ():
            loops[name], _ = _run_loop(sim, lists[name], baseline_scores, cfg, scan, q_scan, v, regions, tries=tries)
        rows = _table2(episodes, joints, cfg, fits)
    return {"format_version": RESULT_FORMAT, "scene": scene.name,
            "parts": [{"name": j.name, "joint_type": j.joint_type, "category": j.category} for j in joints],
            "precision_at_n": {"n": cfg.precision_top_n, "lists": precision}, "loops": loops, "table2": rows,
            "seconds": time.perf_counter() - t0}


def _evaluate_to(path, f, cfg: BenchmarkConfig, prov: dict, one_thread: bool) -> dict:
    """One scene evaluated and written to ``f`` (atomically, stamped with the digest and ``prov``); a
    worker process computes with ``one_thread`` (:func:`~houseditto.threads.limit_threads`) so that
    workers do not oversubscribe the cores."""
    from houseditto.threads import limit_threads

    if one_thread:
        limit_threads(1)
    r = {**evaluate_scene(path, cfg), "config_digest": prov["config_digest"], "provenance": prov}
    atomic_write_json(f, r)
    return r


def _stored(f: Path) -> dict:
    try:
        return json.loads(f.read_text()) if f.exists() else {}
    except json.JSONDecodeError:
        return {}


def largest_first(sizes: list[int]) -> list[int]:
    """The order scenes of ``sizes`` objects are handed to the workers: most objects first (ties in
    list order). A scene's evaluation grows with its objects (val: 4.2 minutes for 14 objects, 10.7
    for 32), and workers take scenes in the order given, so a large scene last leaves the other
    workers idle while it runs. The val split's recorded seconds, scheduled on two workers: 41.2
    minutes in list order, 39.8 most objects first, 38.2 if both stayed busy."""
    return sorted(range(len(sizes)), key=lambda k: -sizes[k])


def run_benchmark(scene_paths: list, out_dir: str | Path, cfg: BenchmarkConfig = BenchmarkConfig(),
                  command: str = "", progress: bool = True, executor: ExecutorConfig | None = None,
                  source: str = "scene list") -> dict:
    """Evaluate every scene into ``out_dir/benchmark_scenes/NNN.json`` (resumable: a stored result of
    the same scene, format and :func:`~houseditto.eval.provenance.config_digest` is kept; ``executor``
    chooses where scenes run, the scenes with most objects first: :func:`largest_first`), then rebuild
    ``benchmark.json`` and ``benchmark.md`` from the per-scene files
    (:func:`~houseditto.eval.report.write_report`); returns the tables. ``source``: where the scenes
    came from (recorded, e.g. ``"split val, scenes 0-11"``)."""
    from tqdm import tqdm

    from houseditto.assets.scene_spec import load_scene

    executor = executor or ExecutorConfig()
    out = Path(out_dir)
    folder = out / SCENES_DIR
    folder.mkdir(parents=True, exist_ok=True)
    prov = provenance(cfg, command, source, executor.name)
    digest = prov["config_digest"]
    names = [f"{i:03d}.json" for i in range(len(scene_paths))]
    stale = [f.name for f in folder.glob("*.json") if f.name not in names and _stored(f).get("config_digest") != digest]
    if stale:
        raise HousedittoError(f"{folder}: {len(stale)} results of another config beyond this run's scenes "
                              f"(e.g. {stale[0]}); use a new --out folder or move them away")
    todo, sizes = [], []
    for i, path in enumerate(scene_paths):
        done, spec = _stored(folder / names[i]), load_scene(path)
        if not (done.get("scene") == spec.name and done.get("config_digest") == digest
                and done.get("format_version") == RESULT_FORMAT):
            todo.append((path, folder / names[i], cfg, prov))
            sizes.append(len(spec.objects))
    todo = [todo[k] for k in largest_first(sizes)]
    bar = tqdm(total=len(scene_paths), initial=len(scene_paths) - len(todo), desc="eval", unit="scene",
               disable=not progress)
    for _ in run_jobs(_evaluate_to, todo, executor):
        bar.update()
    bar.close()
    return write_report(out)
