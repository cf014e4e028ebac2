"""``houseditto collect-verifier``: the affordance net's own hotspots on fresh scenes, pulled, with crops.

For every scene seed: generate and scan the apartment as ``houseditto run`` does, predict the
affordance map with ``weights``, take its ``candidates`` best point-NMS hotspots, pull each from the
scanned state in the paper's three directions (the benchmark's own judge,
:func:`houseditto.sim.judge.judge_hotspots`), and store the outcome with the scan window
around the hotspot (:func:`houseditto.pipeline.verifier.crop_hotspot`, thinned to ``store_points``).
This is what the verifier learns from: where the first look was sure and the pull still failed.

Layout::

    DIR/config.json                  split, weights (+ SHA256), NMS, crop, candidates (a resume must match)
    DIR/shards/scene_0000012.npz     crops (H, store_points, 7) float16, n_points (H,), label (H,) int8,
                                     score (H,), normal_z (H,), point (H, 3), category (H,) str
    DIR/shards/scene_0000012.json    its summary; written after the .npz, so its presence = done
    DIR/failures/scene_0000013.json  why a scene was skipped
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from houseditto.data.collect import SceneOutcome, ensure_config, run_scenes
from houseditto.data.mining import cached_affordance_model, hotspot_shard_job, hotspot_totals
from houseditto.data.storage import done_seeds, shard_stem
from houseditto.errors import InputFileError
from houseditto.pipeline.hotspots import NMSConfig
from houseditto.pipeline.verifier import CROP_CHANNELS, CropConfig
from houseditto.sim.sensing import TRAINING_SCAN, ScanConfig
from houseditto.weights import packaged


@dataclass(frozen=True)
class VerifierDataConfig:
    """What the verifier's data is made of (saved in the folder's ``config.json``)."""

    weights: str = packaged("affordance.pt")
    """The affordance weights whose hotspots are tried."""
    candidates: int = 300
    """Best point-NMS hotspots pulled per scene."""
    random_candidates: int = 0
    """Further hotspots per scene at random scan points off the walls and floor, half of them on
    movable parts (simulator truth picks the mix, never the label): the verifier then also learns
    from points the map would not have proposed (e.g. fronts of a look it has not seen)."""
    tile_candidates: int = 0
    """Further hotspots per scene from the coverage phase's tiles (the scan's planar regions cut into
    tiles, each tile's best point and points inside its edges: what the loop's second phase pulls),
    drawn at random among all the tiles' grasps: mostly carcass panels and fronts, the surfaces on
    which the shipped loop spends most of its failed tries."""
    store_points: int = 2048
    """Each window is thinned to at most this many points for storage."""
    nms: NMSConfig = field(default_factory=NMSConfig)
    """Point NMS on the affordance map (its ``max_hotspots`` is replaced by ``candidates``)."""
    crop: CropConfig = field(default_factory=lambda: CropConfig(voxel_m=TRAINING_SCAN.voxel_m))
    """The window stored around each hotspot (the scan thinned to the training voxel first)."""
    scan: ScanConfig = field(default_factory=lambda: TRAINING_SCAN)
    """How each scene is scanned: as ``houseditto run`` scans (the training scan preset)."""
    threads: int = 1
    """Torch threads per worker process."""
    world: str = "apartment"
    """Scene generator (:data:`houseditto.assets.showroom.WORLDS`)."""


def collect_verifier_scene(seed: int, cfg: VerifierDataConfig) -> dict:
    """The arrays of one scene's shard (see the module docstring)."""
    import tempfile
    from dataclasses import replace

    import torch

    from houseditto.assets.scene_spec import load_scene
    from houseditto.assets.showroom import write_world_scene
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import find_hotspots
    from houseditto.pipeline.verifier import hotspot_windows
    from houseditto.sim.judge import judge_hotspots
    from houseditto.sim.sensing import scan_scene
    from houseditto.sim.world import PyBulletWorld

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng([seed, 0x5EC0])
    with tempfile.TemporaryDirectory(prefix=f"hd_verify_{seed}_") as tmp:
        world = PyBulletWorld(load_scene(write_world_scene(cfg.world, seed, tmp)))
        try:
            scan = scan_scene(world, cfg.scan, seed=seed)
            eyes = np.asarray(scan.meta["viewpoints"])
            scores = predict_affordance(cached_affordance_model(cfg.weights), scan)
            hotspots = find_hotspots(scan.xyz, scores, eyes, replace(cfg.nms, max_hotspots=cfg.candidates))
            hotspots += random_hotspots(world, scan, eyes, cfg.random_candidates, rng)
            hotspots += tile_hotspots(scan.xyz, scores, eyes, cfg.tile_candidates, rng)
            outcomes = judge_hotspots(world, hotspots)
            categories = [o.category for o in world.scene.objects]
        finally:
            world.close()
    crops = np.zeros((len(hotspots), cfg.store_points, CROP_CHANNELS), np.float16)
    counts = np.zeros(len(hotspots), np.int32)
    for k, c in enumerate(hotspot_windows(scan.xyz, scan.rgb, hotspots, eyes, cfg.crop)):
        if len(c) > cfg.store_points:
            c = c[rng.choice(len(c), cfg.store_points, replace=False)]
        crops[k, :len(c)], counts[k] = c, len(c)
    return {"crops": crops, "n_points": counts,
            "label": np.array([o.success for o in outcomes], np.int8),
            "score": np.array([h.score for h in hotspots], np.float32),
            "normal_z": np.array([h.normal[2] for h in hotspots], np.float32),
            "point": np.array([h.point for h in hotspots], np.float32).reshape(-1, 3),
            "category": np.array([categories[scan.truth.object_index[h.index]] for h in hotspots], dtype=str)}


