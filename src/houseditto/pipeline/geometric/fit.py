"""The rigid motion of the moving part: contact-anchored multi-start ICP over candidate point sets.

Clouds (N, 3) float64, metres, world frame; a motion is ``(R (3, 3), t (3,))``: ``x ↦ R x + t``.
"""

from __future__ import annotations

import hashlib
from dataclasses import replace

import numpy as np

from houseditto.pipeline.geometric.config import SPACE_DIM, GeometryConfig
from houseditto.pipeline.geometric.evidence import off_floor, segmentation_cache
from houseditto.pipeline.geometric.segmentation import fit_segmentation, part_segmentation
from houseditto.pipeline.geometric.visibility import seen_spaces


def explained_fraction(b: np.ndarray, a: np.ndarray, c0, cfg: GeometryConfig, tree=None):
    """``score(R, t)``: the fraction of (up to ``score_samples`` evenly spaced) before points within
    ``reach_m`` of the contact ``c0`` (3,), off the floor, that the motion carries onto the after cloud
    (within ``inlier_m``) *and* that staying put explains worse (by ``margin_m``) — how much of the
    scene the motion accounts for as a moving part. Batched: ``R`` (S, 3, 3) and ``t`` (S, 3) give
    the (S,) scores, in one k-d tree query. ``tree``: a prebuilt ``nn_tree(a)``."""
    from houseditto.geometry import nn_tree

    near = b[(np.linalg.norm(b - c0, axis=1) < cfg.reach_m) & off_floor(b, cfg)]
    pts = near[_evenly(len(near), cfg.score_samples)] if len(near) else near
    tree = nn_tree(a) if tree is None else tree
    d_still = tree.query(pts, distance_upper_bound=cfg.clip_m)[0]

    def score(r, t):
        r, t = np.asarray(r, dtype=np.float64), np.asarray(t, dtype=np.float64)
        one = r.ndim == 2
        r, t = r.reshape(-1, SPACE_DIM, SPACE_DIM), t.reshape(-1, SPACE_DIM)
        if len(pts) == 0:
            out = np.zeros(len(r))
        else:
            moved = np.einsum("nj,sij->sni", pts, r) + t[:, None]
            d = tree.query(moved.reshape(-1, SPACE_DIM), distance_upper_bound=cfg.clip_m)[0].reshape(len(r), -1)
            out = np.mean((d < cfg.inlier_m) & (d + cfg.margin_m < d_still), axis=1)
        return float(out[0]) if one else out

    return score


def acceptable(fit, cfg: GeometryConfig) -> bool:
    """Whether an ICP fit passes acceptance: inlier ratio ≥ ``min_inliers`` and residual ≤ ``max_rmse_m``."""
    return fit.inlier_ratio >= cfg.min_inliers and fit.rmse_m <= cfg.max_rmse_m


def _evenly(n: int, most: int) -> np.ndarray:
    """Indices of at most ``most`` evenly spaced items of ``n`` (first and last included)."""
    return np.linspace(0, n - 1, min(n, most)).astype(int)


def _start(b, a, mb, ma, c0, c1, extra_starts, score, cfg: GeometryConfig, anchor):
    """The start motion of one candidate (before mask ``mb``, after mask ``ma``): of a translation-only
    ICP from the contact's displacement, the starts of :func:`~houseditto.geometry.motion_starts` and
    their coarse anchored ICP (at most ``max_rotation_deg``), the one that explains most of the scene,
    near-ties (``start_tie``) going to the smaller rotation."""
    from houseditto.geometry import icp, icp_starts, motion_starts, nn_tree, rotation_angle

    src = b[mb][_evenly(int(mb.sum()), cfg.start_samples)]
    tree = nn_tree(a[ma])
    slide = icp(src, a[ma], np.eye(SPACE_DIM), c1 - c0, iterations=cfg.start_iterations, inlier_m=cfg.inlier_m,
                anchor=anchor, tree=tree, rotate=False)
    starts = motion_starts(src, c0, c1, cfg.start_angles_deg, extra_starts)
    fits = icp_starts(src, a[ma], starts, iterations=cfg.start_iterations, inlier_m=cfg.inlier_m, anchor=anchor,
                      tree=tree)
    motions = [(np.eye(SPACE_DIM), slide.translation)]
    for start, f in zip(starts, fits):
        motions += [start, (f.rotation, f.translation)]
    motions = [m for m in motions if rotation_angle(m[0]) <= np.deg2rad(cfg.max_rotation_deg)]
    scores = score(np.array([m[0] for m in motions]), np.array([m[1] for m in motions]))
    top = max(scores)
    return min((m for m, s in zip(motions, scores) if s >= top - cfg.start_tie), key=lambda m: rotation_angle(m[0]))


