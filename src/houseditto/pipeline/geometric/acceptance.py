"""From a fitted motion to a :class:`JointEstimate`: acceptance, and the two ways the stage is run.

:func:`refine_with_geometry` fits (:func:`~houseditto.pipeline.geometric.fit.fit_moving_part`) two
candidate point sets — the points the network calls mobile (started also from the network's motion)
and the points that changed between the clouds (no counterpart within ``change_m``). The winning fit
replaces the network's joint when it is :func:`~houseditto.pipeline.geometric.fit.acceptable`
(inlier ratio ≥ ``min_inliers``, residual ≤ ``max_rmse_m``; source :attr:`JointSource.GEOMETRY`), its
motion's whole-part segmentation replacing the masks. A fit that fails acceptance, but not by much
(inlier ratio at least ``fallback_inlier_fraction`` of ``min_inliers``), still replaces the network's
joint when it explains more of the scene than the network's motion does (by > ``score_tie``; source
:attr:`JointSource.UNACCEPTED_FIT`, which refinement and merging do not count as accepted). Either
way the joint is then held to the gripper contact's motion (:mod:`~houseditto.pipeline.geometric.contact`).
:func:`geometric_only` is the change-detection fit alone: the classical baseline.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, axis_angle_error, unit
from houseditto.pipeline.geometric.config import SPACE_DIM, GeometryConfig
from houseditto.pipeline.geometric.contact import arc_of, held_by_contact
from houseditto.pipeline.geometric.evidence import changed_points
from houseditto.pipeline.geometric.fit import FitMemo, acceptable, explained_fraction, fit_moving_part, refit_from
from houseditto.types import JointEstimate, JointSource

DEFAULTS = GeometryConfig()
"""The configuration the stage runs with unless given another."""


def motion_of(est) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion ``(R (3, 3), t (3,) m)``, ``x ↦ R x + t`` in the world frame, that the estimate
    (a :class:`JointEstimate` or a :class:`~houseditto.geometry.Screw`) describes: a translation by
    ``state`` along ``axis``, or a rotation by ``state`` about the axis through ``pivot``."""
    from scipy.spatial.transform import Rotation

    if est.joint_type == PRISMATIC:
        return np.eye(SPACE_DIM), est.axis * est.state
    r = Rotation.from_rotvec(est.axis * est.state).as_matrix()
    return r, est.pivot - r @ est.pivot


def _clouds(xyz_before, xyz_after, contact_before, contact_after):
    """The inputs as float64 arrays: clouds (N, 3) and contacts (3,)."""
    return (np.asarray(xyz_before, np.float64), np.asarray(xyz_after, np.float64),
            np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64))


def _screw(fit, b: np.ndarray, mob_b: np.ndarray, c0: np.ndarray, cfg: GeometryConfig):
    """The screw of the fitted motion, its pivot nearest the mobile before points' centroid (the
    contact when there are none); rotations under ``revolute_min_deg`` read as prismatic."""
    from houseditto.geometry import screw_from_motion

    centre = b[mob_b].mean(axis=0) if mob_b.any() else c0
    return screw_from_motion(fit.rotation, fit.translation, centre, np.deg2rad(cfg.revolute_min_deg))


def _held(fit, mob_b, mob_a, screw, b, a, c0, c1, cfg: GeometryConfig, eyes, arc, path=None):
    """The fit and its screw held to the contact, its ``path`` (K, 3) and the path's ``arc``
    (:func:`held_by_contact`); a joint the contact changed the type of, or a hinge it turned by more
    than ``contact_refit_deg``, is refit from the held joint (:func:`refit_from`) and held again, when
    that refit is acceptable. Returns (fit, mobile_before, mobile_after, screw)."""
    def hold(s):
        return held_by_contact(s, c0, c1, cfg.contact_min_chord_m, cfg.contact_tolerance_m, arc,
                               cfg.contact_arc_floor_m, cfg.contact_arc_scatter,
                               np.deg2rad(cfg.contact_arc_max_tilt_deg), path)

    held = hold(screw)
    if cfg.contact_refit_deg is None:
        return fit, mob_b, mob_a, held
    turned = held.joint_type == REVOLUTE and axis_angle_error(held.axis, screw.axis) > np.deg2rad(cfg.contact_refit_deg)
    if held.joint_type == screw.joint_type and not turned:
        return fit, mob_b, mob_a, held
    found = refit_from(b, a, *motion_of(held), c0, c1, cfg, eyes)
    if found is None or not acceptable(found[0], cfg):
        return fit, mob_b, mob_a, held
    refit, mob_b, mob_a = found
    return refit, mob_b, mob_a, hold(_screw(refit, b, mob_b, c0, cfg))


