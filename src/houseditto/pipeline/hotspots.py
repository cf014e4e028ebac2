"""Point non-maximum suppression: affordance map → interaction hotspots with surface normals.

Take the best-scoring point, keep it, suppress every point within ``radius_m``, repeat while scores
stay ≥ ``min_score`` (reference: 0.5). Normals come from the cloud (PCA of neighbours, flipped
towards the cameras that saw it) and give the pull directions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from houseditto.io_utils import atomic_write_json

HOTSPOTS_FORMAT_VERSION = 1
JSON_DIGITS = 5
"""Decimals kept for coordinates and scores in ``hotspots.json`` (10 µm, far below the scan's voxel)."""


@dataclass(frozen=True)
class NMSConfig:
    """Point non-maximum suppression on an affordance map."""

    min_score: float = 0.5
    """Points scoring below this are never hotspots (the reference's threshold)."""
    radius_m: float = 0.15
    """Every point within this of a kept hotspot is suppressed (m)."""
    max_hotspots: int = 200
    """Stop after keeping this many hotspots."""


@dataclass(frozen=True)
class Hotspot:
    """``point`` (3,) m and ``normal`` (3,) unit, world frame; ``score`` in [0, 1]; ``index`` into the cloud."""

    point: np.ndarray
    """(3,) float64 position (m, world frame)."""
    normal: np.ndarray
    """(3,) unit surface normal pointing out of the surface, towards the cameras (world frame)."""
    score: float
    """Affordance (or, once verified, the verifier's) probability in [0, 1]."""
    index: int
    """Index of the point in the cloud it was found on."""


def point_nms(xyz: np.ndarray, scores: np.ndarray, cfg: NMSConfig = NMSConfig()) -> np.ndarray:
    """Indices of the kept points, best first."""
    from scipy.spatial import cKDTree

    order = np.argsort(-scores, kind="stable")
    order = order[scores[order] >= cfg.min_score]
    tree = cKDTree(xyz)
    alive = np.ones(len(xyz), bool)
    kept = []
    for i in order:
        if not alive[i]:
            continue
        kept.append(int(i))
        if len(kept) >= cfg.max_hotspots:
            break
        alive[tree.query_ball_point(xyz[i], cfg.radius_m)] = False
    return np.array(kept, dtype=np.int64)


def find_hotspots(xyz: np.ndarray, scores: np.ndarray, eyes: np.ndarray, cfg: NMSConfig = NMSConfig()) -> list[Hotspot]:
    from houseditto.geometry import estimate_normals

    keep = point_nms(xyz, scores, cfg)
    if len(keep) == 0:
        return []
    normals = estimate_normals(xyz, eyes, at=keep)
    return [Hotspot(xyz[i].astype(np.float64), n, float(scores[i]), int(i)) for i, n in zip(keep, normals)]


def save_hotspots(path: str | Path, hotspots: list[Hotspot], source: str, cfg: NMSConfig,
                  verifier: str | None = None) -> None:
    """``verifier``: the verifier weights that kept these hotspots (their scores are then its own)."""
    atomic_write_json(path, {
        "format_version": HOTSPOTS_FORMAT_VERSION, "units": "m", "frame": "world, z up", "source": source,
        "nms": {"min_score": cfg.min_score, "radius_m": cfg.radius_m},
        "score": "verifier" if verifier else "affordance", "verifier": verifier and Path(verifier).name,
        "hotspots": [{"point": [round(float(v), JSON_DIGITS) for v in h.point],
                      "normal": [round(float(v), JSON_DIGITS) for v in h.normal],
                      "score": round(h.score, JSON_DIGITS), "index": h.index} for h in hotspots]})
