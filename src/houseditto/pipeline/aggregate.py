"""One :class:`JointEstimate` per interaction: robust consensus of the network's dense predictions,
then a geometric stage that fits the rigid motion of the predicted mobile points.

Network consensus over points predicted mobile (probability > 0.5; the top 5% when none is):
joint type by mean probability, axis by the median of sign-aligned unit vectors, pivot by the median
of the points' predicted feet on the axis, state by the median.

Geometric stage (:func:`refine_with_geometry`): contact-anchored multi-start ICP
(:func:`fit_moving_part`, seeded also by the network's motion) of two point
sets — the points the network calls mobile, and the points that changed between the clouds (no
counterpart within ``change_m``). The better fit (explained fraction, near-ties by residual)
replaces the network's joint when it is good — inlier ratio ≥ ``min_inliers`` and residual ≤
``max_rmse_m`` — its motion re-segments both clouds (a point is mobile when the motion explains it
better than staying put; with the cameras known, also where they saw its place empty), and the
result records which stage won. A fit that fails acceptance, but not by much (inlier ratio at
least half ``min_inliers``), still replaces the network's joint when it explains more of the scene
than the network's motion does (by > ``score_tie``; source
:data:`UNACCEPTED_FIT`, which refinement and merging do not count as accepted).
:func:`geometric_only` is the change-detection fit alone: the classical baseline.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE, closest_point_on_line, unit
from houseditto.types import JointEstimate


@dataclass(frozen=True)
class GeometryConfig:
    """Fit acceptance (``min_inliers``, ``max_rmse_m``); change detection and fitting (``change_m``,
    ``reach_m`` from the contact; the fitted motion's final segmentation reaches ``segment_reach_m``:
    a room door is taller than the neighbourhood worth fitting); the largest rotation one pull can
    cause (``max_rotation_deg``: a flat symmetric panel fits as well flipped by 180°); motion
    re-segmentation ``margin_m`` (and ``thin_front_m``, ``footprint_m``, ``inset_m``:
    :func:`sliding_extension`); the candidates' tie (``score_tie``, :func:`fit_moving_part`); the
    floor band (``floor_m`` above the cloud's lowest percentile, when it holds ``floor_min_fraction``
    of the points); free-space z-buffers (``seen_bin_rad``, ``seen_tol_m``:
    :class:`~houseditto.pipeline.visibility.SeenSpace`); the facing test of a rotation's loose matches
    (``facing_deg``, :func:`motion_segmentation`). Metres, degrees, radians."""

    min_inliers: float = 0.7
    max_rmse_m: float = 0.008
    revolute_min_deg: float = 2.0
    min_points: int = 30
    change_m: float = 0.02
    reach_m: float = 0.8
    segment_reach_m: float = 1.5
    margin_m: float = 0.005
    inlier_m: float = 0.015
    link_m: float = 0.025
    score_tie: float = 0.01
    floor_m: float = 0.015
    floor_min_fraction: float = 0.05
    thin_front_m: float = 0.2
    footprint_m: float = 0.01
    inset_m: float = 0.01
    seen_bin_rad: float = 0.012
    seen_tol_m: float = 0.03
    max_rotation_deg: float = 150.0
    facing_deg: float = 30.0


UNACCEPTED_FIT = "geometry, unaccepted"
"""``JointEstimate.source`` of a fit that failed acceptance yet explains more of the scene than the
network's motion: its joint is kept, but refinement and merging treat it as unaccepted."""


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


def motion_of(est: JointEstimate) -> tuple[np.ndarray, np.ndarray]:
    """The rigid motion (R, t) the estimate describes."""
    from scipy.spatial.transform import Rotation

    if est.joint_type == PRISMATIC:
        return np.eye(3), est.axis * est.state
    r = Rotation.from_rotvec(est.axis * est.state).as_matrix()
    return r, est.pivot - r @ est.pivot


def off_floor(xyz: np.ndarray, cfg: GeometryConfig) -> np.ndarray:
    """Points not on the floor (world z up). The floor never moves, but a part pulled over it hides
    some of it, and moving floor points along the floor lands them on floor again: left in, the
    floor reads as moving wherever an opened drawer or door covers it."""
    z = xyz[:, 2]
    band = z < np.quantile(z, 0.01) + cfg.floor_m
    return ~band if band.mean() >= cfg.floor_min_fraction else np.ones(len(xyz), bool)


