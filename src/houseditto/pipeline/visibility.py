"""What the cameras of a fused observation saw: free space in front of every surface they hit.

A point missing from a cloud means two different things: nothing is there (the camera saw a
surface *behind* that place), or the place was hidden (something nearer was in the way, or no
camera looked there). Motion segmentation needs the difference: a drawer's revealed cavity is
missing from the before cloud because the closed front hid it, not because it moved.

:class:`SeenSpace` keeps, for each camera eye, a z-buffer of the cloud — the distance to the
nearest observed point per ``bin_rad`` direction bin of a virtual pinhole camera at the eye,
looking at the cloud's mean direction, with one-bin holes filled from their neighbours (the cloud
is voxel-downsampled). A place was *seen empty* when some eye's z-buffer, in that place's
direction, holds a surface farther than the place by more than ``tol_m``.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import unit


class SeenSpace:
    """Z-buffers of ``xyz`` (N, 3) seen from ``eyes`` (V, 3), world frame, metres (module docstring)."""

    def __init__(self, xyz: np.ndarray, eyes: np.ndarray, bin_rad: float = 0.012, tol_m: float = 0.03):
        from scipy import ndimage

        self.bin_rad, self.tol_m = bin_rad, tol_m
        self.views = []
        xyz = np.asarray(xyz, np.float64)
        for eye in np.asarray(eyes, np.float64).reshape(-1, 3):
            v = xyz - eye
            dist = np.linalg.norm(v, axis=1)
            look = unit(np.mean(v / np.maximum(dist, 1e-9)[:, None], axis=0))
            e1 = unit(np.cross(look, [0.0, 0.0, 1.0] if abs(look[2]) < 0.9 else [1.0, 0.0, 0.0]))
            frame = np.stack([look, e1, np.cross(look, e1)])
            ij, ok = self._pixels(v, dist, frame)
            if not ok.any():
                continue
            lo = ij[ok].min(axis=0)
            grid = np.full(tuple(ij[ok].max(axis=0) - lo + 1), np.inf)
            flat = np.ravel_multi_index(tuple((ij[ok] - lo).T), grid.shape)
            order = np.lexsort((dist[ok], flat))  # by bin, nearest first
            first = order[np.r_[True, flat[order][1:] != flat[order][:-1]]]
            grid.flat[flat[first]] = dist[ok][first]
            holes = np.isinf(grid)
            grid[holes] = ndimage.minimum_filter(grid, size=3, mode="constant", cval=np.inf)[holes]
            self.views.append((eye, frame, lo, grid))

    def _pixels(self, v: np.ndarray, dist: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bin indices (M, 2) of eye-relative points ``v`` at distances ``dist``, and which lie in view."""
        local = v @ frame.T
        ok = local[:, 0] > 0.5 * dist  # within 60° of the look (wider than the cameras)
        with np.errstate(divide="ignore", invalid="ignore"):
            ij = np.floor(local[:, 1:] / local[:, :1] / self.bin_rad)
        return np.where(ok[:, None], ij, 0).astype(np.int64), ok

    def seen_empty(self, points: np.ndarray) -> np.ndarray:
        """(M,) bool: some eye saw past each of ``points`` (M, 3) — nothing is there."""
        points = np.asarray(points, np.float64)
        out = np.zeros(len(points), bool)
        for eye, frame, lo, grid in self.views:
            v = points - eye
            dist = np.linalg.norm(v, axis=1)
            ij, ok = self._pixels(v, dist, frame)
            k = ij - lo
            ok &= (k >= 0).all(axis=1) & (k < grid.shape).all(axis=1)
            depth = np.full(len(points), -np.inf)
            depth[ok] = grid[k[ok, 0], k[ok, 1]]
            out |= np.isfinite(depth) & (depth > dist + self.tol_m)
        return out