def _refine(b, a, r, t, c0, c1, cfg: GeometryConfig, cache, anchor):
    """ICP of the segmented mobile before points onto the mobile after points, one pass per
    ``refine_iterations`` entry, re-segmenting (:func:`fit_segmentation`) before each; a motion
    started without rotation is refined as a translation. The last fit, or None when a segmentation
    has fewer than ``min_points`` per cloud before the first pass."""
    from houseditto.geometry import icp, rotation_angle

    rotate = rotation_angle(r) >= np.deg2rad(cfg.revolute_min_deg)
    fit = None
    for iterations in cfg.refine_iterations:  # each pass starts from the previous pass's fit
        mob_b, mob_a = fit_segmentation(b, a, r, t, c0, c1, cfg, cache)
        if mob_b.sum() < cfg.min_points or mob_a.sum() < cfg.min_points:
            break
        src = b[mob_b][_evenly(int(mob_b.sum()), cfg.refine_samples)]
        fit = icp(src, a[mob_a], r, t, iterations=iterations, inlier_m=cfg.inlier_m, anchor=anchor, rotate=rotate)
        r, t = fit.rotation, fit.translation
    return fit


def _plane_normal(pts: np.ndarray, cfg: GeometryConfig) -> np.ndarray | None:
    """Unit normal (3,) of the points' plane when they are flat (``flat_ratio``), else None."""
    if len(pts) < SPACE_DIM:
        return None
    _, spread, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    return vt[-1] if spread[-1] < cfg.flat_ratio * spread[0] else None


def _off_plane_deg(r: np.ndarray, normal: np.ndarray) -> float:
    """How far (deg) the axis of rotation ``r`` leaves the plane of unit ``normal``."""
    from scipy.spatial.transform import Rotation

    rotvec = Rotation.from_matrix(r).as_rotvec()
    axis = rotvec / max(np.linalg.norm(rotvec), 1e-12)
    return float(np.degrees(np.arcsin(min(1.0, abs(float(axis @ normal))))))


def _in_plane_refit(b, a, fit, mob_b, c0, c1, score, cfg: GeometryConfig, cache, anchor):
    """For a flat part (``mob_b`` of ``b``) whose fitted rotation leaves its plane (``hinge_off_plane_deg``):
    the fit refined from the swing — the rotation about the axis in the plane that turns its normal
    as the fit does, anchored at the contact — when that keeps its axis in the plane, is acceptable
    whenever the first was, and explains within ``score_tie`` as much; else None."""
    from scipy.spatial.transform import Rotation

    from houseditto.geometry import rotation_angle

    normal = _plane_normal(b[mob_b], cfg)
    if normal is None or rotation_angle(fit.rotation) < np.deg2rad(cfg.revolute_min_deg) or \
            _off_plane_deg(fit.rotation, normal) <= cfg.hinge_off_plane_deg:
        return None
    turned = fit.rotation @ normal
    hinge = np.cross(normal, turned)
    if np.linalg.norm(hinge) < 1e-9:
        return None
    swing = Rotation.from_rotvec(hinge / np.linalg.norm(hinge) * np.arccos(np.clip(normal @ turned, -1.0, 1.0)))
    r = swing.as_matrix()
    refit = _refine(b, a, r, c1 - r @ c0, c0, c1, cfg, cache, anchor)
    if refit is None or _off_plane_deg(refit.rotation, normal) > cfg.hinge_off_plane_deg or \
            (acceptable(fit, cfg) and not acceptable(refit, cfg)) or \
            score(refit.rotation, refit.translation) < score(fit.rotation, fit.translation) - cfg.score_tie:
        return None
    return refit


