"""``houseditto mine``: the robot tries its own hotspots on training scenes — hard examples.

Random tries (``houseditto collect``) label where pulling works at random surface points. A model
trained on them still scores look-alike static surfaces — a sliding wardrobe's fixed panel, a
fridge's side, a counter's front — as high as real fronts, because random tries rarely land on
exactly those. Mining runs a model over each stored training scan, takes its point-NMS hotspots
(the system's settings), pulls each from the scanned state in the paper's three directions (the
collector's own pull and labelling code), and stores the outcomes as extra tried points of that
scene; ``houseditto train affordance --mined DIR`` fine-tunes on both. Only pull outcomes are
needed, no renders: a scene costs one whole-scan prediction and a few hundred pulls.

Layout::

    DIR/config.json                  dataset, weights (+ SHA256), NMS settings (a resume must match)
    DIR/shards/scene_0000012.npz     try_index (into the stored scan), try_normal, try_score, try_label
    DIR/shards/scene_0000012.json    its summary; written after the .npz, so its presence = done
    DIR/failures/scene_0000013.json  why a scene was skipped
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from functools import cache
from pathlib import Path

import numpy as np

from houseditto.data.collect import SceneOutcome, ensure_config, record_failure, run_scenes
from houseditto.data.storage import dataset_seeds, done_seeds, load_shard, read_manifest, shard_stem
from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_save_npz, atomic_write_json
from houseditto.pipeline.hotspots import NMSConfig
from houseditto.weights import packaged


@dataclass(frozen=True)
class MineConfig:
    """Where the hard examples come from."""

    data: str = "data/train"
    """A dataset folder written by ``houseditto collect`` whose stored scans are mined."""
    weights: str = packaged("affordance.pt")
    """The affordance weights whose hotspots are tried."""
    nms: NMSConfig = field(default_factory=NMSConfig)
    """Point NMS that turns the model's map into hotspots."""
    threads: int = 1
    """Torch threads per worker process."""


def collect_config_of(data_root: str | Path):
    """The :class:`~houseditto.data.exploration.CollectConfig` a dataset was collected with (its pull
    distance, directions, thresholds and scan cameras), read from its ``config.json``."""
    from houseditto.data.exploration import CollectConfig
    from houseditto.sim.sensing import ScanConfig
    from houseditto.weights import config_from_dict

    path = Path(data_root) / "config.json"
    try:
        c = json.loads(path.read_text())["collect"]
    except (OSError, ValueError, KeyError):
        raise InputFileError(path, "missing or unreadable; not a dataset written by `houseditto collect`") from None
    return replace(config_from_dict(CollectConfig, {k: v for k, v in c.items() if k not in ("scan", "observe")}),
                   scan=config_from_dict(ScanConfig, c["scan"]))


@cache
def cached_affordance_model(path: str):
    """The affordance model at ``path``, loaded (and checksummed) once per worker process."""
    from houseditto.models.affordance import AffordanceNet

    return AffordanceNet.from_checkpoint(path)


def mine_scene(seed: int, cfg: MineConfig) -> dict:
    """Hotspots of ``cfg.weights`` on the stored scan of scene ``seed`` and the outcome of pulling each."""
    import tempfile

    import torch

    from houseditto.assets.apartment import write_apartment
    from houseditto.assets.scene_spec import load_scene
    from houseditto.data.exploration import pull_labels, pull_points
    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import find_hotspots
    from houseditto.sim.gripper import FloatingBallGripper, PullConfig
    from houseditto.sim.sensing import scan_viewpoints
    from houseditto.sim.world import PyBulletWorld
    from houseditto.types import PointCloud

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    collect_cfg = collect_config_of(cfg.data)
    z = load_shard(Path(cfg.data), seed)
    scores = predict_affordance(cached_affordance_model(cfg.weights), PointCloud(z["aff_xyz"], z["aff_rgb"]))
    with tempfile.TemporaryDirectory(prefix=f"hd_mine_{seed}_") as tmp:
        world = PyBulletWorld(load_scene(write_apartment(seed, tmp)))
        try:
            eyes = np.array([c.eye for c in scan_viewpoints(world, collect_cfg.scan)])
            hotspots = find_hotspots(z["aff_xyz"], scores, eyes, cfg.nms)
            idx = np.array([h.index for h in hotspots], np.int64)
            normals = np.array([h.normal for h in hotspots], np.float64).reshape(-1, 3)
            gripper = FloatingBallGripper(world, PullConfig(distance_m=collect_cfg.pull_m))
            outcome = pull_points(world, gripper, world.save_state(), z["aff_xyz"][idx].astype(np.float64),
                                  normals, collect_cfg)
            labels = pull_labels(outcome, world.joints, collect_cfg)
        finally:
            world.close()
    return {"try_index": idx.astype(np.int32), "try_normal": normals.astype(np.float32),
            "try_score": np.array([h.score for h in hotspots], np.float32), "try_label": labels.astype(np.int8)}


