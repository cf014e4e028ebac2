"""The application: a scene in, an articulated digital twin out (``houseditto run``).

Simulated scene (:func:`run_scene`): scan → affordance map → hotspots (checked by the verifier's
second look, :mod:`houseditto.pipeline.verifier`) → interaction loop with refinement
(:mod:`houseditto.pipeline.loop`) → scene model (parts grouped into objects) → ``articulation.json`` +
``segments.npz`` + ``static.npz``, the twin (``scene.urdf`` with static collision, ``static.obj``, PLY
clouds: :func:`houseditto.export.twin.write_twin`), ``viewer.html``, ``hotspots.json`` /
``hotspots.html``, ``report.md`` and ``summary.json`` in the output folder. Ground truth (a simulated
scene's joints) is only read after the run, to score it.

Recorded interactions (:func:`run_recorded`): a user's scan and before/after clouds with contact
points (:mod:`houseditto.pipeline.recorded`) go through the same estimation and export, without a robot.

The system's settings and models: :mod:`houseditto.pipeline.system`.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from houseditto.pipeline.system import (
    SystemConfig,
    default_scene,
    load_affordance,
    load_estimator,
    load_verifier,
    scene_explore,
    scene_hotspots,
    scene_ranker,
    scene_regions,
    scene_tiles,
    static_points,
)

DEFAULT = SystemConfig()
FRAME_NOTES = {False: "outputs are z-up; a y-up input (x, y, z) is (x, -z, y) here",
               True: "outputs are levelled (metres, z up, floor at z = 0): see input_frame.json"}
"""The default settings (:data:`houseditto.pipeline.system.PRESETS` names others)."""


def run_scene(scene_path: str | Path | None, out_dir: str | Path, cfg: SystemConfig = DEFAULT,
              progress: bool = True) -> dict:
    """Run the system on a simulated scene (``None``: the default scene); returns the summary dict.
    Every render goes through the sensor model ``cfg.noise`` names."""
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import save_hotspots
    from houseditto.pipeline.loop import explore_hotspots
    from houseditto.pipeline.scene_model import SceneModel, group_objects
    from houseditto.pipeline.smoothing import smooth_scan
    from houseditto.sim.camera import noise_model
    from houseditto.sim.robot import SimRobot
    from houseditto.threads import compute_threads
    from houseditto.viz.scene_views import write_affordance_viewer

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if scene_path is None:
        scene_path = default_scene(out / "scene")
    scene = load_scene(scene_path)
    timings = {}
    with SimRobot(scene, cfg.scan, cfg.observe, noise=noise_model(cfg.noise), seed=cfg.seed,
                  render_helpers=compute_threads() if compute_threads() > 1 else 0) as robot:
        affordance = load_affordance(cfg.affordance_weights)  # the render helpers start meanwhile
        verifier = load_verifier(cfg)
        estimator = load_estimator(cfg)
        t0 = time.perf_counter()
        _stage(progress, f"scanning {scene.name}")
        scan = smooth_scan(robot.scan(progress), cfg.smooth, cfg.scan)
        timings["scan_s"] = time.perf_counter() - t0
        _stage(progress, f"affordance on {len(scan):,} points")
        t = time.perf_counter()
        scores = predict_affordance(affordance, scan, cfg.block, progress)
        hotspots = scene_hotspots(scan, scores, cfg, verifier)
        timings["affordance_s"] = time.perf_counter() - t
        save_hotspots(out / "hotspots.json", hotspots, str(cfg.affordance_weights), cfg.explore.nms,
                      cfg.verifier_weights or None)
        write_affordance_viewer(scan, scores, hotspots, out / "hotspots.html", f"{scene.name}: hotspots")
        _stage(progress, f"{len(hotspots)} hotspots; interacting")
        t = time.perf_counter()
        ranker = scene_ranker(scan, cfg, verifier)
        regions = scene_regions(scan, cfg)
        tiles = scene_tiles(scan, scores, cfg, verifier, ranker, regions)
        parts, log = explore_hotspots(robot, hotspots, estimator, scene_explore(scan, cfg), progress, tiles, ranker,
                                      regions)
        timings["interaction_s"] = time.perf_counter() - t
    group_objects(parts, cfg.object_gap_m)
    keep = static_points(scan, parts, cfg.static_margin_m)
    model = SceneModel(parts, scan.xyz[keep], scan.rgb[keep], str(scene_path),
                       {**log.to_dict(), "hotspots": len(hotspots), "scan_points": len(scan),
                        "simulator_faults": list(robot.faults)})
    evaluation = None
    if scan.truth is not None and scan.truth.joints:
        from houseditto.eval.scene_match import evaluate_scene

        evaluation = evaluate_scene(parts, scan.xyz, scan.truth)
    timings["total_s"] = time.perf_counter() - t0
    return export_all(model, out, scene.name, timings, evaluation)


def run_recorded(scan_path: str | Path, interactions_dir: str | Path, out_dir: str | Path, up: str = "z",
                 cfg: SystemConfig = DEFAULT, progress: bool = True, level: bool = False) -> dict:
    """Estimate the parts of recorded interactions on a user's scan and export the twin. ``level``:
    fix the units (millimetres) and level the floor to z = 0 first
    (:func:`houseditto.scan_io.frame.level_frame`); ``input_frame.json`` then gives the transform and
    every part's axis and pivot back in the input's own frame and units."""
    from houseditto.pipeline.recorded import estimate_recorded, load_interactions
    from houseditto.pipeline.scene_model import SceneModel, group_objects
    from houseditto.scan_io import load_levelled_scan, load_scan

    t0 = time.perf_counter()
    frame = None
    if level:
        scan, frame = load_levelled_scan(scan_path, up)
    else:
        scan = load_scan(scan_path, up)
    interactions = load_interactions(interactions_dir, frame)
    _stage(progress, f"{len(interactions)} recorded interactions on {len(scan):,} scan points")
    parts = estimate_recorded(interactions, load_estimator(cfg), cfg.explore)
    group_objects(parts, cfg.object_gap_m)
    keep = static_points(scan, parts, cfg.static_margin_m)
    model = SceneModel(parts, scan.xyz[keep], scan.rgb[keep], str(scan_path),
                       {"recorded_interactions": len(interactions), "scan_points": len(scan),
                        "input_up": up, "frame_note": FRAME_NOTES[frame is not None]})
    summary = export_all(model, Path(out_dir), Path(scan_path).stem, {"total_s": time.perf_counter() - t0}, None)
    if frame is not None:
        write_input_frame(Path(out_dir) / "input_frame.json", model.parts, frame)
    return summary


def write_input_frame(path: Path, parts, frame) -> None:
    """The input → world transform and each part's joint in the input's frame and units."""
    from houseditto.io_utils import atomic_write_json

    rows = []
    for p in parts:
        unit_scale = 1.0 if p.joint_type == "revolute" else 1.0 / frame.scale
        rows.append({"part": p.id, "joint_type": p.joint_type,
                     "axis": frame.direction_to_input(p.axis)[0].tolist(),
                     "pivot": frame.to_input(np.asarray(p.pivot)[None])[0].tolist(),
                     "range": [float(v) * unit_scale for v in p.range]})
    atomic_write_json(path, {"format_version": 1, "frame": frame.to_dict(), "parts": rows,
                             "note": "x_world = input_to_world @ [x_input, 1]; revolute ranges in rad, "
                                     "prismatic ranges in the input's length unit"})


def export_all(model, out: Path, name: str, timings: dict, evaluation: dict | None) -> dict:
    """Write every output of a run into ``out``; returns the summary (also ``summary.json``)."""
    from houseditto.export.report import summary_of, write_report
    from houseditto.export.twin import write_twin
    from houseditto.io_utils import atomic_write_json
    from houseditto.viz.scene_views import write_twin_viewer

    model.stats["timings_s"] = {k: round(v, 2) for k, v in timings.items()}
    out.mkdir(parents=True, exist_ok=True)
    model.save(out)
    write_twin(model, out)
    summary = summary_of(model, evaluation)
    write_twin_viewer(model, out / "viewer.html", f"{name}: discovered articulation",
                      {"source": name, **{k: str(v) for k, v in summary["headline"].items()}})
    write_report(out / "report.md", name, model, summary, evaluation)
    atomic_write_json(out / "summary.json", summary)
    return summary


def _stage(progress: bool, text: str) -> None:
    """A stage of a run, logged (``houseditto`` logger, INFO) when ``progress``."""
    if progress:
        from houseditto.logs import log

        log.info(text)
