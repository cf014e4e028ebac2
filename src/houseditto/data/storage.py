"""On-disk datasets: one directory with ``config.json``, ``manifest.json`` and one shard per scene.

Layout::

    DIR/config.json                   the CollectConfig and split (written first; a resume must match)
    DIR/shards/scene_0000012.npz      arrays of one scene (compressed)
    DIR/shards/scene_0000012.json     its summary; written after the .npz, so its presence = done
    DIR/failures/scene_0000013.json   why a scene was skipped (simulation blow-up, unloadable asset)
    DIR/manifest.json                 format_version, code version, split, seeds, thresholds, counts

Shard arrays: ``aff_*`` the scene scan and the tries (scan xyz stored as uint16 millimetres above
``aff_origin``, rgb as uint8); ``art_*`` the articulation samples, clouds concatenated with
``art_before_offsets`` / ``art_after_offsets`` (S + 1,) delimiting sample ``i``.
The manifest is a pure function of the shards, so a resumed run writes the same manifest.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np

from houseditto.errors import InputFileError
from houseditto.io_utils import atomic_save_npz, atomic_write_json

DATASET_FORMAT_VERSION = 1
_SAMPLE_SCALARS = ("kind", "part", "category", "object_index", "joint_name", "joint_type", "state",
                   "state_before", "pull_m", "stalled")
_SAMPLE_VECTORS = ("axis", "pivot", "centre", "normal", "pull_direction", "contact_before", "contact_after")


def shard_stem(seed: int) -> str:
    return f"scene_{seed:07d}"


def write_shard(root: Path, seed: int, result: dict) -> dict:
    """Write one scene's arrays then its summary (atomic each); returns the summary."""
    a = result["affordance"]
    origin = np.floor(a["xyz"].min(axis=0) * 1000.0) / 1000.0
    mm = np.round((a["xyz"] - origin) * 1000.0)
    if mm.max() > np.iinfo(np.uint16).max:
        raise ValueError(f"scene {seed} spans more than 65 m; cannot quantise")
    arrays = {
        "format_version": np.array(DATASET_FORMAT_VERSION),
        "aff_origin": origin.astype(np.float64), "aff_xyz_mm": mm.astype(np.uint16),
        "aff_rgb": np.round(a["rgb"] * 255).astype(np.uint8),
        "aff_object_index": a["object_index"].astype(np.int16), "aff_part_index": a["part_index"].astype(np.int16),
    }
    for k in ("try_index", "try_normal", "try_grasped", "try_part", "try_delta", "try_label"):
        arrays[f"aff_{k}"] = a[k]
    samples = result["articulation"]
    for side in ("before", "after"):
        sizes = [len(s[f"{side}_xyz"]) for s in samples]
        arrays[f"art_{side}_offsets"] = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        arrays[f"art_{side}_xyz"] = _cat([s[f"{side}_xyz"] for s in samples], (0, 3), np.float32)
        arrays[f"art_{side}_rgb"] = np.round(_cat([s[f"{side}_rgb"] for s in samples], (0, 3), np.float32)
                                             * 255).astype(np.uint8)
        arrays[f"art_{side}_mobile"] = _cat([s[f"{side}_mobile"] for s in samples], (0,), bool)
    for k in _SAMPLE_VECTORS:
        arrays[f"art_{k}"] = _cat([s[k][None] for s in samples], (0, 3), np.float32)
    for k in _SAMPLE_SCALARS:
        arrays[f"art_{k}"] = np.array([s[k] for s in samples])
    stem = shard_stem(seed)
    atomic_save_npz(root / "shards" / f"{stem}.npz", **arrays)
    summary = dict(result["info"])
    summary["samples_meta"] = [{"kind": s["kind"], "category": s["category"], "joint_type": s["joint_type"],
                                "state": round(float(s["state"]), 5)} for s in samples]
    joints = summary.pop("joints")
    summary["parts"] = [{"category": j["category"], "joint_type": j["joint_type"]} for j in joints]
    atomic_write_json(root / "shards" / f"{stem}.json", summary)
    return summary


def _cat(arrs, empty_shape, dtype) -> np.ndarray:
    return np.concatenate(arrs).astype(dtype) if arrs else np.zeros(empty_shape, dtype)


def done_seeds(root: Path) -> set[int]:
    return {int(p.stem.split("_")[1]) for p in (root / "shards").glob("scene_*.json")}


def load_summary(root: Path, seed: int) -> dict:
    return json.loads((root / "shards" / f"{shard_stem(seed)}.json").read_text())


def load_shard(root: Path, seed: int) -> dict:
    """Arrays of one scene, decoded (scan xyz back to float32 metres, rgb to [0, 1])."""
    path = root / "shards" / f"{shard_stem(seed)}.npz"
    try:
        z = dict(np.load(path, allow_pickle=False))
    except (OSError, ValueError) as exc:
        raise InputFileError(path, f"unreadable shard ({exc.__class__.__name__})") from None
    if int(z["format_version"]) != DATASET_FORMAT_VERSION:
        raise InputFileError(path, f"format_version {int(z['format_version'])} is not supported")
    z["aff_xyz"] = (z.pop("aff_xyz_mm").astype(np.float64) / 1000.0 + z["aff_origin"]).astype(np.float32)
    z["aff_rgb"] = z["aff_rgb"].astype(np.float32) / 255.0
    for side in ("before", "after"):
        z[f"art_{side}_rgb"] = z[f"art_{side}_rgb"].astype(np.float32) / 255.0
    return z


def build_manifest(root: Path, config: dict, split: str, seeds: list[int], code_version: str) -> dict:
    """Counts over the finished shards, in seed order (independent of how the run was scheduled)."""
    done = sorted(done_seeds(root) & set(seeds))
    failed = sorted(int(p.stem.split("_")[1]) for p in (root / "failures").glob("scene_*.json")
                    if int(p.stem.split("_")[1]) in set(seeds) and int(p.stem.split("_")[1]) not in done)
    tries = positives = samples = parts = 0
    per_category: Counter = Counter()
    for seed in done:
        s = load_summary(root, seed)
        tries += s["tries"]
        positives += s["positives"]
        samples += s["samples"]
        parts += len(s["parts"])
        per_category.update(m["category"] for m in s["samples_meta"])
    return {
        "format_version": DATASET_FORMAT_VERSION, "code_version": code_version, "split": split,
        "scene_seeds": {"requested": [min(seeds), max(seeds) + 1] if seeds else [], "done": len(done),
                        "failed": failed},
        "thresholds": {"revolute_deg": config["revolute_deg"], "prismatic_m": config["prismatic_m"]},
        "config": config,
        "counts": {"scenes": len(done), "movable_parts": parts, "tries": tries, "positive_tries": positives,
                   "articulation_samples": samples, "samples_per_category": dict(sorted(per_category.items()))},
        "shards": [shard_stem(s) for s in done],
    }


def read_manifest(root: str | Path) -> dict:
    path = Path(root) / "manifest.json"
    if not path.is_file():
        raise InputFileError(path, "no manifest; not a houseditto dataset (run `houseditto collect` first)")
    m = json.loads(path.read_text())
    if m.get("format_version") != DATASET_FORMAT_VERSION:
        raise InputFileError(path, f"format_version {m.get('format_version')!r} is not supported")
    return m


def dataset_seeds(root: str | Path) -> list[int]:
    """The scene seeds of a dataset's shards, in manifest order."""
    return [int(s.split("_")[1]) for s in read_manifest(root)["shards"]]


def write_manifest(root: Path, manifest: dict) -> None:
    atomic_write_json(root / "manifest.json", manifest)
