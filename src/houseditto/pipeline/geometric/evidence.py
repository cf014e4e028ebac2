"""What two clouds say about motion, point by point: change detection, the floor, connected pieces,
and how well a rigid motion explains each point compared with staying put.

All clouds are (N, 3) float64, metres, world frame (z up); masks are (N,) bool over a cloud.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from houseditto.conventions import unit
from houseditto.pipeline.geometric.config import GeometryConfig


def off_floor(xyz: np.ndarray, cfg: GeometryConfig) -> np.ndarray:
    """(N,) bool: points not on the floor (world z up). The floor never moves, but a part pulled over it
    hides some of it, and moving floor points along the floor lands them on floor again: left in,
    the floor reads as moving wherever an opened drawer or door covers it. The floor band is
    ``floor_m`` above the ``floor_quantile`` height, when it holds ``floor_min_fraction`` of the points."""
    z = xyz[:, 2]
    band = z < np.quantile(z, cfg.floor_quantile) + cfg.floor_m
    return ~band if band.mean() >= cfg.floor_min_fraction else np.ones(len(xyz), bool)


def changed_points(b: np.ndarray, a: np.ndarray, c0, c1, cfg: GeometryConfig) -> tuple[np.ndarray, np.ndarray]:
    """(before, after) masks: points within ``reach_m`` of their cloud's contact (``c0``, ``c1`` (3,))
    and off the floor with no counterpart within ``change_m`` in the other cloud — what moved, seen
    without a network."""
    from houseditto.geometry import nn_tree

    def side(src, dst, contact):
        out = np.zeros(len(src), bool)
        near = np.flatnonzero((np.linalg.norm(src - contact, axis=1) < cfg.reach_m) & off_floor(src, cfg))
        out[near] = nn_tree(dst).query(src[near], distance_upper_bound=cfg.change_m)[0] > cfg.change_m
        return out

    return side(b, a, c0), side(a, b, c1)


def _components(pts: np.ndarray, link_m: float):
    """Connected-component labels (M,) of ``pts`` (M, 3) (points ≤ ``link_m`` apart are linked) and
    their k-d tree."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from houseditto.geometry import nn_tree

    tree = nn_tree(pts)
    pairs = tree.query_pairs(link_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts)))
    return connected_components(graph, directed=False)[1], tree


def contact_component(xyz: np.ndarray, mask: np.ndarray, contact, link_m: float) -> np.ndarray:
    """The part of ``mask`` connected (through masked points ≤ ``link_m`` apart) to the masked point
    nearest ``contact`` (3,) — the part the gripper held is one piece; occlusion artefacts elsewhere
    are not."""
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return mask
    labels, tree = _components(xyz[idx], link_m)
    seed = tree.query(contact)[1]
    out = np.zeros_like(mask)
    out[idx[labels == labels[seed]]] = True
    return out


def attached_components(xyz: np.ndarray, core: np.ndarray, extra: np.ndarray, link_m: float,
                        attach_m: float) -> np.ndarray:
    """``core`` plus the pieces of ``extra`` (connected through ``link_m``) that come within
    ``attach_m`` (m) of ``core`` or of a piece already attached — a drawer's tray seen past the shadow
    its front casts, in the pieces its own walls cut it into."""
    from houseditto.geometry import nn_tree

    idx = np.flatnonzero(extra & ~core)
    if len(idx) == 0 or not core.any():
        return core
    labels, _ = _components(xyz[idx], link_m)
    out, frontier = core.copy(), core.copy()
    pending = np.ones(labels.max() + 1, bool)
    while frontier.any() and pending.any():
        gap = np.full(len(pending), np.inf)
        np.minimum.at(gap, labels, nn_tree(xyz[frontier]).query(xyz[idx], distance_upper_bound=attach_m)[0])
        new = pending & (gap <= attach_m)
        pending &= ~new
        frontier = np.zeros_like(core)
        frontier[idx[new[labels]]] = True
        out |= frontier
    return out


