"""What the cameras of a fused observation saw: free space in front of every surface they hit.

A point missing from a cloud means two different things: nothing is there (the camera saw a
surface *behind* that place), or the place was hidden (something nearer was in the way, or no
camera looked there). Motion segmentation needs the difference: a drawer's revealed cavity is
missing from the before cloud because the closed front hid it, not because it moved.

:class:`SeenSpace` keeps, for each camera eye, a z-buffer of the cloud — the distance to the
nearest observed point per ``bin_rad`` direction bin of a virtual pinhole camera at the eye,
looking at the cloud's mean direction and covering directions within ``arccos(cone_cos)`` of it,
with holes of ``fill_bins`` bins filled from their neighbours (the cloud is voxel-downsampled). A
place was *seen empty* when some eye's z-buffer, in that place's direction, holds a surface farther
than the place by more than ``tol_m``. The numbers come from a
:class:`~houseditto.pipeline.geometric.config.GeometryConfig` (``seen_*`` fields).
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import unit
from houseditto.pipeline.geometric.config import GeometryConfig
from houseditto.pipeline.geometric.evidence import cross_basis


class SeenSpace:
    """Z-buffers of ``xyz`` (N, 3) seen from ``eyes`` (V, 3), world frame, metres (module docstring);
    ``cfg``: bins ``seen_bin_rad``, tolerance ``seen_tol_m``, view cone ``seen_cone_cos``, hole filling
    ``seen_fill_bins``."""

    def __init__(self, xyz: np.ndarray, eyes: np.ndarray, cfg: GeometryConfig):
        from scipy import ndimage

        self.bin_rad, self.tol_m, self.cone_cos = cfg.seen_bin_rad, cfg.seen_tol_m, cfg.seen_cone_cos
        self.views = []
        xyz = np.asarray(xyz, np.float64)
        for eye in np.asarray(eyes, np.float64).reshape(-1, 3):
            v = xyz - eye
            dist = np.linalg.norm(v, axis=1)
            look = unit(np.mean(v / np.maximum(dist, 1e-9)[:, None], axis=0))
            e1, e2 = cross_basis(look, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0], cfg.basis_swap_cos)
            frame = np.stack([look, e1, e2])
            ij, ok = self._pixels(v, dist, frame)
            if not ok.any():
                continue
            lo = ij[ok].min(axis=0)
            grid = np.full(tuple(ij[ok].max(axis=0) - lo + 1), np.inf)
            flat = np.ravel_multi_index(tuple((ij[ok] - lo).T), grid.shape)
            np.minimum.at(grid.reshape(-1), flat, dist[ok])  # the nearest point per bin
            holes = np.isinf(grid)
            grid[holes] = ndimage.minimum_filter(grid, size=2 * cfg.seen_fill_bins + 1, mode="constant",
                                                 cval=np.inf)[holes]
            self.views.append((eye, frame, lo, grid))

    def _pixels(self, v: np.ndarray, dist: np.ndarray, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bin indices (M, 2) of eye-relative points ``v`` at distances ``dist``, and which lie in view."""
        local = v @ frame.T
        ok = local[:, 0] > self.cone_cos * dist  # within the view cone about the look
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


def seen_spaces(b: np.ndarray, a: np.ndarray, eyes, cfg: GeometryConfig):
    """(before, after) :class:`SeenSpace` of the clouds ``b`` (N_b, 3), ``a`` (N_a, 3), or None when
    ``eyes`` (before eyes (V, 3), after eyes (V, 3)) is None."""
    if eyes is None:
        return None
    return tuple(SeenSpace(xyz, e, cfg) for xyz, e in zip((b, a), eyes))
