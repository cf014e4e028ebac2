"""The interactive system's settings and its models: what ``houseditto run`` is configured by, the
networks built from their checkpoints (:mod:`houseditto.weights`; what each was trained to see — block
size, points, voxel — is read from the checkpoint, not repeated here), and the hotspots the loop tries.

The application (:mod:`houseditto.app`) runs this system on a scene and exports what it found.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from houseditto.pipeline.affordance_map import BlockConfig
from houseditto.pipeline.geometric import FitMemo, GeometryConfig
from houseditto.pipeline.loop import ExploreConfig
from houseditto.pipeline.smoothing import SmoothConfig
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
    smooth: SmoothConfig = field(default_factory=SmoothConfig)
    """When a rough (noisy) scan is smoothed before the networks see it."""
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
    noise: str = ""
    """The sensor model of every simulated render, by name (``houseditto.sim.camera.NOISE_MODELS``;
    empty: exact renders)."""
    seed: int = 0
    """Seed of the simulated sensors and the estimators' sampling."""
    static_margin_m: float = 0.03
    """Scan points within this of a part's segment belong to the part, not the static scene (m)."""
    object_gap_m: float = 0.05
    """Parts whose segment boxes come within this share an object (m): a cabinet's doors and drawers."""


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
    """The built-in default scene: the demo apartment (:data:`~houseditto.assets.splits.DEMO_SEED`, one
    kitchen, 16 movable parts), outside every split: never trained on, and never reported as held-out."""
    from houseditto.assets.apartment import write_apartment
    from houseditto.assets.splits import DEMO_SEED

    return write_apartment(DEMO_SEED, out_dir)


def load_affordance(path: str | Path):
    """The affordance net of ``path`` (:meth:`~houseditto.models.affordance.AffordanceNet.from_checkpoint`)."""
    from houseditto.models.affordance import AffordanceNet

    return AffordanceNet.from_checkpoint(path)


def load_estimator(cfg: SystemConfig, weights: str | Path | None = None, geometry: bool | None = None,
                   memo: FitMemo | None = None):
    """The articulation estimator of ``cfg`` (``weights``: other articulation weights; ``geometry``:
    override ``cfg.geometry``; ``memo``: a :class:`~houseditto.pipeline.geometric.FitMemo` its
    geometric stage shares candidate fits through); the observation points are the checkpoint's
    unless ``cfg.n_points``."""
    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.articulation import ArticulationEstimator

    model = ArticulationNet.from_checkpoint(weights or cfg.articulation_weights)
    use_geometry = cfg.geometry if geometry is None else geometry
    return ArticulationEstimator(model, cfg.n_points or model.inputs.n_points,
                                 GeometryConfig() if use_geometry else None, seed=cfg.seed, memo=memo)


def load_verifier(cfg: SystemConfig):
    """The hotspot verifier of ``cfg`` (``None`` when ``verifier_weights`` is empty)."""
    from houseditto.models.verifier import HotspotVerifier

    return HotspotVerifier.from_checkpoint(cfg.verifier_weights) if cfg.verifier_weights else None


def scene_hotspots(scan, scores: np.ndarray, cfg: SystemConfig, verifier=None) -> list:
    """The hotspots the robot tries, best first: point NMS on the affordance map ``scores`` and, with
    a ``verifier``, its second look (:func:`houseditto.pipeline.verifier.find_verified_hotspots`);
    then those on the back and sides of a free-standing object dropped
    (:func:`houseditto.pipeline.fronts.one_front_per_object`)."""
    from houseditto.pipeline.fronts import one_front_per_object
    from houseditto.pipeline.hotspots import find_hotspots
    from houseditto.pipeline.verifier import find_verified_hotspots

    eyes = np.asarray(scan.meta["viewpoints"])
    if verifier is None:
        found = find_hotspots(scan.xyz, scores, eyes, cfg.explore.nms)
    else:
        found = find_verified_hotspots(verifier, scan.xyz, scan.rgb, scores, eyes, cfg.explore.nms, cfg.verify)
    return one_front_per_object(scan.xyz, found, cfg.explore.fronts)


def scene_ranker(scan, cfg: SystemConfig, verifier=None):
    """The loop's test-time re-ranking (:class:`~houseditto.pipeline.loop.adaptation.OutcomeRanker`):
    candidates compared by the ``verifier``'s features of their scan windows; without a verifier, or
    with ``explore.adapt.enabled`` off, a ranker that keeps every order."""
    from houseditto.pipeline.loop.adaptation import OutcomeRanker
    from houseditto.pipeline.verifier import verifier_features, verifier_windows

    if verifier is None or not cfg.explore.adapt.enabled:
        return OutcomeRanker(None, cfg.explore.adapt)
    windows = verifier_windows(verifier, scan.xyz, scan.rgb, np.asarray(scan.meta["viewpoints"]), cfg.verify)
    return OutcomeRanker(lambda hs: verifier_features(verifier, windows, hs, cfg.verify)[1], cfg.explore.adapt)


def static_points(scan, parts, margin_m: float) -> np.ndarray:
    """(N,) bool: scan points farther than ``margin_m`` (m) from every part's segment."""
    from houseditto.pipeline.scene_model import near_segments

    return ~near_segments(scan.xyz, parts, margin_m)


def scene_explore(scan, cfg: SystemConfig) -> ExploreConfig:
    """The loop's settings for ``scan``: ``cfg.explore``, with the coverage phase's ``min_score`` its
    ``min_score_rough`` when the scan was smoothed (a noisy sensor)."""
    cover = cfg.explore.coverage
    if "smoothed" not in scan.meta:
        return cfg.explore
    return replace(cfg.explore, coverage=replace(cover, min_score=cover.min_score_rough))


def scene_regions(scan, cfg: SystemConfig):
    """The planar regions of ``scan`` (:func:`~houseditto.pipeline.loop.coverage.scan_regions`) that
    the coverage phase tiles and the loop's static-region memory uses; None when neither is on."""
    from houseditto.pipeline.loop.coverage import scan_regions

    if not cfg.explore.coverage.enabled and not cfg.explore.static_regions.enabled:
        return None
    return scan_regions(scan.xyz, np.asarray(scan.meta["viewpoints"]), cfg.explore.coverage)


def scene_tiles(scan, scores: np.ndarray, cfg: SystemConfig, verifier=None, ranker=None,
                regions=None) -> list | None:
    """The coverage phase's tiles of ``scan`` (:func:`~houseditto.pipeline.loop.coverage.coverage_tiles`;
    ``regions``: its :func:`scene_regions`, computed here when None), or None when the coverage phase
    is off. With a ``verifier`` (and ``coverage.verifier_prior``) every grasp carries the verifier's
    score and the tiles follow it; its features go to ``ranker``."""
    from houseditto.pipeline.loop.coverage import coverage_tiles, with_grasp_scores
    from houseditto.pipeline.verifier import verifier_features, verifier_windows

    cover = cfg.explore.coverage
    if not cover.enabled:
        return None
    eyes = np.asarray(scan.meta["viewpoints"])
    tiles = coverage_tiles(scan.xyz, scores, eyes, cover, regions)
    if verifier is None or not cover.verifier_prior or not tiles:
        return tiles
    grasps = [g for t in tiles for g in t.grasps]
    probs, feats = verifier_features(verifier, verifier_windows(verifier, scan.xyz, scan.rgb, eyes, cfg.verify),
                                     grasps, cfg.verify)
    if ranker is not None:
        ranker.remember(grasps, feats)
    return with_grasp_scores(tiles, probs, cover)
