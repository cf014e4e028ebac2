"""Masks of a translating part grown over what point-to-point evidence cannot decide.

A drawer's tray and sides, or a sliding panel's face, lie along the motion: moving them along
``u = t/|t|`` lands them on themselves, so staying put explains them as well as the motion does; and
a drawer's interior revealed by opening has no counterpart at all. Such *undecided* points are taken
as mobile where they lie in the part's *footprint* (:func:`footprint_masks`, across ``u``, of the
points the motion explains: a translation leaves those cross coordinates unchanged) and within the
part's extent along ``u`` — the span of the explained points of both clouds (in the before frame),
trimmed by ``extent_quantile`` and widened by ``inlier_m`` — and kept when they attach
(:func:`~houseditto.pipeline.geometric.evidence.attached_components`) to the explained points.

- :func:`sliding_fit_extension` (the points to fit) grows only over surfaces along the motion (both
  explanations fit) within the footprint and the span, attaching within ``attach_fit_links * link_m``:
  a revealed tray has no counterpart to fit, and what lies behind a thin front may as well be the
  carcass's shelves.
- :func:`sliding_part_extension` (the whole part reported) also grows over points neither
  explanation fits (by ``change_m``); both kinds must lie ``inset_m`` inside the footprint (the
  carcass walls and top a drawer slides between lie at its front's edge); explained pieces the
  surfaces along the motion cut off from the contact (a drawer's back panel) join as well; the extent
  is open on the side of the undecided points when the span is a front thinner than ``thin_front_m``
  (a drawer's tray lies behind its front, however deep); pieces attach within
  ``attach_part_links * link_m`` (the front, or the carcass rail above it, hides the tray just behind
  it). A *sliding panel* (the explained points, less those merely covered, form a plane containing
  ``u``: :func:`sliding_plane`) is different: its explained points are the strips at its two ends, and
  it may reach past the view. Its mask grows over every point of that plane within the footprint,
  however far along ``u``, and over nothing behind it.

``clouds``: (before (N_b, 3), after (N_a, 3)) float64, metres, world frame; ``sides``: per cloud, the
:class:`~houseditto.pipeline.geometric.evidence.MotionEvidence` of the motion; ``t`` (3,) m.
"""

from __future__ import annotations

import numpy as np

from houseditto.pipeline.geometric.config import GeometryConfig
from houseditto.pipeline.geometric.evidence import attached_components, cross_basis

PLANE_MIN_POINTS = 3
"""Fewest points whose SVD has a third singular vector (a plane's normal): a shape requirement."""


def footprint_masks(cross: list, cores: list, cfg: GeometryConfig) -> tuple[list, list]:
    """Where each cloud's points fall on a translating part's footprint — the cross-motion extent of
    its explained ``cores`` (``cross``: per cloud, (n, 2) coordinates across the motion, metres),
    rasterised at ``footprint_m`` with holes of up to ``footprint_close_cells`` cells closed. Returns
    per cloud (inside the footprint grown by one cell, inside the footprint shrunk by ``inset_m``): a
    drawer's box is narrower than its front, and the carcass walls it slides between lie at the
    front's edge. The raster is padded by ``footprint_close_cells + 1`` cells around the cores, room
    for the closing and the one-cell growth."""
    from scipy import ndimage

    cell_m = cfg.footprint_m
    pts = np.concatenate([c[m] for c, m in zip(cross, cores)])
    pad = cfg.footprint_close_cells + 1
    lo = pts.min(axis=0) - pad * cell_m
    ij = np.floor((pts - lo) / cell_m).astype(np.int64)
    grid = np.zeros(tuple(ij.max(axis=0) + pad + 1), bool)
    grid[ij[:, 0], ij[:, 1]] = True
    grid = ndimage.binary_closing(grid, iterations=cfg.footprint_close_cells)
    shrink = round(cfg.inset_m / cell_m)
    grown = ndimage.binary_dilation(grid)
    shrunk = ndimage.binary_erosion(grid, iterations=shrink) if shrink else grid

    def lookup(g, xy):
        k = np.floor((xy - lo) / cell_m).astype(np.int64)
        ok = (k >= 0).all(axis=1) & (k < g.shape).all(axis=1)
        out = np.zeros(len(xy), bool)
        out[ok] = g[k[ok, 0], k[ok, 1]]
        return out

    return [lookup(grown, c) for c in cross], [lookup(shrunk, c) for c in cross]


def sliding_plane(core: np.ndarray, u: np.ndarray, cfg: GeometryConfig) -> tuple | None:
    """(centroid (3,), unit normal (3,)) of the explained points ``core`` (n, 3, before frame) when they
    form a plane (thinner than ``inlier_m``, fitted to at most ``plane_samples`` of them) that contains
    the motion direction ``u`` (3,) within ``plane_tol_deg`` — a sliding panel, whose explained strips
    (the edge it uncovered, the edge it covered) say nothing of its extent — else None."""
    if len(core) < PLANE_MIN_POINTS:
        return None
    pts = core[np.linspace(0, len(core) - 1, min(len(core), cfg.plane_samples)).astype(int)]
    centroid = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - centroid, full_matrices=False)
    thin = sv[-1] / np.sqrt(len(pts)) < cfg.inlier_m
    return (centroid, vt[-1]) if thin and abs(float(vt[-1] @ u)) < np.sin(np.deg2rad(cfg.plane_tol_deg)) else None


