"""The frame of a user's scan: units and a level floor, estimated from the scan, and the way back.

A real scan comes in its sensor's frame: maybe y-up, maybe in millimetres, maybe tilted by a few
degrees, with the floor anywhere. The pipeline works in the world frame of
:mod:`houseditto.conventions` (metres, z up, floor at z = 0). :func:`level_frame` estimates

    x_world = scale · R · to_z_up(x_input, up) + t

from the scan itself: ``scale`` = 0.001 when the scan spans more than :attr:`LevelConfig.mm_extent`
units (millimetres), ``R`` the rotation that makes the floor plane (RANSAC over the lowest points,
normals within :attr:`LevelConfig.max_tilt_deg` of the given up axis) horizontal, ``t`` the shift that
puts it at z = 0. Without a floor the frame only fixes the units (and says so in the log).
:class:`InputFrame` maps points and directions both ways, so outputs can be given back in the
input's own frame (``input_frame.json`` of ``houseditto run --scan ... --level``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.scan_io.axes import from_z_up, to_z_up


@dataclass(frozen=True)
class LevelConfig:
    """How a scan's frame is estimated (lengths in metres after the unit fix)."""

    mm_extent: float = 200.0
    """A scan whose 1st–99th percentile box spans more than this many units is in millimetres."""
    floor_percentile: float = 2.0
    """The floor is sought among points within ``floor_band_m`` above this height percentile ..."""
    floor_band_m: float = 0.3
    """... (m)."""
    ransac_iterations: int = 300
    """Plane hypotheses tried."""
    inlier_m: float = 0.02
    """A point within this of a plane supports it (m)."""
    max_tilt_deg: float = 30.0
    """Planes tilted more than this from the given up axis are not the floor (a wrong ``--up``)."""
    min_floor_fraction: float = 0.02
    """A floor needs at least this fraction of the scan's points."""
    seed: int = 0
    """Seed of the RANSAC sampling."""


@dataclass(frozen=True)
class InputFrame:
    """``x_world = scale · rotation @ to_z_up(x_input, up) + translation`` (module docstring)."""

    up: str = "z"
    scale: float = 1.0
    rotation: tuple = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    translation: tuple = (0.0, 0.0, 0.0)
    floor_found: bool = False

    @property
    def _r(self) -> np.ndarray:
        return np.asarray(self.rotation, np.float64)

    def to_world(self, xyz_z_up: np.ndarray) -> np.ndarray:
        """(N, 3) points already in the z-up convention (:func:`to_z_up`) → world frame."""
        x = np.asarray(xyz_z_up)
        out = self.scale * x.astype(np.float64) @ self._r.T + np.asarray(self.translation)
        return out.astype(x.dtype if x.dtype.kind == "f" else np.float64)

    def to_input(self, xyz_world: np.ndarray) -> np.ndarray:
        """(N, 3) world points → the input's own frame and units."""
        z_up = (np.asarray(xyz_world, np.float64) - np.asarray(self.translation)) @ self._r / self.scale
        return from_z_up(z_up, self.up)

    def direction_to_input(self, v: np.ndarray) -> np.ndarray:
        """(N, 3) world directions → unit directions in the input frame."""
        d = from_z_up(np.atleast_2d(np.asarray(v, np.float64)) @ self._r, self.up)
        return d / np.linalg.norm(d, axis=1, keepdims=True)

    def matrix(self) -> np.ndarray:
        """(4, 4) homogeneous input → world transform (up convention, units and levelling together)."""
        m = np.eye(4)
        m[:3, :3] = self.scale * self._r @ to_z_up(np.eye(3), self.up).T
        m[:3, 3] = self.translation
        return m

    def to_dict(self) -> dict:
        return {"up": self.up, "scale": self.scale, "rotation": [list(r) for r in self._r],
                "translation": list(map(float, self.translation)), "floor_found": self.floor_found,
                "input_to_world": self.matrix().tolist()}


def _rotation_onto_z(n: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit ``n`` onto +z."""
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(n, z), float(n @ z)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3)
    k = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def level_frame(xyz_z_up: np.ndarray, up: str = "z", cfg: LevelConfig = LevelConfig()) -> InputFrame:
    """The frame of a scan (points already in the z-up convention of ``up``; module docstring)."""
    from houseditto.logs import log

    p = np.asarray(xyz_z_up, np.float64)
    lo, hi = np.percentile(p, 1, axis=0), np.percentile(p, 99, axis=0)
    scale = 1e-3 if float(np.max(hi - lo)) > cfg.mm_extent else 1.0
    p = p * scale
    band = p[p[:, 2] <= np.percentile(p[:, 2], cfg.floor_percentile) + cfg.floor_band_m]
    rng = np.random.default_rng(cfg.seed)
    best, best_count = None, 0
    cos_tilt = np.cos(np.deg2rad(cfg.max_tilt_deg))
    for _ in range(cfg.ransac_iterations if len(band) >= 3 else 0):
        a, b, c = band[rng.choice(len(band), 3, replace=False)]
        n = np.cross(b - a, c - a)
        if np.linalg.norm(n) < 1e-12:
            continue
        n /= np.linalg.norm(n)
        n = n if n[2] >= 0 else -n
        if n[2] < cos_tilt:
            continue
        count = int(np.sum(np.abs((band - a) @ n) < cfg.inlier_m))
        if count > best_count:
            best, best_count = (a, n), count
    if best is None or best_count < cfg.min_floor_fraction * len(p):
        log.warning("no floor plane found in the scan (%d candidate points): only the units were fixed", len(band))
        return InputFrame(up, scale)
    a, n = best
    inliers = band[np.abs((band - a) @ n) < cfg.inlier_m]
    centre = inliers.mean(axis=0)
    n = np.linalg.svd(inliers - centre, full_matrices=False)[2][-1]
    n = n if n[2] >= 0 else -n
    r = _rotation_onto_z(n)
    height = float((r @ centre)[2])
    return InputFrame(up, scale, tuple(map(tuple, r)), (0.0, 0.0, -height), True)
