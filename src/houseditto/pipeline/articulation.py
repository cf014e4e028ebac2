"""Articulation inference for one interaction: network → consensus → geometric stage, world frame.

The clouds are expressed relative to the grasped point (as in training), subsampled to the network's
point count, the dense predictions aggregated (:func:`consensus`), mapped back to the world frame, the
mobile masks spread to every observed point by nearest neighbour, and the geometric stage
(:func:`refine_with_geometry`) run on the full clouds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.pipeline.consensus import consensus
from houseditto.pipeline.geometric import FitMemo, GeometryConfig, refine_with_geometry
from houseditto.robot import Interaction
from houseditto.types import JointEstimate


class ArticulationEstimator:
    """The articulation network (``model``, on ``n_points`` per cloud) and, unless ``geometry`` is
    None, the geometric stage; ``seed`` fixes the clouds' subsampling (the same input, the same estimate);
    ``memo``: a :class:`~houseditto.pipeline.geometric.FitMemo` the geometric stage's candidate fits
    are shared through (estimators of one benchmark scene share one)."""

    def __init__(self, model, n_points: int, geometry: GeometryConfig | None, seed: int = 0,
                 memo: FitMemo | None = None):
        self.model = model.eval()
        self.n_points = n_points
        self.geometry = geometry
        self.seed = seed
        self.memo = memo

    def estimate(self, interaction: Interaction, centre) -> JointEstimate:
        """The world-frame :class:`JointEstimate` of one interaction (world frame, metres); the clouds
        are expressed relative to ``centre`` (3,) — the grasped point — as in training."""
        import torch

        from houseditto.geometry import scipy_tree

        rng = np.random.default_rng(self.seed)
        centre = np.asarray(centre, dtype=np.float64)
        clouds = (interaction.before.cloud, interaction.after.cloud)
        inputs, picks = [], []
        for cloud in clouds:
            pick = rng.choice(len(cloud), self.n_points, replace=len(cloud) < self.n_points)
            picks.append(pick)
            inputs.append(np.concatenate([cloud.xyz[pick] - centre, cloud.rgb[pick]], 1))
        c0 = np.asarray(interaction.contact_before, dtype=np.float64) - centre
        c1 = np.asarray(interaction.contact_after, dtype=np.float64) - centre
        with torch.no_grad():
            tensors = [torch.from_numpy(x[None].astype(np.float32)) for x in (*inputs, c0, c1)]
            out = self.model(*tensors)
        out = {k: v[0].numpy() for k, v in out.items()}
        local = consensus(inputs[0][:, :3], inputs[1][:, :3], out, self.model.cfg.variant)
        masks = []
        for cloud, pick, m in zip(clouds, picks, (local.mobile_before, local.mobile_after)):
            _, nn_idx = scipy_tree(cloud.xyz[pick]).query(cloud.xyz)  # labels: ties as SciPy breaks them
            masks.append(m[nn_idx])
        est = replace(local, pivot=local.pivot + centre, mobile_before=masks[0], mobile_after=masks[1])
        if self.geometry is None:
            return est
        return refine_with_geometry(est, clouds[0].xyz.astype(np.float64), clouds[1].xyz.astype(np.float64),
                                    interaction.contact_before, interaction.contact_after, self.geometry,
                                    interaction.eyes, interaction.contact_path, self.memo)
