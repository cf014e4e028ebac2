"""Network consensus: one :class:`JointEstimate` from the articulation net's dense predictions.

Over the points predicted mobile (probability > ``mobile_prob``; the top ``1 - fallback_quantile``
when fewer than ``min_mobile_points`` are): the joint type by mean probability, the axis by the
median of sign-aligned unit vectors, the pivot by the median of the points' predicted feet on the
axis, the state by the median. The ScrewNet-style variant predicts one joint per sample (Plücker
axis and moment) instead. The geometric stage (:mod:`houseditto.pipeline.geometric`) refines it.

Its thresholds live in :class:`ConsensusConfig`, apart from ``GeometryConfig``: the consensus runs
whether or not the geometric stage does (``ArticulationEstimator(geometry=None)``), and its numbers
are properties of the network's outputs, not of point-cloud geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, closest_point_on_line, unit
from houseditto.types import JointEstimate, JointSource


@dataclass(frozen=True)
class ConsensusConfig:
    """Thresholds on the network's outputs (probabilities, not distances)."""

    mobile_prob: float = 0.5
    """A point is predicted mobile when its sigmoid probability exceeds this: the decision threshold
    of the segmentation head's binary cross-entropy."""
    min_mobile_points: int = 5
    """With fewer points predicted mobile, the consensus is taken over the most-likely points instead
    (``fallback_quantile``): a median of a handful of points is noise."""
    fallback_quantile: float = 0.95
    """Probability quantile above which points are used when too few are predicted mobile: the top 5%."""
    revolute_prob: float = 0.5
    """The joint is revolute when the mean revolute probability reaches this: the argmax of two classes."""


def consensus(xyz_before: np.ndarray, xyz_after: np.ndarray, out: dict, variant: str = "full",
              cfg: ConsensusConfig = ConsensusConfig()) -> JointEstimate:
    """Aggregate one sample's network outputs (numpy arrays, no batch axis) in the sample's frame.

    ``xyz_before``, ``xyz_after``: (N, 3) the network's input points (metres); ``out``: the dense heads
    (``seg_before``/``seg_after`` (N,) logits, ``type_logits`` (N, 2), ``axis`` (N, 3), ``offset`` (N, 3)
    to the axis, ``state`` (N,) radians or metres; the ScrewNet variant: one ``type_logits`` (2,),
    ``axis`` (3,), ``moment`` (3,), ``rotation``, ``translation``). Returns the estimate in that frame,
    with the per-point masks ``seg > mobile_prob``, source :attr:`JointSource.NETWORK`, confidence the
    winning type's probability."""
    seg_b = 1.0 / (1.0 + np.exp(-out["seg_before"]))
    seg_a = 1.0 / (1.0 + np.exp(-out["seg_after"]))
    mob_b, mob_a = seg_b > cfg.mobile_prob, seg_a > cfg.mobile_prob
    sel = mob_b if mob_b.sum() >= cfg.min_mobile_points else seg_b >= np.quantile(seg_b, cfg.fallback_quantile)
    if variant == "screwnet":
        p_rev = float(_softmax(out["type_logits"])[1])
        axis = unit(out["axis"])
        # Plücker: moment m = q × u → the axis point closest to the origin is u × m
        pivot = np.cross(axis, out["moment"])
        state = float(out["rotation"] if p_rev >= cfg.revolute_prob else out["translation"])
    else:
        probs = _softmax(out["type_logits"][sel])
        p_rev = float(probs[:, 1].mean())
        axes = out["axis"][sel] / np.maximum(np.linalg.norm(out["axis"][sel], axis=1, keepdims=True), 1e-9)
        ref = unit(axes.mean(axis=0)) if np.linalg.norm(axes.mean(axis=0)) > 1e-6 else axes[0]
        axes = axes * np.sign(axes @ ref + 1e-12)[:, None]
        axis = unit(np.median(axes, axis=0))
        feet = xyz_before[sel] + out["offset"][sel]
        pivot = np.median(feet, axis=0)
        state = float(np.median(out["state"][sel]))
    jtype = REVOLUTE if p_rev >= cfg.revolute_prob else PRISMATIC
    centre = xyz_before[sel].mean(axis=0)
    pivot = closest_point_on_line(centre, pivot, axis) if jtype == REVOLUTE else centre
    return JointEstimate(jtype, axis, pivot, max(state, 0.0), mob_b, mob_a, JointSource.NETWORK,
                         max(p_rev, 1.0 - p_rev))


def _softmax(z: np.ndarray) -> np.ndarray:
    """Softmax over the last axis, shifted by the maximum for stability."""
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)