def refine_with_geometry(est: JointEstimate, xyz_before: np.ndarray, xyz_after: np.ndarray, contact_before,
                         contact_after, cfg: GeometryConfig = DEFAULTS, eyes=None,
                         contact_path: np.ndarray | None = None, memo: FitMemo | None = None) -> JointEstimate:
    """The geometric stage (module docstring) seeded by the network's estimate ``est`` (world frame).

    ``xyz_before``, ``xyz_after``: (N, 3) clouds, metres, world frame; ``contact_before``,
    ``contact_after``: (3,); ``eyes``: the (before, after) camera positions (V, 3) when known;
    ``contact_path``: (K, 3) the contact's positions along the pull when recorded; ``memo``: a
    :class:`~houseditto.pipeline.geometric.fit.FitMemo` for the candidates' fits. Returns ``est`` with
    the fit's quality recorded when the fit does not replace it."""
    b, a, c0, c1 = _clouds(xyz_before, xyz_after, contact_before, contact_after)
    arc = None
    if contact_path is not None and cfg.contact_min_bow_m is not None and cfg.contact_tolerance_m is not None:
        arc = arc_of(contact_path, c0, c1, cfg.contact_min_bow_m, cfg.contact_tolerance_m)
    est = replace(est, arc_tilt_deg=None if arc is None else float(np.rad2deg(
        arc.tilt_rad(cfg.contact_arc_floor_m, cfg.contact_arc_scatter))))
    r0, _ = motion_of(est)
    candidates = [(est.mobile_before, est.mobile_after, [r0]), (*changed_points(b, a, c0, c1, cfg), ())]
    found = fit_moving_part(b, a, c0, c1, candidates, cfg, eyes=eyes, memo=memo)
    if found is None:
        return est
    fit, mob_b, mob_a = found
    source = JointSource.GEOMETRY
    if not acceptable(fit, cfg):
        score = explained_fraction(b, a, c0, cfg)
        if fit.inlier_ratio < cfg.min_inliers * cfg.fallback_inlier_fraction or \
                score(fit.rotation, fit.translation) <= score(*motion_of(est)) + cfg.score_tie:
            return replace(est, fit_rmse_m=fit.rmse_m, fit_inlier_ratio=fit.inlier_ratio)
        source = JointSource.UNACCEPTED_FIT  # a poor fit that still explains the scene better than the network's motion
    screw = _screw(fit, b, mob_b, c0, cfg)
    if cfg.contact_tolerance_m is not None:
        fit, mob_b, mob_a, screw = _held(fit, mob_b, mob_a, screw, b, a, c0, c1, cfg, eyes, arc, contact_path)
    return replace(est, joint_type=screw.joint_type, axis=screw.axis, pivot=screw.pivot, state=abs(screw.state),
                   mobile_before=mob_b, mobile_after=mob_a, source=source, fit_rmse_m=fit.rmse_m,
                   fit_inlier_ratio=fit.inlier_ratio)


def geometric_only(xyz_before, xyz_after, contact_before, contact_after,
                   cfg: GeometryConfig = DEFAULTS, eyes=None, memo: FitMemo | None = None) -> JointEstimate:
    """The classical baseline, no network: change detection, then
    :func:`~houseditto.pipeline.geometric.fit.fit_moving_part` on the changed points alone (without
    the hinge-at-its-part prior, ``hinge_reach_m``, nor the contact's hold on the joint), and the
    screw of that motion (inputs as :func:`refine_with_geometry`). Without a usable fit: a
    translation along the contact's displacement, confidence 0. ``memo``: as :func:`refine_with_geometry`'s."""
    b, a, c0, c1 = _clouds(xyz_before, xyz_after, contact_before, contact_after)
    cand_b, cand_a = changed_points(b, a, c0, c1, cfg)
    found = fit_moving_part(b, a, c0, c1, [(cand_b, cand_a, ())], replace(cfg, hinge_reach_m=None), eyes=eyes,
                            memo=memo)
    if found is None:
        return JointEstimate(PRISMATIC, unit(c1 - c0 + 1e-9), c0, float(np.linalg.norm(c1 - c0)), cand_b, cand_a,
                             JointSource.GEOMETRY, 0.0)
    fit, mob_b, mob_a = found
    s = _screw(fit, b, mob_b, c0, cfg)
    return JointEstimate(s.joint_type, s.axis, s.pivot, abs(s.state), mob_b, mob_a, JointSource.GEOMETRY, 1.0,
                         fit.rmse_m, fit.inlier_ratio)