def changed_points(b: np.ndarray, a: np.ndarray, c0, c1, cfg: GeometryConfig) -> tuple[np.ndarray, np.ndarray]:
    """Points (within ``reach_m`` of the contact) with no counterpart within ``change_m`` in the other
    cloud: what moved, seen without a network."""
    from scipy.spatial import cKDTree

    def side(src, dst, contact):
        out = np.zeros(len(src), bool)
        near = np.flatnonzero((np.linalg.norm(src - contact, axis=1) < cfg.reach_m) & off_floor(src, cfg))
        out[near] = cKDTree(dst).query(src[near], distance_upper_bound=cfg.change_m)[0] > cfg.change_m
        return out

    return side(b, a, c0), side(a, b, c1)


def _components(pts: np.ndarray, link_m: float):
    """Connected-component labels of ``pts`` (points ≤ ``link_m`` apart are linked) and their tree."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    tree = cKDTree(pts)
    pairs = tree.query_pairs(link_m, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(pts), len(pts)))
    return connected_components(graph, directed=False)[1], tree


def contact_component(xyz: np.ndarray, mask: np.ndarray, contact, link_m: float) -> np.ndarray:
    """The part of ``mask`` connected (through masked points ≤ ``link_m`` apart) to the masked point
    nearest ``contact`` — the part the gripper held is one piece; occlusion artefacts elsewhere are not."""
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
    ``attach_m`` of ``core`` or of a piece already attached — a drawer's tray seen past the shadow
    its front casts, in the pieces its own walls cut it into."""
    from scipy.spatial import cKDTree

    idx = np.flatnonzero(extra & ~core)
    if len(idx) == 0 or not core.any():
        return core
    labels, _ = _components(xyz[idx], link_m)
    out, frontier = core.copy(), core.copy()
    pending = np.ones(labels.max() + 1, bool)
    while frontier.any() and pending.any():
        gap = np.full(len(pending), np.inf)
        np.minimum.at(gap, labels, cKDTree(xyz[frontier]).query(xyz[idx], distance_upper_bound=attach_m)[0])
        new = pending & (gap <= attach_m)
        pending &= ~new
        frontier = np.zeros_like(core)
        frontier[idx[new[labels]]] = True
        out |= frontier
    return out


class MotionEvidence(NamedTuple):
    """What a motion says about one cloud's points (masks and distances, metres): ``core`` explained
    and connected to the contact; ``explained`` anywhere; ``uncovered``: the explained points
    connected to the contact without those merely *covered* — explained only because a surface
    sliding along itself lands on itself (see :func:`motion_segmentation`); ``d_moved`` /
    ``d_still``: distance to the other cloud when moved / staying put (clipped at ``4 inlier_m``);
    ``near``: within reach."""

    core: np.ndarray
    explained: np.ndarray
    uncovered: np.ndarray
    d_moved: np.ndarray
    d_still: np.ndarray
    near: np.ndarray