def _hinge_and_gap(r: np.ndarray, t: np.ndarray, pts: np.ndarray):
    """The screw of the rotation ``(r, t)`` and how far (m) its axis line passes from the nearest of
    ``pts`` (N, 3)."""
    from houseditto.geometry import screw_from_motion

    screw = screw_from_motion(r, t, pts.mean(axis=0), 0.0)
    offset = pts - screw.pivot
    return screw, float(np.min(np.linalg.norm(offset - np.outer(offset @ screw.axis, screw.axis), axis=1)))


def _hinge_at_part(b, a, fit, mob_b, c0, c1, score, cfg: GeometryConfig, cache, anchor):
    """For a rotation whose axis line passes farther than ``hinge_reach_m`` from the part (``mob_b``
    of ``b``): the fit refined from the flipped motion — a half turn about the axis direction through
    the contact, then the fitted motion, which carries the contact alike — when its line passes
    nearer the part, within ``hinge_reach_m``, it is acceptable whenever the first was, and it
    explains at least ``hinge_flip_score_ratio`` as much; else None."""
    from scipy.spatial.transform import Rotation

    from houseditto.geometry import rotation_angle

    if cfg.hinge_reach_m is None or not mob_b.any() or rotation_angle(fit.rotation) < np.deg2rad(cfg.revolute_min_deg):
        return None
    part = b[mob_b]
    hinge, gap = _hinge_and_gap(fit.rotation, fit.translation, part)
    if gap <= cfg.hinge_reach_m:
        return None
    half_turn = Rotation.from_rotvec(hinge.axis * np.pi).as_matrix()
    r = fit.rotation @ half_turn
    refit = _refine(b, a, r, fit.rotation @ (c0 - half_turn @ c0) + fit.translation, c0, c1, cfg, cache, anchor)
    least = cfg.hinge_flip_score_ratio * score(fit.rotation, fit.translation)
    if refit is None or rotation_angle(refit.rotation) < np.deg2rad(cfg.revolute_min_deg) or \
            rotation_angle(refit.rotation) > np.deg2rad(cfg.max_rotation_deg) or \
            _hinge_and_gap(refit.rotation, refit.translation, part)[1] > min(gap, cfg.hinge_reach_m) or \
            (acceptable(fit, cfg) and not acceptable(refit, cfg)) or \
            score(refit.rotation, refit.translation) < least:
        return None
    return refit


MEMO_DIGEST_BYTES = 20
"""Length of a :class:`FitMemo` key: a BLAKE2b digest of a fit's inputs (160 bits: no two differ by chance)."""


class FitMemo:
    """Each candidate's fit in :func:`fit_moving_part` (its start and refinement) under a digest of all
    it reads — the clouds, the contacts, the candidate's masks and extra starts, the config — for a
    caller that fits the same candidate more than once: the benchmark's estimators each fit every
    interaction's change-detection candidate, and the classical fit is that candidate alone. Answers
    are the fits themselves, so every estimate is what it is without the memo. ``asked`` /
    ``answered``: candidate fits asked for and, of them, found."""

    def __init__(self):
        self._fits: dict[bytes, object] = {}
        self.asked = self.answered = 0

    def fit(self, key: bytes, compute):
        """The fit stored under ``key``, else ``compute()``, stored."""
        self.asked += 1
        if key in self._fits:
            self.answered += 1
        else:
            self._fits[key] = compute()
        return self._fits[key]


def _digest(*parts) -> bytes:
    """A digest of arrays (dtype, shape and bytes) and of other values' ``repr``."""
    h = hashlib.blake2b(digest_size=MEMO_DIGEST_BYTES)
    for x in parts:
        if isinstance(x, np.ndarray):
            x = np.ascontiguousarray(x)
            h.update(f"{x.dtype}{x.shape}".encode())
            h.update(x.tobytes())
        else:
            h.update(repr(x).encode())
    return h.digest()


def _map_threads(fn, items: list) -> list:
    """``[fn(x) for x in items]``, side by side on up to :func:`~houseditto.threads.compute_threads`
    threads (the candidates' fits share only read-only clouds and trees: the same results in the same
    order, sooner when the process may use several cores)."""
    from houseditto.threads import compute_threads

    n = min(compute_threads(), len(items))
    if n <= 1:
        return [fn(x) for x in items]
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(n, thread_name_prefix="fit") as pool:
        return list(pool.map(fn, items))


