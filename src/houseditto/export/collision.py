"""Collision geometry of the twin's static scene: axis-aligned boxes fitted to the static scan.

Frames and units: world frame, z up, metres. A box is a row of ``lo`` (K, 3) and ``hi`` (K, 3),
its min and max corners, axis-aligned in the world frame.

Why boxes. The static scan is one concave surface (floor, walls, counters, cabinet bodies).
PyBullet can collide a mass-0 link with a concave triangle mesh (``<collision concave="yes">``), but
MuJoCo takes the convex hull of every collision mesh: one hull of the room fills the room. A set of
boxes collides the same way in PyBullet, MuJoCo, and any URDF consumer (box primitives are
universal and cheap), so the twin uses boxes, and the mesh (``static.obj``) stays visual only.

How (:func:`static_collision_boxes`):

1. Points in the volume a part's box sweeps over its joint range (+ ``keepout_margin_m``) are
   dropped, so a moving part never hits the static collision. (MuJoCo collides world-static geoms
   with every moving body, including the static scene's own children.)
2. The xy plane is cut into ``cell_m`` columns. In each column the points, sorted by z, split into
   runs wherever two heights are more than ``gap_m`` apart; runs of fewer than ``min_points`` are noise.
3. A run whose 5th–95th percentile height is under ``plate_m`` is a *plate* (floor, counter top,
   shelf, seen from above or below): its surface is the median height of its points, robust to
   sensor noise, and its box hangs ``thickness_m`` below the surface, so a body resting on it rests
   at the surface. A longer run is a *solid* (wall, cabinet side): its 2nd–98th percentile heights.
4. Neighbouring columns whose runs agree (same kind, heights within ``tol_m``) merge greedily into
   rectangles; each becomes one box. A plate box's top is the median height of all its points;
   a solid box is tightened in x and y to its points' 1st–99th percentiles (at least ``thickness_m``).
5. A box that still reaches into a part's swept volume (+ margin) is shrunk face by face until clear
   (:func:`houseditto.export.boxes.shrink_clear`), or dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class CollisionConfig:
    """Parameters of the static collision boxes (metres)."""

    cell_m: float = 0.05
    """Column width in x and y; walls and sides sit within about half of it of their points."""
    gap_m: float = 0.08
    """Two heights in one column further apart than this start a new run (free space between)."""
    min_points: int = 3
    """Runs with fewer points are dropped as noise."""
    plate_m: float = 0.06
    """A run whose 5th–95th percentile height spread is below this is a horizontal plate."""
    thickness_m: float = 0.05
    """Plate boxes hang this far below their surface; the least width of a solid box."""
    tol_m: float = 0.02
    """Neighbouring runs merge into one box when their heights differ by at most this."""
    keepout_margin_m: float = 0.01
    """Clearance kept around the volume each part sweeps over its joint range."""


@dataclass
class _Run:
    plate: bool
    lo: float
    hi: float
    idx: np.ndarray  # indices of its points


def _run_percentiles(z: np.ndarray, starts: np.ndarray, counts: np.ndarray, q: float) -> np.ndarray:
    """The ``q``-th percentile (linear interpolation, numpy's default) of each run ``z[s : s + n]``
    of the sorted-within-runs heights ``z``."""
    pos = starts + q / 100.0 * (counts - 1)
    lo = np.floor(pos).astype(np.int64)
    hi = np.minimum(lo + 1, starts + counts - 1)
    return z[lo] + (z[hi] - z[lo]) * (pos - lo)


def _column_runs(xyz: np.ndarray, cfg: CollisionConfig) -> dict[tuple[int, int], list[_Run]]:
    cells = np.floor(xyz[:, :2] / cfg.cell_m).astype(np.int64)
    order = np.lexsort((xyz[:, 2], cells[:, 1], cells[:, 0]))
    c, z = cells[order], xyz[order, 2]
    new_col = np.r_[True, np.any(c[1:] != c[:-1], axis=1)]
    new_run = new_col | np.r_[True, np.diff(z) > cfg.gap_m]
    starts = np.flatnonzero(new_run)
    counts = np.diff(np.r_[starts, len(z)])
    keep = counts >= cfg.min_points
    starts, counts = starts[keep], counts[keep]
    p2, p5, p50, p95, p98 = (_run_percentiles(z, starts, counts, q) for q in (2, 5, 50, 95, 98))
    plate = p95 - p5 < cfg.plate_m
    lo = np.where(plate, p50 - cfg.thickness_m, p2)
    hi = np.where(plate, p50, p98)
    runs: dict[tuple[int, int], list[_Run]] = {}
    for k, (s, n) in enumerate(zip(starts.tolist(), counts.tolist())):
        runs.setdefault((int(c[s, 0]), int(c[s, 1])), []).append(
            _Run(bool(plate[k]), float(lo[k]), float(hi[k]), order[s:s + n]))
    return runs


def _agrees(a: _Run, b: _Run, tol: float) -> bool:
    if a.plate != b.plate:
        return False
    if a.plate:
        return abs(a.hi - b.hi) <= tol
    return abs(a.hi - b.hi) <= tol and abs(a.lo - b.lo) <= tol


def _take(runs, used, pending, key, seed: _Run, tol: float) -> int | None:
    for i, r in enumerate(runs.get(key, ())):
        if (key, i) not in used and (key, i) not in pending and _agrees(seed, r, tol):
            return i
    return None


def _merge(runs: dict[tuple[int, int], list[_Run]], cfg: CollisionConfig) -> list[tuple[int, int, int, int, list]]:
    """Greedy rectangles ``(x0, y0, x1, y1, runs)`` (cells, inclusive) of agreeing runs."""
    used: set[tuple[tuple[int, int], int]] = set()
    rects = []
    for key in sorted(runs):
        for i, seed in enumerate(runs[key]):
            if (key, i) in used:
                continue
            x0, y0 = key
            members = {(key, i)}
            x1 = x0
            while (j := _take(runs, used, members, (x1 + 1, y0), seed, cfg.tol_m)) is not None:  # grow along +x
                members.add(((x1 + 1, y0), j))
                x1 += 1
            y1 = y0
            while True:  # grow along +y while the whole next row agrees
                row: set = set()
                for x in range(x0, x1 + 1):
                    j = _take(runs, used, members, (x, y1 + 1), seed, cfg.tol_m)
                    if j is None:
                        break
                    row.add(((x, y1 + 1), j))
                if len(row) != x1 - x0 + 1:
                    break
                members |= row
                y1 += 1
            used |= members
            rects.append((x0, y0, x1, y1, [runs[k][j] for k, j in sorted(members)]))
    return rects


def static_collision_boxes(xyz: np.ndarray, parts=(), cfg: CollisionConfig = CollisionConfig()
                           ) -> tuple[np.ndarray, np.ndarray]:
    """(lo (K, 3), hi (K, 3)) float64 world-frame boxes covering the static points ``xyz`` (M, 3),
    clear of the volumes the ``parts`` (:class:`~houseditto.pipeline.scene_model.DiscoveredPart`)
    sweep (see the module docstring). An empty cloud gives no boxes."""
    from houseditto.export.boxes import swept_part_mask

    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    xyz = xyz[np.all(np.isfinite(xyz), axis=1)]
    if len(parts) and len(xyz):
        xyz = xyz[~swept_part_mask(xyz, parts, cfg.keepout_margin_m)]
    if not len(xyz):
        return np.zeros((0, 3)), np.zeros((0, 3))
    los, his = [], []
    for x0, y0, x1, y1, members in _merge(_column_runs(xyz, cfg), cfg):
        idx = np.concatenate([r.idx for r in members])
        lo = np.array([x0 * cfg.cell_m, y0 * cfg.cell_m, 0.0])
        hi = np.array([(x1 + 1) * cfg.cell_m, (y1 + 1) * cfg.cell_m, 0.0])
        if members[0].plate:
            top = float(np.median(xyz[idx, 2]))
            lo[2], hi[2] = top - cfg.thickness_m, top
        else:
            lo[2], hi[2] = min(r.lo for r in members), max(r.hi for r in members)
            p_lo, p_hi = np.percentile(xyz[idx, :2], 1, axis=0), np.percentile(xyz[idx, :2], 99, axis=0)
            for k in range(2):
                a, b = max(lo[k], p_lo[k]), min(hi[k], p_hi[k])
                if b - a < cfg.thickness_m:
                    mid = float(np.clip((a + b) / 2.0, lo[k] + cfg.thickness_m / 2, hi[k] - cfg.thickness_m / 2)) \
                        if hi[k] - lo[k] >= cfg.thickness_m else (lo[k] + hi[k]) / 2.0
                    a, b = mid - cfg.thickness_m / 2, mid + cfg.thickness_m / 2
                lo[k], hi[k] = a, b
            if hi[2] - lo[2] < cfg.thickness_m:
                hi[2] = lo[2] + cfg.thickness_m
        los.append(lo)
        his.append(hi)
    return _clear_of_parts(np.asarray(los), np.asarray(his), parts, cfg.keepout_margin_m)


def _clear_of_parts(lo: np.ndarray, hi: np.ndarray, parts, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Shrink (or drop) the boxes that reach into the volume a part sweeps (+ ``margin_m``)."""
    from houseditto.export.boxes import shrink_clear, swept_boxes

    obstacles = []
    for p in parts:
        c, r, h = swept_boxes(p, margin_m)
        reach = np.linalg.norm(h[0])
        obstacles.append((c.min(axis=0) - reach, c.max(axis=0) + reach, list(zip(c, r, h))))
    keep_lo, keep_hi = [], []
    for a, b in zip(lo, hi):
        near = [o for olo, ohi, obs in obstacles if np.all(a <= ohi) and np.all(b >= olo) for o in obs]
        cleared = shrink_clear(a, b, np.eye(3), near) if near else (a, b)
        if cleared is not None:
            keep_lo.append(cleared[0])
            keep_hi.append(cleared[1])
    return np.asarray(keep_lo).reshape(-1, 3), np.asarray(keep_hi).reshape(-1, 3)