def surface_normals(xyz: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Unsigned unit normals (PCA of 12 neighbours) of ``xyz[at]``, (len(at), 3)."""
    from houseditto.geometry import estimate_normals

    return estimate_normals(xyz, xyz[:1], at=at)


def segmentation_cache(b: np.ndarray, a: np.ndarray, cfg: GeometryConfig) -> tuple:
    """What :func:`motion_segmentation` needs of two clouds whatever the motion: their trees
    ``(cKDTree(a), cKDTree(b))`` and each point's distance to the other cloud (clipped at
    ``4 inlier_m``: farther, neither explanation fits), (before, after)."""
    from scipy.spatial import cKDTree

    bound = 4 * cfg.inlier_m
    tree_a, tree_b = cKDTree(a), cKDTree(b)
    still = [np.minimum(tree.query(src, distance_upper_bound=bound)[0], bound)
             for src, tree in ((b, tree_a), (a, tree_b))]
    return (tree_a, tree_b), still


def motion_segmentation(b: np.ndarray, a: np.ndarray, r: np.ndarray, t: np.ndarray, c0, c1,
                        cfg: GeometryConfig, cache=None, whole_part: bool = False,
                        seen=None) -> tuple[np.ndarray, np.ndarray]:
    """Mobile masks of both clouds given the part's motion ``x ↦ R x + t``: a point is mobile when
    the motion explains it better (by ``margin_m``) than staying put — carried within ``4 inlier_m``
    of the other cloud by a rotation, whose fit error grows with the distance from the hinge, within
    ``inlier_m`` by a translation — within ``reach_m`` of the contact, and connected to the contact
    (:func:`contact_component`); a translation's masks are extended over the surfaces it slides
    along (:func:`sliding_extension`) — the points to fit. With ``whole_part`` (the segmentation
    reported): within ``segment_reach_m``, and extended over what neither cloud explains too.
    ``cache``: :func:`segmentation_cache` of the clouds.

    ``seen``: the clouds' :class:`~houseditto.pipeline.visibility.SeenSpace` (before, after), when
    their cameras are known. Then, in the reported segmentation, a point whose place the other
    cloud's cameras saw empty has left it (*gone*), and one whose moved place they saw empty did not
    go there (*lost*): a gone point the motion does not lose is mobile even without a counterpart — a
    drawer's tray pulled out past the carcass, seen where the closed front was — when it touches
    (within ``link_m``) the part found so far; and an explained point whose place they did not see
    empty, carried onto a point that stayed put (within ``inlier_m``), is merely *covered*: a fixed
    panel the sliding one moved in front of lands on itself when slid along itself.

    In the reported segmentation a rotation's loose matches (carried farther than ``inlier_m``) count
    only where the two surfaces face the same way (normals within ``facing_deg``): a shelf revealed
    behind a door, turned back, lands near the closed door — crosswise."""
    from houseditto.geometry import rotation_angle

    (tree_a, tree_b), (still_b, still_a) = cache if cache is not None else segmentation_cache(b, a, cfg)
    bound = 4 * cfg.inlier_m  # farther than this: neither explains the point
    reach_m = cfg.segment_reach_m if whole_part else cfg.reach_m
    translation = rotation_angle(r) < np.deg2rad(cfg.revolute_min_deg) and np.linalg.norm(t) > cfg.change_m
    fits = cfg.inlier_m if translation else bound

    def side(src, tree, moved, turn, other, d_still, other_still, contact, other_seen):
        near = (np.linalg.norm(src - contact, axis=1) < reach_m) & off_floor(src, cfg)
        d_moved = np.full(len(src), bound)  # farther: clipped to bound
        landing = np.full(len(src), len(other_still))  # the other cloud's point the motion carries it to
        d_moved[near], landing[near] = tree.query(moved[near], distance_upper_bound=bound)
        d_moved = np.minimum(d_moved, bound)
        explained = near & (d_moved < fits) & (d_moved + cfg.margin_m < d_still)
        loose = np.flatnonzero(explained & (d_moved >= cfg.inlier_m))
        if whole_part and rotation_angle(r) >= np.deg2rad(cfg.revolute_min_deg) and len(loose):
            # carried only roughly onto the other cloud: it must land on a surface facing its way (a
            # shelf revealed behind a door lands near the closed door, but crosswise)
            faces = np.abs(np.einsum("ni,ni->n", surface_normals(src, loose) @ turn,
                                     surface_normals(other, landing[loose])))
            explained[loose[faces < np.cos(np.deg2rad(cfg.facing_deg))]] = False
        left, covered = np.zeros(len(src), bool), np.zeros(len(src), bool)
        if other_seen is not None and whole_part:
            gone, lost = near & (d_still >= cfg.change_m), near & (d_moved >= cfg.change_m)
            gone[gone] = other_seen.seen_empty(src[gone])
            lost[lost] = other_seen.seen_empty(moved[lost])
            left = gone & ~lost
            # explained, but its place is hidden rather than seen empty, and it lands where the other
            # cloud did not change: a fixed panel the sliding one moved in front of, "carried" along
            # itself onto itself
            if translation:  # only a translation's extension asks for it
                covered = explained & (d_still >= cfg.change_m) & ~gone
                covered &= np.append(other_still, bound)[landing] < cfg.inlier_m
        core = contact_component(src, explained, contact, cfg.link_m)
        uncovered = contact_component(src, explained & ~covered, contact, cfg.link_m) if covered.any() else core
        return MotionEvidence(core, explained, uncovered, d_moved, d_still, near), left

    seen = seen if seen is not None else (None, None)
    (sides_b, left_b), (sides_a, left_a) = (side(b, tree_a, b @ r.T + t, r.T, a, still_b, still_a, c0, seen[1]),
                                            side(a, tree_b, (a - t) @ r, r, b, still_a, still_b, c1, seen[0]))
    sides = [sides_b, sides_a]
    lefts = (left_b, left_a)
    masks = sliding_extension((b, a), sides, t, cfg, whole_part, lefts) if translation else [s.core for s in sides]
    return tuple(attached_components(xyz, m, left, cfg.link_m, cfg.link_m)
                 for xyz, m, left in zip((b, a), masks, lefts))


def footprint_masks(cross: list, cores: list, cell_m: float, inset_m: float) -> tuple[list, list]:
    """Where each cloud's points fall on a translating part's footprint — the cross-motion extent of
    its explained ``cores`` (``cross``: per cloud, n×2 coordinates across the motion, metres), rasterised
    at ``cell_m`` with holes of up to two cells closed. Returns per cloud (inside the footprint grown
    by one cell, inside the footprint shrunk by ``inset_m``): a drawer's box is narrower than its
    front, and the carcass walls it slides between lie at the front's edge."""
    from scipy import ndimage

    pts = np.concatenate([c[m] for c, m in zip(cross, cores)])
    pad = 3
    lo = pts.min(axis=0) - pad * cell_m
    ij = np.floor((pts - lo) / cell_m).astype(np.int64)
    grid = np.zeros(tuple(ij.max(axis=0) + pad + 1), bool)
    grid[ij[:, 0], ij[:, 1]] = True
    grid = ndimage.binary_closing(grid, iterations=2)
    shrink = round(inset_m / cell_m)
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
    """(centroid, unit normal) of the explained points ``core`` (n, 3, before frame) when they form
    a plane (thinner than ``inlier_m``) that contains the motion direction ``u`` within 10° — a
    sliding panel, whose explained strips (the edge it uncovered, the edge it covered) say nothing
    of its extent — else None."""
    if len(core) < 3:
        return None
    pts = core[np.linspace(0, len(core) - 1, min(len(core), 2000)).astype(int)]
    centroid = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - centroid, full_matrices=False)
    thin = sv[2] / np.sqrt(len(pts)) < cfg.inlier_m
    return (centroid, vt[2]) if thin and abs(float(vt[2] @ u)) < np.sin(np.deg2rad(10.0)) else None