def surface_normals(xyz: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Unsigned unit normals (PCA of the nearest neighbours) of ``xyz[at]``, (len(at), 3)."""
    from houseditto.geometry import estimate_normals

    return estimate_normals(xyz, xyz[:1], at=at)


def cross_basis(u: np.ndarray, ref, alt, swap_cos: float) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (3,) completing the unit ``u`` (3,) to a right-handed orthonormal frame
    (``u``, e1, e2); e1 is across ``u`` and ``ref`` (3,), or ``alt`` (3,) once ``|u · ref|`` reaches
    ``swap_cos`` (nearly parallel)."""
    e1 = unit(np.cross(u, ref if abs(u @ np.asarray(ref)) < swap_cos else alt))
    return e1, np.cross(u, e1)


class MotionEvidence(NamedTuple):
    """What a motion says about one cloud's points ((N,) masks and distances, metres): ``core``
    explained and connected to the contact; ``explained`` anywhere; ``uncovered``: the explained
    points connected to the contact without those merely *covered* — explained only because a
    surface sliding along itself lands on itself (see
    :func:`~houseditto.pipeline.geometric.segmentation.part_segmentation`); ``d_moved`` /
    ``d_still``: distance to the other cloud when moved / staying put (clipped at ``clip_m``);
    ``near``: within reach."""

    core: np.ndarray
    explained: np.ndarray
    uncovered: np.ndarray
    d_moved: np.ndarray
    d_still: np.ndarray
    near: np.ndarray


def segmentation_cache(b: np.ndarray, a: np.ndarray, cfg: GeometryConfig) -> tuple:
    """What a segmentation needs of two clouds whatever the motion: their trees
    ``(nn_tree(a), nn_tree(b))`` and each point's distance to the other cloud (clipped at ``clip_m``:
    farther, neither explanation fits), ``[before (N_b,), after (N_a,)]``."""
    from houseditto.geometry import nn_tree

    bound = cfg.clip_m
    tree_a, tree_b = nn_tree(a), nn_tree(b)
    still = [np.minimum(tree.query(src, distance_upper_bound=bound)[0], bound)
             for src, tree in ((b, tree_a), (a, tree_b))]
    return (tree_a, tree_b), still


class CloudMotion(NamedTuple):
    """One cloud seen through a motion ``x ↦ R x + t`` of the part: ``src`` (N, 3) the cloud,
    ``moved`` (N, 3) where the motion carries it (the inverse motion for the after cloud), ``turn``
    (3, 3) the rotation carrying its row vectors the same way, ``other`` (M, 3) the other cloud and
    ``tree`` its k-d tree, ``d_still`` (N,) / ``other_still`` (M,) the clipped distances of each cloud
    to the other, ``contact`` (3,) the contact in this cloud."""

    src: np.ndarray
    moved: np.ndarray
    turn: np.ndarray
    other: np.ndarray
    tree: object
    d_still: np.ndarray
    other_still: np.ndarray
    contact: np.ndarray


def cloud_motions(b, a, r, t, c0, c1, cfg: GeometryConfig, cache=None) -> tuple[CloudMotion, CloudMotion]:
    """The (before, after) :class:`CloudMotion` of the motion ``(r (3, 3), t (3,))``; ``cache``:
    :func:`segmentation_cache` of the clouds (computed when None)."""
    (tree_a, tree_b), (still_b, still_a) = cache if cache is not None else segmentation_cache(b, a, cfg)
    return (CloudMotion(b, b @ r.T + t, r.T, a, tree_a, still_b, still_a, c0),
            CloudMotion(a, (a - t) @ r, r, b, tree_b, still_a, still_b, c1))


class Carried(NamedTuple):
    """Where a motion carries one cloud's points ((N,) arrays): ``near`` within reach of the contact
    and off the floor; ``d_moved`` distance (m) of the moved point to the other cloud (clipped at
    ``clip_m``); ``landing`` index of the other cloud's point it lands on (M for none); ``explained``:
    near, landing within the fit tolerance, and better than staying put by ``margin_m``."""

    near: np.ndarray
    d_moved: np.ndarray
    landing: np.ndarray
    explained: np.ndarray


def carry(cm: CloudMotion, reach_m: float, fits_m: float, cfg: GeometryConfig) -> Carried:
    """:class:`Carried` of ``cm`` within ``reach_m`` of its contact, a moved point explained when it
    lands within ``fits_m`` (m) of the other cloud."""
    bound = cfg.clip_m  # farther than this: neither explains the point
    near = (np.linalg.norm(cm.src - cm.contact, axis=1) < reach_m) & off_floor(cm.src, cfg)
    d_moved = np.full(len(cm.src), bound)  # farther: clipped to bound
    landing = np.full(len(cm.src), len(cm.other_still))
    d_moved[near], landing[near] = cm.tree.query(cm.moved[near], distance_upper_bound=bound)
    d_moved = np.minimum(d_moved, bound)
    explained = near & (d_moved < fits_m) & (d_moved + cfg.margin_m < cm.d_still)
    return Carried(near, d_moved, landing, explained)


def evidence(cm: CloudMotion, carried: Carried, explained: np.ndarray, covered: np.ndarray | None,
             cfg: GeometryConfig) -> MotionEvidence:
    """:class:`MotionEvidence` of one cloud from its (possibly filtered) ``explained`` mask and the
    points merely ``covered`` (None: none)."""
    core = contact_component(cm.src, explained, cm.contact, cfg.link_m)
    uncovered = core
    if covered is not None and covered.any():
        uncovered = contact_component(cm.src, explained & ~covered, cm.contact, cfg.link_m)
    return MotionEvidence(core, explained, uncovered, carried.d_moved, cm.d_still, carried.near)
