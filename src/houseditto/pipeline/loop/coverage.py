"""Coverage: the fronts nobody scored, tried anyway.

The affordance map and the verifier are learned, and a scene unlike their training can leave fronts
without a single hotspot. After the hotspots, the loop therefore proposes places from geometry alone:
the scan (thinned to ``voxel_m``) is cut into *planar regions* — neighbours within ``link_m`` whose
normals agree within ``normal_deg`` and that lie within ``plane_m`` of each other's plane — and each
region of a front's size (``min_area_m2`` to ``max_area_m2``; not at floor level) is cut into *tiles*
of at most ``tile_m`` across (a row of coplanar doors is one region, a tile per door or so). Each tile
offers four grasps: its best-scored point, then points ``edge_inset_m`` inside its right, top and left
edges (handles sit near the edge opposite a hinge, and a drawer or lid is pulled by its top or front
edge; a tile may hold a door and the drawer above it). With a verifier, every grasp is scored by it
(``verifier_prior``: its second look generalises to unseen scenes better than the map's) and a tile's
grasps go best first. Tiles are tried in passes, best score first (fronts before upward-facing tops on
a tie; the test-time re-ranking reorders them as outcomes come): every tile's first grasp, then every
tile's next, up to ``tries_per_tile`` each; a grasp on a found part or close to a failed try facing
its way is skipped, and one on a plane where tries moved nothing is discounted, and skipped unless
the verifier is sure of it (:mod:`~houseditto.pipeline.loop.regions`). The phase ends when every
tile is tried, after ``max_tries``, after ``patience`` tries in a row found no new part, or when the
next grasp's (discounted) score falls below ``min_score``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from houseditto.pipeline.hotspots import Hotspot


@dataclass(frozen=True)
class CoverageConfig:
    """The coverage phase (metres, degrees, counts); ``enabled=False`` stops the loop after the hotspots."""

    enabled: bool = True
    """Try the planar regions after the hotspots."""
    voxel_m: float = 0.025
    """The scan is thinned to this before regions are grown (the training scans' voxel)."""
    link_m: float = 0.04
    """Points closer than this are neighbours (about 1.5 voxels)."""
    normal_deg: float = 20.0
    """Neighbours belong to one plane when their normals agree within this angle ..."""
    plane_m: float = 0.01
    """... and each lies within this distance of the other's plane (a front 2 cm proud of its carcass is apart)."""
    normal_neighbours: int = 12
    """Neighbours in each point's normal fit."""
    max_curvature: float = 0.02
    """Points whose neighbourhood bends more than this (surface variation, 0 on a plane) are creases
    and corners: they join no region, so a front does not grow round its edge into the carcass or floor."""
    min_area_m2: float = 0.012
    """Smaller regions (a handle, a strip of carcass edge) are not fronts."""
    max_area_m2: float = 3.0
    """Larger regions (walls, the floor) are not fronts."""
    floor_m: float = 0.05
    """Regions centred within this height of the scan's floor are the floor (or its edge) (m)."""
    tile_m: float = 0.4
    """Regions wider or taller than this are cut into tiles of at most this size."""
    min_tile_points: int = 12
    """Tiles with fewer points (at ``voxel_m``) are dropped."""
    edge_inset_m: float = 0.05
    """Edge grasps lie this far inside the tile's edge."""
    tries_per_tile: int = 4
    """At most this many tries per tile (it offers four grasps): in passes, every tile's first grasp,
    then every tile's second, ..."""
    max_tries: int = 150
    """The coverage phase stops after this many tries in all (≈ 3 minutes of a 2-core machine)."""
    patience: int = 0
    """The coverage phase stops after this many of its tries in a row found no new part (0: never; on
    val and the validation source it costs more parts than ``min_score`` for the same tries)."""
    min_score: float = 0.25
    """The coverage phase stops when the next grasp's (adapted) score is below this (0: never), once
    the loop has found a part (before that, ``min_score_no_part``); only on scores that are the
    verifier's probabilities (a map that scores everything low is the case the phase exists for, so
    map-scored tiles are tried to ``max_tries``). Chosen on val apartments 0–3 and the validation
    source by replaying stricter rules on runs stopped at 0.1 (``benchmarks/stop_rules.py``,
    ``results/generalisation/stop_rules/stop_0.1``, with ``min_score_no_part``): against 0.1, tries
    per true part 4.19 → 3.09 and 3.57 → 2.86, discovery recall 0.940 → 0.926 and 0.894 → 0.874
    (estimated); 0.2 kept one more part of the validation source, at 3.09 tries per part."""
    min_score_no_part: float = 0.1
    """The stop score while the loop has found no part in the scene: there the verifier has not yet
    been right once, and a small cabinet whose hotspot phase found nothing (validation source
    scene_00: its part at a grasp scored 0.20, after two scored 0.58 and 0.53 had failed) would
    otherwise be left with nothing found."""
    min_score_rough: float = 0.05
    """``min_score`` on a rough scan (one the smoothing stage smoothed: a noisy sensor), whose grasps
    the verifier, trained on exact renders, scores lower (the first coverage grasp of validation
    source scenes 03, 04, 06 and 08 at 0.51–0.73 at ``depth-5mm``, 0.64–0.95 noiseless). Replayed on
    that source's ``depth-5mm`` runs with no stop rule (``benchmarks/stop_rules.py``): at 0.25 the
    phase keeps discovery recall 0.651 at 4.32 tries per true part, at 0.05 0.723 at 5.27, run to
    its end 0.723 at 5.53."""
    verifier_prior: bool = True
    """With a verifier, every grasp is scored by it (the probability that pulling there moves a part)
    and the tiles go in order of their best grasp; off, or without one, the map's score."""
    skip_failure_m: float = 0.08
    """A grasp this close to a failed try facing its way is skipped (the same place, pulled again)."""
    up_cos: float = 0.7
    """A normal whose z exceeds this faces up (a lid, a counter, the floor); below −this, down."""

    def stop_score(self, found_a_part: bool) -> float:
        """The score below which the phase stops: ``min_score`` once the loop has found a part, the
        lower of it and ``min_score_no_part`` before."""
        return self.min_score if found_a_part else min(self.min_score, self.min_score_no_part)


@dataclass(frozen=True)
class Tile:
    """A piece of a planar region: its ``grasps`` best first, ``centre`` (3,) m and ``score`` (its best
    grasp's); ``calibrated``: the scores are the verifier's probabilities (:func:`with_grasp_scores`),
    not the map's, so ``min_score`` may stop the phase on them."""

    grasps: tuple[Hotspot, ...]
    centre: np.ndarray
    score: float
    calibrated: bool = False


def planar_regions(xyz: np.ndarray, normals: np.ndarray, cfg: CoverageConfig,
                   curvature: np.ndarray | None = None) -> np.ndarray:
    """(N,) region label of every point (connected components of the plane-agreement graph; points
    bending more than ``max_curvature`` link to nothing)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    pairs = cKDTree(xyz).query_pairs(cfg.link_m, output_type="ndarray")
    if len(pairs) == 0:
        return np.arange(len(xyz))
    if curvature is not None:
        flat = curvature <= cfg.max_curvature
        pairs = pairs[flat[pairs[:, 0]] & flat[pairs[:, 1]]]
    i, j = pairs[:, 0], pairs[:, 1]
    same = np.abs(np.einsum("ni,ni->n", normals[i], normals[j])) > np.cos(np.deg2rad(cfg.normal_deg))
    gap = xyz[j] - xyz[i]
    same &= np.abs(np.einsum("ni,ni->n", gap, normals[i])) < cfg.plane_m
    same &= np.abs(np.einsum("ni,ni->n", gap, normals[j])) < cfg.plane_m
    graph = coo_matrix((np.ones(int(same.sum())), (i[same], j[same])), shape=(len(xyz), len(xyz)))
    return connected_components(graph, directed=False)[1]


def _in_plane_axes(normal: np.ndarray, cfg: CoverageConfig) -> tuple[np.ndarray, np.ndarray]:
    """(across, up) unit axes of a plane: for a front, horizontal and vertical; for a lid, two horizontals."""
    if abs(normal[2]) > cfg.up_cos:
        across = np.cross([0.0, 1.0, 0.0], normal)
    else:
        across = np.cross([0.0, 0.0, 1.0], normal)
    across /= np.linalg.norm(across)
    return across, np.cross(normal, across)


@dataclass(frozen=True)
class PlanarRegions:
    """The scan thinned to ``voxel_m`` and cut into planar regions: ``xyz`` (V, 3) m, unit ``normals``
    (V, 3) turned towards the eyes, and each voxel's region ``labels`` (V,) (:func:`planar_regions`)."""

    xyz: np.ndarray
    normals: np.ndarray
    labels: np.ndarray

    @cached_property
    def sizes(self) -> np.ndarray:
        """(regions,) voxels per region label."""
        return np.bincount(self.labels)


def scan_regions(scan_xyz: np.ndarray, eyes: np.ndarray, cfg: CoverageConfig) -> PlanarRegions | None:
    """The planar regions of a scan (N, 3) m seen from ``eyes`` (V, 3); None when it thins to fewer
    voxels than a normal fit needs."""
    from houseditto.geometry import estimate_normals
    from houseditto.sim.camera import voxel_downsample
    from houseditto.types import PointCloud

    vox = voxel_downsample(PointCloud(scan_xyz, np.zeros_like(scan_xyz)), cfg.voxel_m).xyz.astype(np.float64)
    if len(vox) < cfg.normal_neighbours:
        return None
    normals, curvature = estimate_normals(vox, eyes, k=cfg.normal_neighbours, with_curvature=True)
    return PlanarRegions(vox, normals, planar_regions(vox, normals, cfg, curvature))


def region_tiles(regions: PlanarRegions, scores: np.ndarray, cfg: CoverageConfig) -> list[Tile]:
    """The tiles of every front-sized planar region (module docstring), best map score first;
    ``scores`` (V,) the map's on the regions' voxels."""
    xyz, normals, labels = regions.xyz, regions.normals, regions.labels
    floor = xyz[:, 2].min() + cfg.floor_m
    cell_area = cfg.voxel_m ** 2
    tiles = []
    for lab in np.flatnonzero(regions.sizes * cell_area >= cfg.min_area_m2):
        idx = np.flatnonzero(labels == lab)
        n = normals[idx].mean(axis=0)
        n /= max(np.linalg.norm(n), 1e-9)
        centre = xyz[idx].mean(axis=0)
        if len(idx) * cell_area > cfg.max_area_m2 or n[2] < -cfg.up_cos or centre[2] < floor:
            continue
        across, up = _in_plane_axes(n, cfg)
        uv = np.stack([(xyz[idx] - centre) @ across, (xyz[idx] - centre) @ up], 1)
        lo, hi = uv.min(axis=0), uv.max(axis=0)
        cuts = np.maximum(np.ceil((hi - lo) / cfg.tile_m), 1).astype(int)
        cell = np.minimum(((uv - lo) / (hi - lo + 1e-9) * cuts).astype(int), cuts - 1)
        for key in np.unique(cell[:, 0] * cuts[1] + cell[:, 1]):
            inside = idx[cell[:, 0] * cuts[1] + cell[:, 1] == key]
            if len(inside) >= cfg.min_tile_points:
                tiles.append(_tile(xyz, normals, scores, inside, across, up, cfg))
    return _ordered(tiles, cfg)


def _ordered(tiles: list[Tile], cfg: CoverageConfig) -> list[Tile]:
    """Best score first; fronts before upward-facing tops on a tie."""
    return sorted(tiles, key=lambda t: (-t.score, abs(t.grasps[0].normal[2]) > cfg.up_cos))


def with_grasp_scores(tiles: list[Tile], scores: np.ndarray, cfg: CoverageConfig) -> list[Tile]:
    """``tiles`` whose grasps carry ``scores`` (one per grasp, in the tiles' order, e.g. the verifier's),
    each tile's grasps best first and the tiles in order of their best."""
    from dataclasses import replace

    out, at = [], 0
    for t in tiles:
        s = np.asarray(scores[at:at + len(t.grasps)], np.float64)
        at += len(t.grasps)
        grasps = tuple(replace(t.grasps[i], score=float(s[i])) for i in np.argsort(-s, kind="stable"))
        out.append(Tile(grasps, t.centre, float(s.max()), calibrated=True))
    return _ordered(out, cfg)


def _tile(xyz, normals, scores, idx, across, up, cfg: CoverageConfig) -> Tile:
    """A tile's grasps: its best-scored point, then inside its right, top and left edges (at mid-height or
    mid-width), all facing the tile's plane normal (a point near an edge has a normal fitted across the
    corner)."""
    pts = xyz[idx]
    centre = pts.mean(axis=0)
    plane = np.linalg.svd(pts - centre, full_matrices=False)[2][-1]
    plane = plane if plane @ normals[idx].sum(axis=0) >= 0 else -plane
    uv = np.stack([(pts - centre) @ across, (pts - centre) @ up], 1)
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    mid = (lo + hi) / 2
    targets = [(hi[0] - cfg.edge_inset_m, mid[1]), (mid[0], hi[1] - cfg.edge_inset_m),
               (lo[0] + cfg.edge_inset_m, mid[1])]
    picks = [int(np.argmax(scores[idx]))] + [int(np.argmin(np.linalg.norm(uv - t, axis=1))) for t in targets]
    picks = list(dict.fromkeys(picks))  # distinct, in order
    grasps = tuple(Hotspot(pts[k].astype(np.float64), plane.astype(np.float64), float(scores[idx[k]]), int(idx[k]))
                   for k in picks)
    return Tile(grasps, centre.astype(np.float64), float(scores[idx].max()))


def coverage_tiles(scan_xyz: np.ndarray, scores: np.ndarray, eyes: np.ndarray, cfg: CoverageConfig,
                   regions: PlanarRegions | None = None) -> list[Tile]:
    """Tiles of a scan (N, 3) m with its affordance ``scores`` (N,), seen from ``eyes`` (V, 3); the
    grasps' ``index`` refers to the thinned scan, their ``score`` is the map's there. ``regions``: the
    scan's :func:`scan_regions` when already computed."""
    from scipy.spatial import cKDTree

    regions = regions if regions is not None else scan_regions(scan_xyz, eyes, cfg)
    if regions is None:
        return []
    vox_scores = np.asarray(scores, np.float64)[cKDTree(scan_xyz).query(regions.xyz)[1]]
    return region_tiles(regions, vox_scores, cfg)