def sliding_extension(clouds, sides, t: np.ndarray, cfg: GeometryConfig, whole_part: bool = True,
                      gone=None) -> list[np.ndarray]:
    """Mobile masks of a part translated by ``t``, grown over what point-to-point evidence cannot decide.

    A drawer's tray and sides, or a sliding panel's face, lie along the motion: moving them along
    ``u = t/|t|`` lands them on themselves, so staying put explains them as well as the motion does;
    and a drawer's interior revealed by opening has no counterpart at all. Such points — both
    explanations fit (within ``inlier_m``) or neither does (by ``change_m``) — are taken as mobile
    where they lie in the part's *footprint* (:func:`footprint_masks`, across ``u``, of the points
    the motion explains: a translation leaves those cross coordinates unchanged; points neither
    explanation fits — and, with ``whole_part``, points both fit — must lie ``inset_m`` inside it:
    the carcass walls and top a drawer slides between lie at its front's edge) and within the
    part's extent along ``u``. With ``whole_part``, explained pieces the surfaces along the motion cut
    off from the contact (a drawer's back panel) join as well. The extent is the span of the
    explained points of both clouds (in the before frame), open on the side where the undecided points
    lie when that span is a front thinner than ``thin_front_m`` (a drawer's tray lies behind its front,
    however deep). Grown pieces are kept when they come within ``4 link_m`` of the explained points,
    ``8 link_m`` with ``whole_part`` (the front, or the carcass rail above it, hides the tray just
    behind it).

    A *sliding panel* (with ``whole_part``: the explained points, less those merely covered, form a
    plane containing ``u``, :func:`sliding_plane`) is different: its explained points are the strips
    at its two ends, and it may reach past the view. Its mask grows over every point of that plane
    within the footprint, however far along ``u``, and over nothing behind it.

    ``sides``: per cloud, the :class:`MotionEvidence` of the motion; ``gone``: per cloud, points seen
    to have left their
    place (:func:`motion_segmentation`), which widen the footprint — a front pulled out of the after
    view is explained only where it is still seen. ``whole_part=False`` (the points to fit) grows only
    over surfaces along the motion within the span of the explained points: a revealed tray has no
    counterpart to fit, and what lies behind a thin front may as well be the carcass's shelves.
    """
    d = float(np.linalg.norm(t))
    u = t / d
    e1 = unit(np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0]))
    e2 = np.cross(u, e1)
    cross = [np.stack([xyz @ e1, xyz @ e2], 1) for xyz in clouds]
    cores = [s.core for s in sides]
    plane = None
    if whole_part:
        uncovered = [s.uncovered for s in sides]
        plane = sliding_plane(np.concatenate([clouds[0][uncovered[0]], clouds[1][uncovered[1]] - t]), u, cfg)
        cores = uncovered if plane is not None else cores
    along = [clouds[0] @ u, clouds[1] @ u - d]  # before-frame coordinate along u
    if sum(int(c.sum()) for c in cores) < cfg.min_points:
        return cores
    shown = cores if gone is None else [c | g for c, g in zip(cores, gone)]
    inside, inset = footprint_masks(cross, shown, cfg.footprint_m, cfg.inset_m)
    undecided, pieces = [], []
    for xyz, on, within, ev, core, shift in zip(clouds, inside, inset, sides, cores, (0.0, d)):
        both = (ev.d_moved < cfg.inlier_m) & (ev.d_still < cfg.inlier_m) & (within if whole_part else on)
        neither = (ev.d_moved >= cfg.change_m) & (ev.d_still >= cfg.change_m) & within & whole_part
        if plane is not None:  # a sliding panel: its plane within the footprint, nothing behind it
            both, neither = on & (np.abs((xyz - shift * u - plane[0]) @ plane[1]) < cfg.inlier_m), False
        # explained but cut off from the contact by surfaces along the motion: a drawer's back panel
        pieces.append(ev.explained & on & ~core if whole_part and plane is None else np.zeros(len(xyz), bool))
        undecided.append(ev.near & (both | neither | pieces[-1]) & ~core)
    span = np.concatenate([s[c | x] for s, c, x in zip(along, cores, pieces)])
    lo, hi = np.quantile(span, [0.01, 0.99]) + np.array([-cfg.inlier_m, cfg.inlier_m])
    if plane is not None:  # its explained strips lie at its ends: its extent is its connected plane
        lo, hi = -np.inf, np.inf
    elif whole_part and hi - lo < cfg.thin_front_m:
        pending = np.concatenate([s[m] for s, m in zip(along, undecided)])
        if len(pending) and np.median(pending) < np.median(span):
            lo = -np.inf
        else:
            hi = np.inf
    attach_m = (8 if whole_part else 4) * cfg.link_m
    return [attached_components(xyz, core, m & (s >= lo) & (s <= hi), cfg.link_m, attach_m)
            for xyz, core, m, s in zip(clouds, cores, undecided, along)]


