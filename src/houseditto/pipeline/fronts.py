"""One front per free-standing object: the hotspots on its back and sides are not tried first.

A piece of furniture opens from one side. The verifier was trained on scenes whose only recessed
plinths, overhangs and panel seams were on fronts; the independent validation source builds them on
backs and sides too (plinths set back 3 cm there, units in rows with steps between them), and 125 of
the 148 misses among its first 50 hotspots per scene lay on the backs and sides of free-standing
objects (Table I's precision at N 0.58). The scan says which way each object faces without any
learning: the side its best hotspot is on.

The scan above the floor (higher than ``floor_m`` over its ``floor_percentile``-th height percentile,
thinned to ``voxel_m``) is cut into connected groups (points within ``link_m``). A group that reaches
``wall_m`` above the floor is joined to the room's walls, where fronts face every way, and is left
alone. In every other group the hotspots facing sideways (horizontal part of the normal ≥
``sideways_min``) whose horizontal normal is more than ``max_turn_deg`` from that of the group's
best-scored sideways hotspot are dropped from the hotspot list; those facing up (lids) stay. The
coverage phase still tiles every face (:mod:`~houseditto.pipeline.loop.coverage`), so an object with
fronts on two sides is still explored there — after its best side's hotspots, not before.

The rule trusts the verifier's best score to say which side that is, and only where it says so
clearly: a group whose best hotspot on another face scores within ``min_lead`` of the front's best is
left alone. In a noisy scan the verifier scores backs as high as fronts (validation source at depth σ
10 mm: scene_05's kitchen, its back's best 0.96 against its front's 0.95; at 5 mm scene_06's
refrigerator, 0.92 on its side and on its doors), and a front picked on such a lead dropped every
hotspot of the true front (10 mm: of the verified hotspots on movable parts over the ten scenes, 147
without the rule, 68 left by it, 142 with this lead; parts found 78 → 66).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from houseditto.pipeline.hotspots import Hotspot

if TYPE_CHECKING:
    from scipy.spatial import cKDTree


@dataclass(frozen=True)
class FrontConfig:
    """The one-front rule (metres, degrees); ``enabled=False`` keeps every hotspot."""

    enabled: bool = True
    """Drop the hotspots on the other faces of a free-standing object."""
    floor_percentile: float = 1.0
    """The floor's height is this percentile of the scan's heights (robust to a few noisy points below it)."""
    floor_m: float = 0.05
    """Points lower than this above the floor are the floor, which links every object (m)."""
    voxel_m: float = 0.025
    """The scan is thinned to this before it is grouped (m; the coverage phase's voxel)."""
    link_m: float = 0.06
    """Points closer than this belong to one group (m: about two voxels, so a 1–6 mm gap between
    fronts or a plinth's recess does not split an object, and 10 cm of floor between two objects does)."""
    wall_m: float = 2.5
    """A group reaching this high above the floor is joined to walls (m: above the tallest furniture,
    2.4 m wardrobes, below a room's ceiling, 2.6 m)."""
    sideways_min: float = 0.5
    """A hotspot faces sideways when its normal's horizontal part is at least this long (within 60° of horizontal)."""
    max_turn_deg: float = 45.0
    """A sideways hotspot is on the object's front when its horizontal normal is within this of the
    front's (deg: a front's hotspots agree within a few degrees, a side is 90° off)."""
    min_lead: float = 0.05
    """The front's best hotspot must outscore every hotspot on the group's other faces by this
    (verifier score), else the group is left alone (the module docstring's noisy scans: a lead of
    0.00–0.03; noiseless, where the rule was right, mostly more)."""


@dataclass(frozen=True)
class ObjectGroups:
    """The scan above the floor, thinned and cut into connected groups: ``points`` (M, 3) m, their
    group ``labels`` (M,), whether each group is ``free`` standing (G,) bool, and ``tree``, the
    points' KD-tree."""

    points: np.ndarray
    labels: np.ndarray
    free: np.ndarray
    tree: cKDTree | None

    def of(self, xyz: np.ndarray) -> np.ndarray:
        """The group (K,) of each point of ``xyz`` (K, 3) m: that of the nearest thinned point."""
        return self.labels[self.tree.query(np.asarray(xyz, np.float64).reshape(-1, 3))[1]]


def object_groups(xyz: np.ndarray, cfg: FrontConfig) -> ObjectGroups:
    """The scan ``xyz`` (N, 3) m grouped (module docstring); no points, no tree, when nothing stands
    above the floor."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    from houseditto.sim.camera import voxel_firsts

    floor = float(np.percentile(xyz[:, 2], cfg.floor_percentile))
    above = xyz[xyz[:, 2] > floor + cfg.floor_m]
    if len(above) == 0:
        return ObjectGroups(above, np.zeros(0, np.int64), np.zeros(0, bool), None)
    pts = above[voxel_firsts(above, cfg.voxel_m)]
    tree = cKDTree(pts)
    pairs = tree.query_pairs(cfg.link_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), bool), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts)))
    n, labels = connected_components(graph, directed=False)
    top = np.full(n, -np.inf)
    np.maximum.at(top, labels, pts[:, 2])
    return ObjectGroups(pts, labels, top < floor + cfg.wall_m, tree)


def one_front_per_object(xyz: np.ndarray, hotspots: list[Hotspot], cfg: FrontConfig) -> list[Hotspot]:
    """``hotspots`` (best first) on scan ``xyz`` (N, 3) m without those on the other faces of a
    free-standing object (module docstring); the order is kept."""
    if not cfg.enabled or not hotspots:
        return hotspots
    groups = object_groups(np.asarray(xyz, np.float64), cfg)
    if groups.tree is None:
        return hotspots
    group = groups.of(np.array([h.point for h in hotspots]))
    score = np.array([h.score for h in hotspots], np.float64)
    flat = np.array([[h.normal[0], h.normal[1]] for h in hotspots], np.float64)
    length = np.linalg.norm(flat, axis=1)
    sideways = length >= cfg.sideways_min
    flat = flat / np.maximum(length, 1e-9)[:, None]
    turn = np.cos(np.deg2rad(cfg.max_turn_deg))
    keep = np.ones(len(hotspots), bool)
    for g in np.unique(group[sideways]):
        if not groups.free[g]:
            continue
        faces = np.flatnonzero(sideways & (group == g))
        best = faces[np.argmax(score[faces])]
        elsewhere = faces[flat[faces] @ flat[best] < turn]
        if len(elsewhere) and score[best] - score[elsewhere].max() >= cfg.min_lead:
            keep[elsewhere] = False
    return [h for h, k in zip(hotspots, keep) if k]