def fit_moving_part(b, a, c0, c1, candidates, cfg: GeometryConfig, eyes=None, memo: FitMemo | None = None):
    """Motion of the moving part from noisy candidate point sets, each refined on its own points.

    ``candidates``: (before mask, after mask, extra start rotations (3, 3) — the network's motion for
    its own mask). For each candidate with ``min_points`` per cloud (side by side: :func:`_map_threads`):
    its start (:func:`_start`), then refinement (:func:`_refine`); the candidate's refined motion must
    rotate at most ``max_rotation_deg``. Of the candidates whose refined motion explains within ``score_tie`` of the
    most (:func:`explained_fraction`) — among those whose fit is :func:`acceptable`, when any is — the
    one with the lowest residual wins: on val interactions the residual picks the better axis
    wherever the network's and the change-detection candidates disagree; a flat part's rotation about
    an axis out of its plane is refit about one in it (:func:`_in_plane_refit`), and a hinge far from
    its part is refit flipped (:func:`_hinge_at_part`). Returns (fit,
    mobile_before, mobile_after — the whole part's :func:`part_segmentation`), or None without a usable candidate
    set. ``c0``, ``c1`` (3,): the contact before and after; ``eyes``: the clouds' camera positions
    (before (V, 3), after (V, 3)), for the final segmentation (:func:`seen_spaces`). ``memo``: a
    :class:`FitMemo` the candidates' fits are looked up in and stored to.
    """
    from houseditto.geometry import rotation_angle

    cache = segmentation_cache(b, a, cfg)
    score = explained_fraction(b, a, c0, cfg, tree=cache[0][0])  # the after cloud's tree, built once
    anchor = (c0, c1, cfg.anchor_weight)
    usable = [c for c in candidates if c[0].sum() >= cfg.min_points and c[1].sum() >= cfg.min_points]

    # the candidates' fits never read hinge_reach_m (only the flip after them does, _hinge_at_part)
    clouds = None if memo is None else _digest(b, a, np.asarray(c0), np.asarray(c1), replace(cfg, hinge_reach_m=None))

    def candidate_fit(candidate):
        mb, ma, extra_starts = candidate

        def compute():
            r, t = _start(b, a, mb, ma, c0, c1, extra_starts, score, cfg, anchor)
            return _refine(b, a, r, t, c0, c1, cfg, cache, anchor)

        if memo is None:
            return compute()
        return memo.fit(_digest(clouds, np.asarray(mb), np.asarray(ma), *map(np.asarray, extra_starts)), compute)

    results = []
    for fit in _map_threads(candidate_fit, usable):
        if fit is not None and rotation_angle(fit.rotation) <= np.deg2rad(cfg.max_rotation_deg):
            results.append((score(fit.rotation, fit.translation), -fit.rmse_m, fit))
    if not results:
        return None
    pool = [r for r in results if acceptable(r[2], cfg)] or results  # an acceptable fit beats a better-scoring poor one
    top = max(r[0] for r in pool)
    fit = max((r for r in pool if r[0] >= top - cfg.score_tie), key=lambda r: r[1])[2]
    seen = seen_spaces(b, a, eyes, cfg)
    mob_b, mob_a = part_segmentation(b, a, fit.rotation, fit.translation, c0, c1, cfg, cache, seen=seen)
    for redo in (_in_plane_refit, _hinge_at_part):
        refit = redo(b, a, fit, mob_b, c0, c1, score, cfg, cache, anchor)
        if refit is not None:
            fit = refit
            mob_b, mob_a = part_segmentation(b, a, fit.rotation, fit.translation, c0, c1, cfg, cache, seen=seen)
    return fit, mob_b, mob_a


def refit_from(b, a, r, t, c0, c1, cfg: GeometryConfig, eyes=None):
    """The motion refined (:func:`_refine`) from the start ``(r, t)`` — a joint held to the contact
    (:mod:`~houseditto.pipeline.geometric.contact`) — and its whole-part segmentation: (fit,
    mobile_before, mobile_after), or None without a usable segmentation (arguments as
    :func:`fit_moving_part`)."""
    cache = segmentation_cache(b, a, cfg)
    fit = _refine(b, a, r, t, c0, c1, cfg, cache, (c0, c1, cfg.anchor_weight))
    if fit is None:
        return None
    return fit, *part_segmentation(b, a, fit.rotation, fit.translation, c0, c1, cfg, cache,
                                   seen=seen_spaces(b, a, eyes, cfg))