def explained_fraction(b: np.ndarray, a: np.ndarray, c0, cfg: GeometryConfig, n: int = 1500):
    """``score(R, t)``: the fraction of (up to ``n`` evenly spaced) before points within ``reach_m``
    of the contact that the motion carries onto the after cloud (within ``inlier_m``) *and* that
    staying put explains worse — how much of the scene the motion accounts for as a moving part."""
    from scipy.spatial import cKDTree

    near = b[(np.linalg.norm(b - c0, axis=1) < cfg.reach_m) & off_floor(b, cfg)]
    pts = near[np.linspace(0, len(near) - 1, min(len(near), n)).astype(int)] if len(near) else near
    tree = cKDTree(a)
    d_still = tree.query(pts, distance_upper_bound=4 * cfg.inlier_m)[0]

    def score(r, t) -> float:
        if len(pts) == 0:
            return 0.0
        d = tree.query(pts @ r.T + t, distance_upper_bound=4 * cfg.inlier_m)[0]
        return float(np.mean((d < cfg.inlier_m) & (d + cfg.margin_m < d_still)))

    return score


def _good(fit, cfg: GeometryConfig) -> bool:
    return fit.inlier_ratio >= cfg.min_inliers and fit.rmse_m <= cfg.max_rmse_m


def fit_moving_part(b, a, c0, c1, candidates, cfg: GeometryConfig, eyes=None):
    """Motion of the moving part from noisy candidate point sets, each refined on its own points.

    For each candidate (before mask, after mask, extra start rotations): a translation-only ICP from
    the contact's displacement, the starts of :func:`~houseditto.geometry.motion_starts` (with the
    candidate's extra starts — the network's motion for its own mask) and their coarse anchored
    ICP onto the candidate, all rotating at most ``max_rotation_deg``; the motion that explains most
    of the scene (:func:`explained_fraction`; near-ties go to the smaller rotation) re-segments both
    clouds (:func:`motion_segmentation`) and ICP of the mobile before points onto the mobile after
    points refines it (twice, re-segmenting in between; a motion chosen without rotation is refined
    as a translation). Of the candidates whose refined motion explains within ``score_tie`` of the
    most — among those whose fit is acceptable (``min_inliers``, ``max_rmse_m``), when any is — the
    one with the lowest residual wins: on val interactions the residual picks the better
    axis wherever the network's and the change-detection candidates disagree. Returns (fit,
    mobile_before, mobile_after — the whole part's segmentation), or None without a usable
    candidate set. ``eyes``: the clouds' camera positions, for the final segmentation
    (:func:`seen_spaces`).
    """
    from scipy.spatial import cKDTree

    from houseditto.geometry import icp, motion_starts, rotation_angle

    score = explained_fraction(b, a, c0, cfg)
    max_rotation = np.deg2rad(cfg.max_rotation_deg)
    anchor = (c0, c1, 0.1)
    cache = segmentation_cache(b, a, cfg)
    results = []
    for mb, ma, extra_starts in candidates:
        if mb.sum() < cfg.min_points or ma.sum() < cfg.min_points:
            continue
        src = b[mb][np.linspace(0, mb.sum() - 1, min(int(mb.sum()), 300)).astype(int)]
        tree = cKDTree(a[ma])
        motions = [(np.eye(3), icp(src, a[ma], np.eye(3), c1 - c0, iterations=20, inlier_m=cfg.inlier_m,
                                   anchor=anchor, tree=tree, rotate=False).translation)]
        for r0, t0 in motion_starts(src, c0, c1, (0.0, 30.0, 60.0, 95.0), extra_starts):
            f = icp(src, a[ma], r0, t0, iterations=20, inlier_m=cfg.inlier_m, anchor=anchor, tree=tree)
            motions += [(r0, t0), (f.rotation, f.translation)]
        motions = [m for m in motions if rotation_angle(m[0]) <= max_rotation]
        scores = [score(r, t) for r, t in motions]
        top = max(scores)
        r, t = min((m for m, s in zip(motions, scores) if s >= top - 0.005), key=lambda m: rotation_angle(m[0]))
        rotate = rotation_angle(r) >= np.deg2rad(cfg.revolute_min_deg)  # a translation is refined as one
        fit = None
        for iterations in (40, 20):  # the second pass starts from the first's fit
            mob_b, mob_a = motion_segmentation(b, a, r, t, c0, c1, cfg, cache)
            if mob_b.sum() < cfg.min_points or mob_a.sum() < cfg.min_points:
                break
            src_m = b[mob_b][np.linspace(0, mob_b.sum() - 1, min(int(mob_b.sum()), 2500)).astype(int)]
            fit = icp(src_m, a[mob_a], r, t, iterations=iterations, inlier_m=cfg.inlier_m, anchor=anchor,
                      rotate=rotate)
            r, t = fit.rotation, fit.translation
        if fit is not None and rotation_angle(r) <= max_rotation:
            results.append((score(r, t), -fit.rmse_m, fit))
    if not results:
        return None
    pool = [r for r in results if _good(r[2], cfg)] or results  # an acceptable fit beats a better-scoring poor one
    top = max(r[0] for r in pool)
    fit = max((r for r in pool if r[0] >= top - cfg.score_tie), key=lambda r: r[1])[2]
    return fit, *motion_segmentation(b, a, fit.rotation, fit.translation, c0, c1, cfg, cache, whole_part=True,
                                     seen=seen_spaces(b, a, eyes, cfg))


