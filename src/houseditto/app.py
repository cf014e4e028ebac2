"""The application: a scene in, an articulated digital twin out (``houseditto run``).

The only place that wires the stages together. Simulated scene (:func:`run_scene`): scan →
affordance map → hotspots (checked by the verifier's second look, :mod:`houseditto.pipeline.verifier`)
→ interaction loop with refinement (:mod:`houseditto.pipeline.explore`) → scene model (parts grouped
into objects) → ``articulation.json`` + ``segments.npz`` + ``static.npz``, ``scene.urdf`` +
``static.obj``, ``viewer.html``, ``hotspots.json`` / ``hotspots.html``, ``report.md`` and
``summary.json`` in the output folder. Ground truth (a simulated scene's joints) is only read after
the run, to score it.

Recorded interactions (:func:`run_recorded`): a user's scan and before/after clouds with contact
points (:mod:`houseditto.pipeline.recorded`) go through the same estimation and export, without a robot.

Models are built from their checkpoints (:mod:`houseditto.weights`); what each network was trained to
see (block size, points, voxel) is read from the checkpoint, not repeated here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from houseditto.pipeline.affordance_map import BlockConfig
from houseditto.pipeline.explore import ExploreConfig
from houseditto.pipeline.verifier import VerifyConfig
from houseditto.sim.sensing import TRAINING_SCAN, ObserveConfig, ScanConfig
from houseditto.weights import packaged


@dataclass(frozen=True)
class SystemConfig:
    """The whole run (metres; world frame, z up)."""

    scan: ScanConfig = field(default_factory=lambda: TRAINING_SCAN)
    """How the scene is scanned: the training scan preset, so the networks see what they learnt on."""
    observe: ObserveConfig = field(default_factory=ObserveConfig)
    """How a part is observed before and after each pull."""
    block: BlockConfig = field(default_factory=BlockConfig)
    """How the scan is tiled for the affordance net (block size, points, voxel: the checkpoint's)."""
    explore: ExploreConfig = field(default_factory=ExploreConfig)
    """The interaction loop: NMS, pulls, refinement, stopping."""
    affordance_weights: str = packaged("affordance.pt")
    """Affordance weights."""
    verifier_weights: str = packaged("verifier.pt")
    """Hotspot verifier weights for the second look ('' to pull wherever the affordance map says)."""
    verify: VerifyConfig = field(default_factory=VerifyConfig)
    """The verifier's second look (window points and voxel: the checkpoint's)."""
    articulation_weights: str = packaged("articulation_full.pt")
    """Articulation weights."""
    n_points: int | None = None
    """Points per observation cloud given to the articulation net; ``None``: its checkpoint's."""
    geometry: bool = True
    """Combine the network's estimate with the geometric stage (off: network estimate only)."""
    noise: bool = False
    """Simulate sensor noise in every render."""
    seed: int = 0
    """Seed of the simulated sensors and the estimators' sampling."""
    static_margin_m: float = 0.03
    """Scan points within this of a part's segment belong to the part, not the static scene (m)."""


PRESETS: dict[str, SystemConfig] = {
    "default": SystemConfig(),
    "fast-test": SystemConfig(explore=replace(ExploreConfig(), max_hotspots_tried=40, patience=15)),
    "no-verifier": SystemConfig(verifier_weights=""),
    "network-only": SystemConfig(geometry=False),
}
"""Named whole-run settings (``houseditto run --preset NAME``): ``default``; ``fast-test`` (at most 40
hotspots, stop after 15 in a row found nothing: a quick look); ``no-verifier`` (the affordance map's
hotspots as they are); ``network-only`` (no geometric stage)."""


def default_scene(out_dir: str | Path) -> Path:
    """The built-in default scene: held-out test apartment 0 (never used in training)."""
    from houseditto.assets.apartment import split_seed, write_apartment

    return write_apartment(split_seed("test", 0), out_dir)


def load_affordance(path: str | Path):
    """The affordance net of ``path`` (:meth:`~houseditto.models.affordance.AffordanceNet.from_checkpoint`)."""
    from houseditto.models.affordance import AffordanceNet

    return AffordanceNet.from_checkpoint(path)


def load_estimator(cfg: SystemConfig, weights: str | Path | None = None, geometry: bool | None = None):
    """The articulation estimator of ``cfg`` (``weights``: other articulation weights; ``geometry``:
    override ``cfg.geometry``); the observation points are the checkpoint's unless ``cfg.n_points``."""
    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.aggregate import GeometryConfig
    from houseditto.pipeline.articulation import ArticulationEstimator

    model = ArticulationNet.from_checkpoint(weights or cfg.articulation_weights)
    use_geometry = cfg.geometry if geometry is None else geometry
    return ArticulationEstimator(model, cfg.n_points or model.inputs.n_points,
                                 GeometryConfig() if use_geometry else None, seed=cfg.seed)


def load_verifier(cfg: SystemConfig):
    """The hotspot verifier of ``cfg`` (``None`` when ``verifier_weights`` is empty)."""
    from houseditto.models.verifier import HotspotVerifier

    return HotspotVerifier.from_checkpoint(cfg.verifier_weights) if cfg.verifier_weights else None


def scene_hotspots(scan, scores: np.ndarray, cfg: SystemConfig, verifier=None) -> list:
    """The hotspots the robot tries, best first: point NMS on the affordance map ``scores`` and, with
    a ``verifier``, its second look (:func:`houseditto.pipeline.verifier.find_verified_hotspots`)."""
    from houseditto.pipeline.hotspots import find_hotspots
    from houseditto.pipeline.verifier import find_verified_hotspots

    eyes = np.asarray(scan.meta["viewpoints"])
    if verifier is None:
        return find_hotspots(scan.xyz, scores, eyes, cfg.explore.nms)
    return find_verified_hotspots(verifier, scan.xyz, scan.rgb, scores, eyes, cfg.explore.nms, cfg.verify)


def static_points(scan, parts, margin_m: float) -> np.ndarray:
    """(N,) bool: scan points farther than ``margin_m`` (m) from every part's segment."""
    from houseditto.pipeline.scene_model import near_segments

    return ~near_segments(scan.xyz, parts, margin_m)


def run_scene(scene_path: str | Path | None, out_dir: str | Path, cfg: SystemConfig = SystemConfig(),
              progress: bool = True) -> dict:
    """Run the system on a simulated scene (``None``: the default scene); returns the summary dict."""
    from houseditto.assets.scene_spec import load_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.explore import explore_hotspots
    from houseditto.pipeline.hotspots import save_hotspots
    from houseditto.pipeline.robot import SimRobot
    from houseditto.pipeline.scene_model import SceneModel, group_objects
    from houseditto.sim.camera import SensorNoise
    from houseditto.viz.scene_views import write_affordance_viewer

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if scene_path is None:
        scene_path = default_scene(out / "scene")
    scene = load_scene(scene_path)
    affordance = load_affordance(cfg.affordance_weights)
    verifier = load_verifier(cfg)
    estimator = load_estimator(cfg)
    timings = {}
    t0 = time.perf_counter()
    with SimRobot(scene, cfg.scan, cfg.observe, noise=SensorNoise() if cfg.noise else None, seed=cfg.seed) as robot:
        _stage(progress, f"scanning {scene.name}")
        scan = robot.scan(progress)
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
        parts, log = explore_hotspots(robot, hotspots, estimator, cfg.explore, progress)
        timings["interaction_s"] = time.perf_counter() - t
    group_objects(parts)
    keep = static_points(scan, parts, cfg.static_margin_m)
    model = SceneModel(parts, scan.xyz[keep], scan.rgb[keep], str(scene_path),
                       {**log.to_dict(), "hotspots": len(hotspots), "scan_points": len(scan)})
    evaluation = None
    if scan.truth is not None and scan.truth.joints:
        from houseditto.eval.scene_match import evaluate_scene

        evaluation = evaluate_scene(parts, scan.xyz, scan.truth)
    timings["total_s"] = time.perf_counter() - t0
    return export_all(model, out, scene.name, timings, evaluation)


def run_recorded(scan_path: str | Path, interactions_dir: str | Path, out_dir: str | Path, up: str = "z",
                 cfg: SystemConfig = SystemConfig(), progress: bool = True) -> dict:
    """Estimate the parts of recorded interactions on a user's scan and export the twin."""
    from houseditto.pipeline.recorded import estimate_recorded, load_interactions
    from houseditto.pipeline.scene_model import SceneModel, group_objects
    from houseditto.scan_io import load_scan

    t0 = time.perf_counter()
    scan = load_scan(scan_path, up)
    interactions = load_interactions(interactions_dir)
    _stage(progress, f"{len(interactions)} recorded interactions on {len(scan):,} scan points")
    parts = estimate_recorded(interactions, load_estimator(cfg))
    group_objects(parts)
    keep = static_points(scan, parts, cfg.static_margin_m)
    model = SceneModel(parts, scan.xyz[keep], scan.rgb[keep], str(scan_path),
                       {"recorded_interactions": len(interactions), "scan_points": len(scan),
                        "input_up": up, "frame_note": "outputs are z-up; a y-up input (x, y, z) is (x, -z, y) here"})
    return export_all(model, Path(out_dir), Path(scan_path).stem, {"total_s": time.perf_counter() - t0}, None)


def export_all(model, out: Path, name: str, timings: dict, evaluation: dict | None) -> dict:
    """Write every output of a run into ``out``; returns the summary (also ``summary.json``)."""
    from houseditto.export.report import summary_of, write_report
    from houseditto.export.urdf import write_scene_urdf
    from houseditto.io_utils import atomic_write_json
    from houseditto.viz.scene_views import write_twin_viewer

    model.stats["timings_s"] = {k: round(v, 2) for k, v in timings.items()}
    out.mkdir(parents=True, exist_ok=True)
    model.save(out)
    write_scene_urdf(model, out)
    summary = summary_of(model, evaluation)
    write_twin_viewer(model, out / "viewer.html", f"{name}: discovered articulation",
                      {"source": name, **{k: str(v) for k, v in summary["headline"].items()}})
    write_report(out / "report.md", name, model, summary, evaluation)
    atomic_write_json(out / "summary.json", summary)
    return summary


def _stage(progress: bool, text: str) -> None:
    if progress:
        from tqdm import tqdm

        tqdm.write(f"[houseditto] {text}")
