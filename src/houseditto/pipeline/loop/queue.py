"""The order in which the loop tries hotspots.

Hotspots are tried in a spread order — the best of every ``spread_cell_m`` floor cell first (cells
by their best score), then every cell's second best, and so on — so that a room of moderately
scored fronts is reached before a wall of high-scoring look-alikes is exhausted. A hotspot that
faces the same way within ``defer_near_failure_m`` of a hotspot whose pulls moved nothing is
deferred to the end (a wardrobe's fixed panel would otherwise take a try per hotspot while parts
elsewhere wait).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop.config import ExploreConfig


def spread_order(hotspots: list[Hotspot], cell_m: float) -> list[Hotspot]:
    """``hotspots`` (best score first) reordered by (rank within their floor cell of ``cell_m``, score):
    every cell's best, then every cell's second best, ... (``cell_m`` ≤ 0: unchanged)."""
    if cell_m <= 0 or not hotspots:
        return list(hotspots)
    cells = [tuple(np.floor(h.point[:2] / cell_m).astype(int)) for h in hotspots]
    seen: dict = {}
    ranks = []
    for c in cells:
        ranks.append(seen.get(c, 0))
        seen[c] = ranks[-1] + 1
    order = sorted(range(len(hotspots)), key=lambda i: (ranks[i], -hotspots[i].score))
    return [hotspots[i] for i in order]


class HotspotQueue:
    """Hotspots to try, in the spread order, deferring those near a failed one (module docstring)."""

    def __init__(self, hotspots: list[Hotspot], cfg: ExploreConfig):
        self.cfg = cfg
        self.fresh: deque[Hotspot] = deque(spread_order(hotspots, cfg.spread_cell_m))
        self.later: deque[Hotspot] = deque()
        self.failed_points = np.zeros((0, 3))
        self.failed_normals = np.zeros_like(self.failed_points)
        self.deferred = 0
        self.handed_deferred = False
        """Whether the last hotspot :meth:`pop` handed out was a deferred one."""
        self._cos_defer = np.cos(np.deg2rad(cfg.defer_normal_deg))

    def near_failure(self, h: Hotspot, radius_m: float) -> bool:
        """Whether ``h`` faces the way of a failed hotspot within ``radius_m``."""
        near = np.linalg.norm(self.failed_points - h.point, axis=1) < radius_m
        return bool(np.any(near & (self.failed_normals @ h.normal > self._cos_defer)))

    def pop(self) -> Hotspot | None:
        """The next hotspot to consider, or None when every one has been handed out."""
        while self.fresh:
            h = self.fresh.popleft()
            if self.near_failure(h, self.cfg.defer_near_failure_m):
                self.later.append(h)
                self.deferred += 1
                continue
            self.handed_deferred = False
            return h
        self.handed_deferred = bool(self.later)
        return self.later.popleft() if self.later else None

    def rerank(self, ranker) -> None:
        """Reorder the untried hotspots by ``ranker``'s adapted scores (an
        :class:`~houseditto.pipeline.loop.adaptation.OutcomeRanker`): the fresh ones in the spread
        order of those scores, the deferred ones best first; unchanged while the ranker is inactive."""
        if not ranker.active:
            return
        self.fresh = deque(spread_order(ranker.rescored(list(self.fresh)), self.cfg.spread_cell_m))
        self.later = deque(ranker.rescored(list(self.later)))

    def failed(self, h: Hotspot) -> None:
        """Record that pulling ``h`` moved nothing (hotspots near it, facing its way, wait)."""
        self.failed_points = np.vstack([self.failed_points, h.point])
        self.failed_normals = np.vstack([self.failed_normals, h.normal])
