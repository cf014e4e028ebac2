"""Mobile masks of both clouds given the part's motion ``x ↦ R x + t``, one entry point per purpose.

Both start alike: a point is mobile when the motion explains it better (by ``margin_m``) than staying
put — carried within ``clip_m`` of the other cloud by a rotation, whose fit error grows with the
distance from the hinge, within ``inlier_m`` by a translation — near the contact, and connected to
the contact (:func:`~houseditto.pipeline.geometric.evidence.contact_component`); a translation's
masks are then extended over the surfaces it slides along (:mod:`~houseditto.pipeline.geometric.sliding`).

- :func:`fit_segmentation`: the points to fit, within ``reach_m``; nothing the point-to-point
  evidence cannot vouch for.
- :func:`part_segmentation`: the whole part reported, within ``segment_reach_m``. A rotation's loose
  matches (carried farther than ``inlier_m``) count only where the two surfaces face the same way
  (normals within ``facing_deg``): a shelf revealed behind a door, turned back, lands near the closed
  door — crosswise. With the cameras known (``seen``), a point whose place the other cloud's cameras
  saw empty has left it (*gone*), and one whose moved place they saw empty did not go there
  (*lost*): a gone point the motion does not lose is mobile even without a counterpart — a drawer's
  tray pulled out past the carcass, seen where the closed front was — when it touches (within
  ``link_m``) the part found so far; and an explained point whose place they did not see empty,
  carried onto a point that stayed put (within ``inlier_m``), is merely *covered*: a fixed panel the
  sliding one moved in front of lands on itself when slid along itself.

Clouds (N, 3) float64, metres, world frame; ``r`` (3, 3), ``t`` (3,) m; masks (N,) bool.
"""

from __future__ import annotations

import numpy as np

from houseditto.pipeline.geometric.config import GeometryConfig
from houseditto.pipeline.geometric.evidence import (
    attached_components,
    carry,
    cloud_motions,
    evidence,
    surface_normals,
)
from houseditto.pipeline.geometric.sliding import sliding_fit_extension, sliding_part_extension


def _is_translation(r: np.ndarray, t: np.ndarray, cfg: GeometryConfig) -> bool:
    """A motion that turns less than ``revolute_min_deg`` and moves more than ``change_m``."""
    from houseditto.geometry import rotation_angle

    return rotation_angle(r) < np.deg2rad(cfg.revolute_min_deg) and np.linalg.norm(t) > cfg.change_m


def fit_segmentation(b: np.ndarray, a: np.ndarray, r: np.ndarray, t: np.ndarray, c0, c1, cfg: GeometryConfig,
                     cache=None) -> tuple[np.ndarray, np.ndarray]:
    """(before, after) masks of the points to fit (module docstring). ``c0``, ``c1`` (3,): the contact
    before and after; ``cache``: :func:`~houseditto.pipeline.geometric.evidence.segmentation_cache`."""
    translation = _is_translation(r, t, cfg)
    fits_m = cfg.inlier_m if translation else cfg.clip_m
    sides = []
    for cm in cloud_motions(b, a, r, t, c0, c1, cfg, cache):
        carried = carry(cm, cfg.reach_m, fits_m, cfg)
        sides.append(evidence(cm, carried, carried.explained, None, cfg))
    if translation:
        return tuple(sliding_fit_extension((b, a), sides, t, cfg))
    return tuple(s.core for s in sides)


def part_segmentation(b: np.ndarray, a: np.ndarray, r: np.ndarray, t: np.ndarray, c0, c1, cfg: GeometryConfig,
                      cache=None, seen=None) -> tuple[np.ndarray, np.ndarray]:
    """(before, after) masks of the whole moving part (module docstring). ``seen``: the clouds'
    :class:`~houseditto.pipeline.geometric.visibility.SeenSpace` (before, after), when their cameras
    are known."""
    from houseditto.geometry import rotation_angle

    translation = _is_translation(r, t, cfg)
    rotating = rotation_angle(r) >= np.deg2rad(cfg.revolute_min_deg)
    fits_m = cfg.inlier_m if translation else cfg.clip_m
    seen = seen if seen is not None else (None, None)
    sides, lefts = [], []
    for cm, other_seen in zip(cloud_motions(b, a, r, t, c0, c1, cfg, cache), (seen[1], seen[0])):
        carried = carry(cm, cfg.segment_reach_m, fits_m, cfg)
        explained = carried.explained.copy()
        loose = np.flatnonzero(explained & (carried.d_moved >= cfg.inlier_m))
        if rotating and len(loose):
            # carried only roughly onto the other cloud: it must land on a surface facing its way
            faces = np.abs(np.einsum("ni,ni->n", surface_normals(cm.src, loose) @ cm.turn,
                                     surface_normals(cm.other, carried.landing[loose])))
            explained[loose[faces < np.cos(np.deg2rad(cfg.facing_deg))]] = False
        left, covered = np.zeros(len(cm.src), bool), np.zeros(len(cm.src), bool)
        if other_seen is not None:
            left, covered = _free_space(cm, carried, explained, other_seen, translation, cfg)
        sides.append(evidence(cm, carried, explained, covered, cfg))
        lefts.append(left)
    masks = sliding_part_extension((b, a), sides, t, cfg, lefts) if translation else [s.core for s in sides]
    return tuple(attached_components(xyz, m, left, cfg.link_m, cfg.link_m)
                 for xyz, m, left in zip((b, a), masks, lefts))


def _free_space(cm, carried, explained, other_seen, translation: bool, cfg: GeometryConfig):
    """(left, covered) masks of one cloud from the other cloud's free space (module docstring):
    ``left``: gone from its place and not lost where the motion carries it; ``covered`` (a
    translation's only): explained, its place not seen empty, landing on a point that stayed put."""
    near, d_moved = carried.near, carried.d_moved
    gone, lost = near & (cm.d_still >= cfg.change_m), near & (d_moved >= cfg.change_m)
    gone[gone] = other_seen.seen_empty(cm.src[gone])
    lost[lost] = other_seen.seen_empty(cm.moved[lost])
    left = gone & ~lost
    covered = np.zeros(len(cm.src), bool)
    if translation:  # only a translation's extension asks for it
        covered = explained & (cm.d_still >= cfg.change_m) & ~gone
        covered &= np.append(cm.other_still, cfg.clip_m)[carried.landing] < cfg.inlier_m
    return left, covered