class _Motion:
    """A translation ``t`` seen along and across its direction: ``u`` (3,) unit, ``d`` its length (m),
    ``cross`` per cloud (n, 2) coordinates across ``u``, ``along`` per cloud (n,) coordinates along ``u``
    in the before frame (the after cloud shifted back by ``d``)."""

    def __init__(self, clouds, t: np.ndarray, cfg: GeometryConfig):
        self.d = float(np.linalg.norm(t))
        self.u = t / self.d
        e1, e2 = cross_basis(self.u, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], cfg.basis_swap_cos)
        self.cross = [np.stack([xyz @ e1, xyz @ e2], 1) for xyz in clouds]
        self.along = [clouds[0] @ self.u, clouds[1] @ self.u - self.d]


def _span(along: list, shown: list, cfg: GeometryConfig) -> tuple[float, float]:
    """(lo, hi) m along the motion: the ``extent_quantile`` span of the ``shown`` points, widened by
    ``inlier_m``."""
    span = np.concatenate([s[m] for s, m in zip(along, shown)])
    q = cfg.extent_quantile
    lo, hi = np.quantile(span, [q, 1 - q]) + np.array([-cfg.inlier_m, cfg.inlier_m])
    return lo, hi


def _attach(clouds, cores, undecided, along, lo, hi, attach_m: float, cfg: GeometryConfig) -> list[np.ndarray]:
    """Per cloud: ``cores`` plus the pieces of ``undecided`` within [lo, hi] along the motion that
    attach within ``attach_m``."""
    return [attached_components(xyz, core, m & (s >= lo) & (s <= hi), cfg.link_m, attach_m)
            for xyz, core, m, s in zip(clouds, cores, undecided, along)]


def sliding_fit_extension(clouds, sides, t: np.ndarray, cfg: GeometryConfig) -> list[np.ndarray]:
    """Per cloud, the mask of the points to fit of a part translated by ``t`` (module docstring)."""
    motion = _Motion(clouds, t, cfg)
    cores = [s.core for s in sides]
    if sum(int(c.sum()) for c in cores) < cfg.min_points:
        return cores
    inside, _ = footprint_masks(motion.cross, cores, cfg)
    undecided = [ev.near & (ev.d_moved < cfg.inlier_m) & (ev.d_still < cfg.inlier_m) & on & ~ev.core
                 for ev, on in zip(sides, inside)]
    lo, hi = _span(motion.along, cores, cfg)
    return _attach(clouds, cores, undecided, motion.along, lo, hi, cfg.attach_fit_links * cfg.link_m, cfg)


def sliding_part_extension(clouds, sides, t: np.ndarray, cfg: GeometryConfig, gone=None) -> list[np.ndarray]:
    """Per cloud, the mask of the whole part translated by ``t`` (module docstring). ``gone``: per
    cloud, (n,) points seen to have left their place, which widen the footprint — a front pulled out
    of the after view is explained only where it is still seen."""
    motion = _Motion(clouds, t, cfg)
    uncovered = [s.uncovered for s in sides]
    plane = sliding_plane(np.concatenate([clouds[0][uncovered[0]], clouds[1][uncovered[1]] - t]), motion.u, cfg)
    cores = uncovered if plane is not None else [s.core for s in sides]
    if sum(int(c.sum()) for c in cores) < cfg.min_points:
        return cores
    shown = cores if gone is None else [c | g for c, g in zip(cores, gone)]
    inside, inset = footprint_masks(motion.cross, shown, cfg)
    if plane is not None:  # a sliding panel: its plane within the footprint, however far, nothing behind it
        undecided = [ev.near & on & (np.abs((xyz - shift * motion.u - plane[0]) @ plane[1]) < cfg.inlier_m) & ~core
                     for xyz, on, ev, core, shift in zip(clouds, inside, sides, cores, (0.0, motion.d))]
        return _attach(clouds, cores, undecided, motion.along, -np.inf, np.inf, cfg.attach_part_links * cfg.link_m,
                       cfg)
    undecided, pieces = [], []
    for on, within, ev in zip(inside, inset, sides):
        both = (ev.d_moved < cfg.inlier_m) & (ev.d_still < cfg.inlier_m) & within
        neither = (ev.d_moved >= cfg.change_m) & (ev.d_still >= cfg.change_m) & within
        # explained but cut off from the contact by surfaces along the motion: a drawer's back panel
        pieces.append(ev.explained & on & ~ev.core)
        undecided.append(ev.near & (both | neither | pieces[-1]) & ~ev.core)
    lo, hi = _span(motion.along, [c | x for c, x in zip(cores, pieces)], cfg)
    if hi - lo < cfg.thin_front_m:  # a front: open the extent towards the undecided points
        pending = np.concatenate([s[m] for s, m in zip(motion.along, undecided)])
        span = np.concatenate([s[c | x] for s, c, x in zip(motion.along, cores, pieces)])
        if len(pending) and np.median(pending) < np.median(span):
            lo = -np.inf
        else:
            hi = np.inf
    return _attach(clouds, cores, undecided, motion.along, lo, hi, cfg.attach_part_links * cfg.link_m, cfg)