def seen_spaces(b: np.ndarray, a: np.ndarray, eyes, cfg: GeometryConfig):
    """(before, after) :class:`~houseditto.pipeline.visibility.SeenSpace`, or None when ``eyes``
    (before eyes (V, 3), after eyes (V, 3)) is None."""
    from houseditto.pipeline.visibility import SeenSpace

    if eyes is None:
        return None
    return tuple(SeenSpace(xyz, e, cfg.seen_bin_rad, cfg.seen_tol_m) for xyz, e in zip((b, a), eyes))


def refine_with_geometry(est: JointEstimate, xyz_before: np.ndarray, xyz_after: np.ndarray, contact_before,
                         contact_after, cfg: GeometryConfig = GeometryConfig(), eyes=None) -> JointEstimate:
    """The geometric stage (module docstring) seeded by the network's mask and motion; ``eyes``:
    the (before, after) camera positions (V, 3) when known (:func:`seen_spaces`)."""
    from houseditto.geometry import screw_from_motion

    b, a = np.asarray(xyz_before, np.float64), np.asarray(xyz_after, np.float64)
    c0, c1 = np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64)
    r0, _ = motion_of(est)
    candidates = [(est.mobile_before, est.mobile_after, [r0]), (*changed_points(b, a, c0, c1, cfg), ())]
    found = fit_moving_part(b, a, c0, c1, candidates, cfg, eyes=eyes)
    if found is None:
        return est
    fit, mob_b, mob_a = found
    source = "geometry"
    if not _good(fit, cfg):
        score = explained_fraction(b, a, c0, cfg)
        if fit.inlier_ratio < cfg.min_inliers / 2 or \
                score(fit.rotation, fit.translation) <= score(*motion_of(est)) + cfg.score_tie:
            return replace(est, fit_rmse_m=fit.rmse_m, fit_inlier_ratio=fit.inlier_ratio)
        source = UNACCEPTED_FIT  # a poor fit that still explains the scene better than the network's motion
    centre = b[mob_b].mean(axis=0) if mob_b.any() else c0
    screw = screw_from_motion(fit.rotation, fit.translation, centre, np.deg2rad(cfg.revolute_min_deg))
    return replace(est, joint_type=screw.joint_type, axis=screw.axis, pivot=screw.pivot, state=abs(screw.state),
                   mobile_before=mob_b, mobile_after=mob_a, source=source, fit_rmse_m=fit.rmse_m,
                   fit_inlier_ratio=fit.inlier_ratio)