def hotspot_shard_job(root: str, seed: int, compute, label_key: str) -> SceneOutcome:
    """Worker body shared by the hotspot collectors: ``compute()`` → arrays, written as the scene's
    shard (``.npz``, then the ``.json`` summary that marks it done), or why it failed."""
    root_p = Path(root)
    stem = shard_stem(seed)
    try:
        arrays = compute()
        atomic_save_npz(root_p / "shards" / f"{stem}.npz", **arrays)
        n, positives = len(arrays[label_key]), int(arrays[label_key].sum())
        atomic_write_json(root_p / "shards" / f"{stem}.json", {"seed": seed, "hotspots": n, "positives": positives})
        return SceneOutcome(seed, True, f"{positives} of {n} hotspots moved a part")
    except Exception as exc:
        return record_failure(root_p, seed, exc)


def hotspot_totals(root: Path, seeds: list[int]) -> dict:
    """``{"scenes", "hotspots", "positives", "failed"}`` over the finished shards of ``seeds``."""
    done = sorted(done_seeds(root) & set(seeds))
    totals = {"scenes": len(done), "hotspots": 0, "positives": 0, "failed": len(seeds) - len(done)}
    for s in done:
        summary = json.loads((root / "shards" / f"{shard_stem(s)}.json").read_text())
        totals["hotspots"] += summary["hotspots"]
        totals["positives"] += summary["positives"]
    return totals


def mine_one(root: str, seed: int, cfg: MineConfig) -> SceneOutcome:
    """Worker entry point: mine one scene and write its shard, or record why it failed."""
    return hotspot_shard_job(root, seed, lambda: mine_scene(seed, cfg), "try_label")


def mine(out: str | Path, cfg: MineConfig, scenes: range | None = None, workers: int = 2,
         progress: bool = True) -> dict:
    """Mine the dataset's scenes (``scenes``: positions in its shard list; default all) into ``out``,
    resumably; returns the totals ``{"scenes", "hotspots", "positives", "failed"}``. Seeds of the sealed
    test split are refused."""
    from houseditto.assets.splits import check_not_sealed
    from houseditto.models.affordance import AffordanceNet
    from houseditto.weights import sha256_of

    AffordanceNet.from_checkpoint(cfg.weights)  # a missing, corrupt or mismatched file fails here, once
    root = Path(out)
    seeds = dataset_seeds(cfg.data)
    seeds = seeds if scenes is None else seeds[scenes.start:scenes.stop]
    check_not_sealed(seeds, f"mine {out}")
    config = {"data": str(Path(cfg.data).resolve()), "weights": Path(cfg.weights).name,
              "weights_sha256": sha256_of(cfg.weights), "nms": asdict(cfg.nms),
              "thresholds": read_manifest(cfg.data)["thresholds"]}
    ensure_config(root, config, "these hard examples were mined from another dataset, model or NMS")
    run_scenes(mine_one, root, seeds, cfg, workers, "mine", progress)
    return hotspot_totals(root, seeds)


def load_mined(roots, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(indices into scene ``seed``'s stored scan, labels) mined for it in any of ``roots`` (empty
    when none)."""
    idx, lab = [np.zeros(0, np.int64)], [np.zeros(0, np.int8)]
    for root in roots:
        path = Path(root) / "shards" / f"{shard_stem(seed)}.npz"
        if path.with_suffix(".json").is_file():
            try:
                z = np.load(path, allow_pickle=False)
                idx.append(z["try_index"].astype(np.int64))
                lab.append(z["try_label"].astype(np.int8))
            except (OSError, ValueError, KeyError) as exc:
                raise InputFileError(path, f"unreadable mined shard ({exc.__class__.__name__})") from None
    return np.concatenate(idx), np.concatenate(lab)
