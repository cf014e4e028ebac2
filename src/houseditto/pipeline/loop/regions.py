"""Static planes: the loop's memory of the planar regions where pulling moved nothing.

A cabinet's side panel, its back or a worktop is one rigid plane, and a large one offers many
candidates (a hotspot per NMS radius, several coverage tiles of four grasps each): on the validation
source four in five tries were spent on such surfaces. Every candidate is placed on the planar region
(:func:`~houseditto.pipeline.loop.coverage.scan_regions`) of its nearest voxel — within ``snap_m``,
the voxel's normal facing the candidate's way within ``snap_deg``, the region at least
``min_voxels`` large; else on none. Each try on a region that moved nothing, while none there moved
a part, is evidence that the plane is static: a candidate's score ``s`` (the verifier's probability
that pulling there moves a part) becomes, after ``k`` such failures on its region,

    s' = s · r^k / (s · r^k + 1 − s),     r = ``failure_rate``

(Bayes' rule, ``r`` the chance that a try on a movable part's plane fails), and a candidate whose
``s'`` is below ``min_score`` is skipped, in both phases: after one failure, a candidate the verifier
is sure of (0.9) is still tried, one it doubts (0.3) is not. A region where some try moved a part is
never discounted (a row of coplanar fronts is one region), and a try that could not grasp (no room
for the gripper) says nothing about the surface.

A try speaks only for the candidates of its region that face its way (normals within ``facing_deg``):
a region grows by neighbours whose normals agree, so on a smoothed (noisy) scan, whose corners are
rounded, one region can run from a fridge's door round the corner onto its side panel; the door's
success then spared every candidate on the side. On a flat region all candidates face one way and
nothing changes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop.coverage import PlanarRegions


@dataclass(frozen=True)
class RegionConfig:
    """When a planar region counts as static (metres, degrees, counts)."""

    enabled: bool = True
    """Discount (and skip) the candidates of planes where pulling moved nothing."""
    failure_rate: float = 0.1
    """The chance that a try on a movable part's plane moves nothing (a pull beside the hinge, a
    blocked direction): on the validation source about one try in ten on a part that was found failed."""
    min_score: float = 0.1
    """A candidate whose discounted score is below this is skipped (the coverage phase's stop score)."""
    snap_m: float = 0.03
    """A candidate lies on the region of the nearest voxel within this distance (m; the voxels are
    the coverage phase's 2.5 cm) ..."""
    snap_deg: float = 30.0
    """... whose normal faces the candidate's way within this angle (degrees) ..."""
    min_voxels: int = 12
    """... in a region of at least this many voxels (smaller ones are creases, handles and strips of
    edge, not panels)."""
    facing_deg: float = 60.0
    """A try speaks for the candidates of its region whose normals are within this angle of its own
    (degrees; module docstring): a panel round a corner faces 90° away, while a smoothed scan's
    normals on one front scatter by tens of degrees."""


class RegionMemory:
    """What the loop's tries say of the planar regions of ``regions`` (module docstring); without
    regions, or not ``enabled``, no candidate is ever discounted."""

    def __init__(self, regions: PlanarRegions | None, cfg: RegionConfig = RegionConfig()):
        from scipy.spatial import cKDTree

        self.cfg = cfg
        self.regions = regions if cfg.enabled else None
        self.tree = cKDTree(self.regions.xyz) if self.regions is not None and len(self.regions.xyz) else None
        self._tries: dict[int, list[tuple[np.ndarray, bool]]] = {}  # region → (normal, moved) per try
        self._cos = np.cos(np.deg2rad(cfg.snap_deg))
        self._facing_cos = np.cos(np.deg2rad(cfg.facing_deg))
        self._labels: dict[bytes, int] = {}

    def region_of(self, h: Hotspot) -> int:
        """The region ``h`` lies on, or −1 (module docstring); looked up once per candidate."""
        if self.tree is None:
            return -1
        point, normal = np.asarray(h.point, np.float64), np.asarray(h.normal, np.float64)
        key = point.tobytes() + normal.tobytes()
        if key not in self._labels:
            gap, i = self.tree.query(point)
            label = int(self.regions.labels[i])
            snapped = gap <= self.cfg.snap_m and float(self.regions.normals[i] @ normal) >= self._cos \
                and self.regions.sizes[label] >= self.cfg.min_voxels
            self._labels[key] = label if snapped else -1
        return self._labels[key]

    def failures_under(self, h: Hotspot) -> int:
        """Tries that moved nothing on ``h``'s region facing ``h``'s way, none of those there having
        moved a part (0 off every region; module docstring)."""
        label = self.region_of(h)
        if label < 0:
            return 0
        normal = np.asarray(h.normal, np.float64)
        facing = [moved for n, moved in self._tries.get(label, ()) if float(n @ normal) >= self._facing_cos]
        return 0 if any(facing) else len(facing)

    def discounted(self, h: Hotspot, score: float) -> float:
        """``score`` of ``h`` discounted by the failures on its region (module docstring)."""
        return self._after_failures(float(score), self.failures_under(h))

    def spent(self, h: Hotspot, score: float | None = None) -> bool:
        """Whether ``h`` (its ``score``; default its own) is skipped: discounted below ``min_score``."""
        k = self.failures_under(h)
        return k > 0 and self._after_failures(float(h.score if score is None else score), k) < self.cfg.min_score

    def _after_failures(self, score: float, k: int) -> float:
        """Bayes' rule: ``score`` after ``k`` failures on its region (module docstring)."""
        if not k:
            return score
        kept = score * self.cfg.failure_rate ** k
        return kept / max(kept + 1.0 - score, 1e-12)

    def record(self, h: Hotspot, moved: bool) -> None:
        """Record a try at ``h`` that grasped: whether its pulls moved a part."""
        label = self.region_of(h)
        if label >= 0:
            self._tries.setdefault(label, []).append((np.asarray(h.normal, np.float64), bool(moved)))

    @property
    def static_regions(self) -> int:
        """Regions where tries moved nothing and none moved a part."""
        return sum(1 for tries in self._tries.values() if not any(moved for _, moved in tries))