def geometric_only(xyz_before, xyz_after, contact_before, contact_after,
                   cfg: GeometryConfig = GeometryConfig(), eyes=None) -> JointEstimate:
    """The classical baseline, no network: change detection, then :func:`fit_moving_part` on the
    changed points alone, and the screw of that motion."""
    from houseditto.geometry import screw_from_motion

    b, a = np.asarray(xyz_before, np.float64), np.asarray(xyz_after, np.float64)
    c0, c1 = np.asarray(contact_before, np.float64), np.asarray(contact_after, np.float64)
    cand_b, cand_a = changed_points(b, a, c0, c1, cfg)
    found = fit_moving_part(b, a, c0, c1, [(cand_b, cand_a, ())], cfg, eyes=eyes)
    if found is None:
        return JointEstimate(PRISMATIC, unit(c1 - c0 + 1e-9), c0, float(np.linalg.norm(c1 - c0)), cand_b, cand_a,
                             "geometry", 0.0)
    fit, mob_b, mob_a = found
    s = screw_from_motion(fit.rotation, fit.translation, b[mob_b].mean(axis=0) if mob_b.any() else c0,
                          np.deg2rad(cfg.revolute_min_deg))
    return JointEstimate(s.joint_type, s.axis, s.pivot, abs(s.state), mob_b, mob_a, "geometry", 1.0,
                         fit.rmse_m, fit.inlier_ratio)
