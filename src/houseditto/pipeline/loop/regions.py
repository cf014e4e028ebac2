"""Static planes: the loop's memory of the planar regions where pulling moved nothing.

A cabinet's side panel, its back or a worktop is one rigid plane, and a large one offers many
candidates (a hotspot per NMS radius, several coverage tiles of four grasps each): on the validation
source four in five tries were spent on such surfaces. Every candidate is placed on the planar region
(:func:`~houseditto.pipeline.loop.coverage.scan_regions`) of its nearest voxel — within ``snap_m``,
the voxel's normal facing the candidate's way within ``snap_deg``, the region at least
``min_voxels`` large; else on none. A region is *spent* once ``fail_limit`` tries on it moved nothing
while none on it moved a part: its remaining candidates are skipped, in both phases. A region where
some try moved a part is never spent (a row of coplanar fronts is one region), and a try that could
not grasp (no room for the gripper) says nothing about the surface.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop.coverage import PlanarRegions


@dataclass(frozen=True)
class RegionConfig:
    """When a planar region counts as static (metres, degrees, counts)."""

    fail_limit: int = 1
    """Tries on a region that moved nothing, none having moved a part there, after which its other
    candidates are skipped (0: never)."""
    snap_m: float = 0.03
    """A candidate lies on the region of the nearest voxel within this distance (m; the voxels are
    the coverage phase's 2.5 cm) ..."""
    snap_deg: float = 30.0
    """... whose normal faces the candidate's way within this angle (degrees) ..."""
    min_voxels: int = 12
    """... in a region of at least this many voxels (smaller ones are creases, handles and strips of
    edge, not panels)."""


class RegionMemory:
    """Which planar regions of ``regions`` the loop's tries found static (module docstring); without
    regions, or with ``fail_limit`` 0, no region is ever spent."""

    def __init__(self, regions: PlanarRegions | None, cfg: RegionConfig = RegionConfig()):
        from scipy.spatial import cKDTree

        self.cfg = cfg
        self.regions = regions if cfg.fail_limit > 0 else None
        self.tree = cKDTree(self.regions.xyz) if self.regions is not None and len(self.regions.xyz) else None
        self.failures: Counter = Counter()
        self.moved: Counter = Counter()
        self._cos = np.cos(np.deg2rad(cfg.snap_deg))

    def region_of(self, h: Hotspot) -> int:
        """The region ``h`` lies on, or −1 (module docstring)."""
        if self.tree is None:
            return -1
        gap, i = self.tree.query(np.asarray(h.point, np.float64))
        label = int(self.regions.labels[i])
        if gap > self.cfg.snap_m or float(self.regions.normals[i] @ h.normal) < self._cos \
                or self.regions.sizes[label] < self.cfg.min_voxels:
            return -1
        return label

    def spent(self, h: Hotspot) -> bool:
        """Whether ``h`` lies on a region the loop found static."""
        label = self.region_of(h)
        return label >= 0 and not self.moved[label] and self.failures[label] >= self.cfg.fail_limit

    def record(self, h: Hotspot, moved: bool) -> None:
        """Record a try at ``h`` that grasped: whether its pulls moved a part."""
        label = self.region_of(h)
        if label >= 0:
            (self.moved if moved else self.failures)[label] += 1

    @property
    def spent_regions(self) -> int:
        """Regions found static so far."""
        return sum(1 for r, n in self.failures.items() if n >= self.cfg.fail_limit and not self.moved[r])