def random_hotspots(world, scan, eyes: np.ndarray, n: int, rng: np.random.Generator) -> list:
    """``n`` hotspots (score 0) at random scan points of the scene's furniture, half on movable parts."""
    from houseditto.geometry import estimate_normals
    from houseditto.pipeline.hotspots import Hotspot

    if n <= 0:
        return []
    structure = [i for i, o in enumerate(world.scene.objects) if o.category == "structure"]
    furniture = ~np.isin(scan.truth.object_index, structure)
    movable = scan.truth.part_index >= 0
    picked = []
    for pool, k in ((np.flatnonzero(movable), n // 2), (np.flatnonzero(furniture & ~movable), n - n // 2)):
        picked.append(rng.choice(pool, min(k, len(pool)), replace=False) if len(pool) else pool)
    idx = np.concatenate(picked).astype(np.int64)
    normals = estimate_normals(scan.xyz, eyes, at=idx)
    return [Hotspot(scan.xyz[i].astype(np.float64), nrm, 0.0, int(i)) for i, nrm in zip(idx, normals)]


def tile_hotspots(xyz: np.ndarray, scores: np.ndarray, eyes: np.ndarray, n: int, rng: np.random.Generator) -> list:
    """``n`` of the coverage phase's grasps on the scan ``xyz`` (N, 3) m with affordance ``scores``
    (N,) (:func:`~houseditto.pipeline.loop.coverage.coverage_tiles`, default configuration), drawn at
    random, each re-indexed onto its nearest scan point (the tiles index a thinned scan)."""
    from dataclasses import replace

    from scipy.spatial import cKDTree

    from houseditto.pipeline.loop.coverage import CoverageConfig, coverage_tiles

    if n <= 0:
        return []
    grasps = [g for tile in coverage_tiles(xyz, scores, eyes, CoverageConfig()) for g in tile.grasps]
    if not grasps:
        return []
    picked = rng.choice(len(grasps), min(n, len(grasps)), replace=False)
    nearest = cKDTree(xyz).query(np.array([grasps[i].point for i in picked]))[1]
    return [replace(grasps[i], index=int(j)) for i, j in zip(picked, nearest)]


def _collect_one(root: str, seed: int, cfg: VerifierDataConfig) -> SceneOutcome:
    return hotspot_shard_job(root, seed, lambda: collect_verifier_scene(seed, cfg), "label")


def collect_verifier_data(out: str | Path, split: str, seeds: list[int], cfg: VerifierDataConfig,
                          workers: int = 2, progress: bool = True) -> dict:
    """Collect ``seeds`` into ``out``, resumably; returns ``{"scenes", "hotspots", "positives", "failed"}``.
    Seeds of the sealed test split are refused."""
    from houseditto.assets.splits import check_not_sealed
    from houseditto.models.affordance import AffordanceNet

    check_not_sealed(seeds, f"collect-verifier {out}")
    from houseditto.weights import sha256_of

    AffordanceNet.from_checkpoint(cfg.weights)  # a missing, corrupt or mismatched file fails here, once
    root = Path(out)
    config = {"split": split, "weights": Path(cfg.weights).name, "weights_sha256": sha256_of(cfg.weights),
              **{k: v for k, v in asdict(cfg).items() if k not in ("weights", "threads")}}
    ensure_config(root, config, "this folder was collected with another split, model or config")
    run_scenes(_collect_one, root, seeds, cfg, workers, f"collect-verifier {split}", progress)
    return hotspot_totals(root, seeds)


def load_verifier_data(roots) -> dict:
    """Every shard of ``roots`` concatenated: ``crops`` (H, P, 7) float16, ``n_points``, ``label``,
    ``normal_z``, ``score``, ``category`` and ``scene`` (H,) seed."""
    keys = ("crops", "n_points", "label", "normal_z", "score", "category")
    parts: dict[str, list] = {k: [] for k in (*keys, "scene")}
    for root in [roots] if isinstance(roots, str | Path) else roots:
        root = Path(root)
        seeds = sorted(done_seeds(root))
        if not seeds:
            raise InputFileError(root, "no finished scenes; not a folder written by `houseditto collect-verifier`")
        for s in seeds:
            path = root / "shards" / f"{shard_stem(s)}.npz"
            try:
                with np.load(path, allow_pickle=False) as z:
                    for k in keys:
                        parts[k].append(z[k])
            except (OSError, ValueError, KeyError) as exc:
                raise InputFileError(path, f"unreadable verifier shard ({exc.__class__.__name__})") from None
            parts["scene"].append(np.full(len(parts["label"][-1]), s, np.int64))
    return {k: np.concatenate(v) for k, v in parts.items()}


class VerifierCrops:
    """Torch dataset over :func:`load_verifier_data`: item ``{"crop" (P, 7), "normal_z", "label"}``.

    ``augment``: a mirror image across the hotspot's vertical plane (doors hinge on either side), a
    yaw of up to ±``yaw_rad`` (the normal's error), jitter of σ 3 mm and up to 20 % dropout before
    drawing ``n_points`` of the stored points, and with probability ``colour_free_p`` the colours
    removed (:func:`houseditto.data.datasets.colour_free`). Item ``i`` of epoch ``e`` is a function of
    ``(seed, e, i)``.
    """

    def __init__(self, roots, n_points: int = 1024, augment: bool = True, seed: int = 0, yaw_rad: float = 0.15,
                 colour_free_p: float = 0.0):
        self.data = load_verifier_data(roots)
        self.n_points, self.augment, self.seed, self.yaw_rad, self.epoch = n_points, augment, seed, yaw_rad, 0
        self.colour_free_p = colour_free_p

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.data["label"])

    def __getitem__(self, i: int) -> dict:
        import torch

        from houseditto.data.datasets import colour_free
        from houseditto.pipeline.verifier import sample_crop

        rng = np.random.default_rng([self.seed, self.epoch, i])
        crop = self.data["crops"][i, :self.data["n_points"][i]].astype(np.float32)
        if self.augment:
            crop = crop[rng.random(len(crop)) >= rng.uniform(0, 0.2)] if len(crop) > 16 else crop
            crop = sample_crop(crop, self.n_points, rng)
            a = rng.uniform(-self.yaw_rad, self.yaw_rad)
            c, s = np.cos(a), np.sin(a)
            x, y = crop[:, 0].copy(), crop[:, 1] * (-1.0 if rng.random() < 0.5 else 1.0)
            crop[:, 0], crop[:, 1] = c * x - s * y, s * x + c * y
            crop[:, :3] += np.clip(rng.normal(0, 0.003, (len(crop), 3)), -0.009, 0.009)
            if rng.random() < self.colour_free_p:
                crop[:, 3:6] = colour_free(crop[:, 3:6], rng)
        else:
            crop = sample_crop(crop, self.n_points, rng)
        return {"crop": torch.from_numpy(crop.astype(np.float32)),
                "normal_z": torch.tensor(float(self.data["normal_z"][i])),
                "label": torch.tensor(float(self.data["label"][i]))}
