"""One :class:`JointEstimate` per interaction: robust consensus of the network's dense predictions,
then a geometric stage that fits the rigid motion of the predicted mobile points.

Network consensus over points predicted mobile (probability > 0.5; the top 5% when none is):
joint type by mean probability, axis by the median of sign-aligned unit vectors, pivot by the median
of the points' predicted feet on the axis, state by the median.

Geometric stage (:func:`refine_with_geometry`): contact-anchored multi-start ICP
(:func:`houseditto.geometry.fit_part_motion`) of the predicted mobile points, seeded also by the
network's motion; its screw replaces the network's joint when the fit is good — inlier ratio ≥
``min_inliers`` and residual ≤ ``max_rmse_m`` — and the result records which one won.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, closest_point_on_line, unit
from houseditto.types import JointEstimate


@dataclass(frozen=True)
class GeometryConfig:
    min_inliers: float = 0.7
    max_rmse_m: float = 0.008
    revolute_min_deg: float = 2.0
    min_points: int = 30


def consensus(xyz_before: np.ndarray, xyz_after: np.ndarray, out: dict, variant: str = "full") -> JointEstimate:
    """Aggregate one sample's network outputs (numpy arrays, no batch axis) in the sample's frame."""
    seg_b = 1.0 / (1.0 + np.exp(-out["seg_before"]))
    seg_a = 1.0 / (1.0 + np.exp(-out["seg_after"]))
    mob_b, mob_a = seg_b > 0.5, seg_a > 0.5
    sel = mob_b if mob_b.sum() >= 5 else seg_b >= np.quantile(seg_b, 0.95)
    if variant == "screwnet":
        p_rev = float(_softmax(out["type_logits"])[1])
        axis = unit(out["axis"])
        # Plücker: moment m = q × u → the axis point closest to the origin is u × m
        pivot = np.cross(axis, out["moment"])
        state = float(out["rotation"] if p_rev >= 0.5 else out["translation"])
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
    jtype = REVOLUTE if p_rev >= 0.5 else PRISMATIC
    centre = xyz_before[sel].mean(axis=0)
    if jtype == REVOLUTE:
        pivot = closest_point_on_line(centre, pivot, axis)
    else:
        pivot = centre
    return JointEstimate(jtype, axis, pivot, max(state, 0.0), mob_b, mob_a, "network",
                         max(p_rev, 1.0 - p_rev))


def _softmax(z: np.ndarray) -> np.ndarray:
    z = z - z.max(axis=-1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=-1, keepdims=True)


def _motion_of(est: JointEstimate) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) the estimate describes."""
    from scipy.spatial.transform import Rotation

    if est.joint_type == PRISMATIC:
        return np.eye(3), est.axis * est.state
    r = Rotation.from_rotvec(est.axis * est.state).as_matrix()
    return r, est.pivot - r @ est.pivot


def refine_with_geometry(est: JointEstimate, xyz_before: np.ndarray, xyz_after: np.ndarray, contact_before,
                         contact_after, cfg: GeometryConfig = GeometryConfig()) -> JointEstimate:
    """Fit the predicted mobile points' motion; keep the screw when the fit is good (see module doc)."""
    from houseditto.geometry import fit_part_motion, screw_from_motion

    src, dst = xyz_before[est.mobile_before], xyz_after[est.mobile_after]
    if len(src) < cfg.min_points or len(dst) < cfg.min_points:
        return est
    r0, _ = _motion_of(est)
    fit = fit_part_motion(src, dst, contact_before, contact_after, extra_starts=[r0])
    screw = screw_from_motion(fit.rotation, fit.translation, src.mean(axis=0), np.deg2rad(cfg.revolute_min_deg))
    good = fit.inlier_ratio >= cfg.min_inliers and fit.rmse_m <= cfg.max_rmse_m
    if not good:
        return replace(est, fit_rmse_m=fit.rmse_m, fit_inlier_ratio=fit.inlier_ratio)
    return replace(est, joint_type=screw.joint_type, axis=screw.axis, pivot=screw.pivot, state=abs(screw.state),
                   source="geometry", fit_rmse_m=fit.rmse_m, fit_inlier_ratio=fit.inlier_ratio)


def geometric_only(xyz_before, xyz_after, contact_before, contact_after, change_m: float = 0.02,
                   reach_m: float = 0.8) -> JointEstimate:
    """The classical baseline, no network: change detection, then the fitted motion re-segments.

    Mobile candidates are the points (within ``reach_m`` of the contact) with no counterpart within
    ``change_m`` in the other cloud; their anchored rigid fit is read as a screw, and each point is
    finally called mobile when the fitted motion explains it better than staying put.
    """
    from scipy.spatial import cKDTree

    from houseditto.geometry import fit_part_motion, screw_from_motion

    b, a = np.asarray(xyz_before, np.float64), np.asarray(xyz_after, np.float64)
    c0, c1 = np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64)
    tree_a, tree_b = cKDTree(a), cKDTree(b)
    cand_b = (tree_a.query(b)[0] > change_m) & (np.linalg.norm(b - c0, axis=1) < reach_m)
    cand_a = (tree_b.query(a)[0] > change_m) & (np.linalg.norm(a - c1, axis=1) < reach_m)
    if cand_b.sum() < 10 or cand_a.sum() < 10:
        return JointEstimate(PRISMATIC, unit(c1 - c0 + 1e-9), c0, float(np.linalg.norm(c1 - c0)), cand_b, cand_a,
                             "geometry", 0.0)
    fit = fit_part_motion(b[cand_b], a[cand_a], c0, c1)
    moved_b = b @ fit.rotation.T + fit.translation
    mob_b = (tree_a.query(moved_b)[0] + 0.005 < tree_a.query(b)[0]) & (np.linalg.norm(b - c0, axis=1) < reach_m)
    r_inv = fit.rotation.T
    back_a = (a - fit.translation) @ r_inv.T
    mob_a = (tree_b.query(back_a)[0] + 0.005 < tree_b.query(a)[0]) & (np.linalg.norm(a - c1, axis=1) < reach_m)
    s = screw_from_motion(fit.rotation, fit.translation, b[mob_b].mean(axis=0) if mob_b.any() else c0)
    return JointEstimate(s.joint_type, s.axis, s.pivot, abs(s.state), mob_b, mob_a, "geometry", 1.0,
                         fit.rmse_m, fit.inlier_ratio)
