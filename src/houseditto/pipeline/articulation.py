"""Articulation inference for one interaction: network → consensus → geometric stage, world frame.

The clouds are expressed relative to the hotspot (as in training), subsampled to the network's point
count, the dense predictions aggregated (:func:`consensus`), mapped back to the world frame, the
mobile masks spread to every observed point by nearest neighbour, and the geometric stage
(:func:`refine_with_geometry`) run on the full clouds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.pipeline.consensus import consensus
from houseditto.pipeline.geometric import GeometryConfig, refine_with_geometry
from houseditto.types import JointEstimate

GEOMETRY = GeometryConfig()


def camera_eyes(before, after) -> tuple[np.ndarray, np.ndarray] | None:
    """The (before, after) camera positions (V, 3) from two clouds' ``meta['camera_eyes']``, or None
    when either cloud does not carry them (a user's recorded files may not)."""
    eyes = [c.meta.get("camera_eyes") for c in (before, after)]
    return tuple(np.asarray(e, np.float64) for e in eyes) if all(eyes) else None


class ArticulationEstimator:
    def __init__(self, model, n_points: int = 1024, geometry: GeometryConfig | None = GEOMETRY, seed: int = 0):
        self.model = model.eval()
        self.n_points = n_points
        self.geometry = geometry
        self.seed = seed

    def estimate(self, before_xyz, before_rgb, after_xyz, after_rgb, contact_before, contact_after,
                 centre, eyes=None) -> JointEstimate:
        """All inputs world frame (metres); returns a world-frame :class:`JointEstimate`. ``eyes``:
        the (before, after) camera positions (V, 3), when known, for the geometric stage."""
        import torch
        from scipy.spatial import cKDTree

        rng = np.random.default_rng(self.seed)
        centre = np.asarray(centre, dtype=np.float64)
        inputs, picks = [], []
        for xyz, rgb in ((before_xyz, before_rgb), (after_xyz, after_rgb)):
            pick = rng.choice(len(xyz), self.n_points, replace=len(xyz) < self.n_points)
            picks.append(pick)
            inputs.append(np.concatenate([np.asarray(xyz)[pick] - centre, np.asarray(rgb)[pick]], 1))
        c0 = np.asarray(contact_before, dtype=np.float64) - centre
        c1 = np.asarray(contact_after, dtype=np.float64) - centre
        with torch.no_grad():
            tensors = [torch.from_numpy(x[None].astype(np.float32)) for x in (*inputs, c0, c1)]
            out = self.model(*tensors)
        out = {k: v[0].numpy() for k, v in out.items()}
        local = consensus(inputs[0][:, :3], inputs[1][:, :3], out, self.model.cfg.variant)
        masks = []
        for xyz, pick, m in ((before_xyz, picks[0], local.mobile_before), (after_xyz, picks[1], local.mobile_after)):
            _, nn_idx = cKDTree(np.asarray(xyz)[pick]).query(np.asarray(xyz))
            masks.append(m[nn_idx])
        est = replace(local, pivot=local.pivot + centre, mobile_before=masks[0], mobile_after=masks[1])
        if self.geometry is None:
            return est
        return refine_with_geometry(est, np.asarray(before_xyz, np.float64), np.asarray(after_xyz, np.float64),
                                    contact_before, contact_after, self.geometry, eyes)
