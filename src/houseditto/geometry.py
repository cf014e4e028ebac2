"""Rigid-motion geometry: Kabsch, trimmed point-to-point ICP and the screw axis of a rigid motion.

All inputs are world-frame points in metres; a rigid motion maps ``x ↦ R x + t``.
"""

from __future__ import annotations

import functools
import threading
from dataclasses import dataclass

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE


class NearestTree:
    """Exact nearest-neighbour queries of a fixed cloud ``points`` (N, 3), metres: :meth:`query` answers
    as :meth:`scipy.spatial.cKDTree.query` does — the same distances and indices (int64; a missing
    neighbour is distance ``inf`` and index N; of two copies of a point, either) — the nearest one from
    :mod:`pykdtree`'s tree, whose float64 queries run about 1.9× and builds 2.3× faster than SciPy's on
    scan clouds (one thread; identical answers on 110,000 queries of 22 val interactions,
    ``benchmarks/geometry_speed.py``); the k nearest, ball and pair queries go to a SciPy tree built on
    their first call (:func:`scipy_tree`: several times fewer cells searched than SciPy's default tree
    for queries from off the surface). Of two points at exactly the same distance (copies, or mirror
    images in a rendered grid), pykdtree's search may find the other one first: every distance is the
    same, and a copy the same position; in a whole evaluation of val apartment 3 (every loop and
    baseline) such ties came only in distance-only queries and in the network's labels, which
    :func:`scipy_tree` looks up. pykdtree runs its queries on one OpenMP thread (:func:`_pykdtree`): the
    package's parallel work is whole fits side by side (:mod:`houseditto.threads`)."""

    def __init__(self, points: np.ndarray):
        self.data = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        self.n = len(self.data)
        fast = _pykdtree()
        self._fast = fast.KDTree(self.data) if self.n and fast is not None else None
        self._scipy = None

    def query(self, x, k: int = 1, distance_upper_bound: float = np.inf):
        """Distances and indices of the ``k`` nearest points to each of ``x`` (..., 3), nearer than
        ``distance_upper_bound``: shaped (...) for ``k`` = 1, else (..., k) — a point (3,) gives scalars.
        ``k`` > 1 goes to the SciPy tree: pykdtree may list equidistant neighbours (common in a voxel
        grid's cloud) in another order, and a neighbourhood's sums would change in the last bits."""
        if k != 1 or self._fast is None:  # also an empty cloud, or no pykdtree
            return self._scipy_tree().query(x, k=k, distance_upper_bound=distance_upper_bound)
        x = np.asarray(x, dtype=np.float64)
        bound = None if np.isinf(distance_upper_bound) else float(distance_upper_bound)
        dist, idx = self._fast.query(np.ascontiguousarray(x.reshape(-1, 3)), distance_upper_bound=bound)
        idx = idx.astype(np.int64)  # a miss: index N and distance inf, as SciPy's
        return dist.reshape(x.shape[:-1])[()], idx.reshape(x.shape[:-1])[()]

    def query_ball_point(self, x, r: float, **kwargs):
        """:meth:`scipy.spatial.cKDTree.query_ball_point` of the cloud."""
        return self._scipy_tree().query_ball_point(x, r, **kwargs)

    def query_pairs(self, r: float, **kwargs):
        """:meth:`scipy.spatial.cKDTree.query_pairs` of the cloud."""
        return self._scipy_tree().query_pairs(r, **kwargs)

    def _scipy_tree(self):
        if self._scipy is None:
            self._scipy = scipy_tree(self.data)
        return self._scipy


def scipy_tree(points: np.ndarray):
    """:class:`scipy.spatial.cKDTree` of ``points`` (N, 3) laid out by the sliding-midpoint rule without
    shrinking cells to their points (``balanced_tree=False, compact_nodes=False``; same answers as
    SciPy's default layout, found in fewer cells). For a query whose nearest index picks a value of
    its own (a label, not a position), where a point equidistant from two (mirror-image pixels of a
    rendered plane are common) must take the one SciPy's search finds first, as every record was made."""
    from scipy.spatial import cKDTree

    return cKDTree(points, balanced_tree=False, compact_nodes=False)


def nn_tree(points: np.ndarray) -> NearestTree:
    """A :class:`NearestTree` of ``points`` (N, 3). The geometric stage and the loop's change tests use
    it; a ball query's points come out in an order that depends on the layout, so where that order
    feeds a random draw (the verifier's crops) SciPy's default tree stays."""
    return NearestTree(points)


_PYKDTREE_IMPORT = threading.Lock()
"""Held while :func:`_pykdtree` sets and restores ``OMP_NUM_THREADS``, so that two threads' first
trees cannot leave the variable at 1."""


@functools.cache
def _pykdtree():
    """:mod:`pykdtree.kdtree`, its OpenMP runtime started on one thread: its own copy of libgomp reads
    ``OMP_NUM_THREADS`` once, when it loads, for every thread of the process (a later
    ``omp_set_num_threads`` would set only the calling thread's), so the variable is 1 during the import
    and as it was after — torch's runtime, loaded later, still reads the caller's setting. None, with
    one warning, where it cannot load (a platform whose wheel wants an OpenMP library it lacks): the
    queries then go to SciPy's tree, with the same answers, only slower."""
    import logging
    import os

    with _PYKDTREE_IMPORT:
        before = os.environ.get("OMP_NUM_THREADS")
        os.environ["OMP_NUM_THREADS"] = "1"
        try:
            from pykdtree import kdtree

            return kdtree
        except (ImportError, OSError) as e:
            logging.getLogger("houseditto").warning("pykdtree could not be loaded (%s): nearest neighbours "
                                                    "from SciPy's k-d tree instead (the same answers, slower)", e)
            return None
        finally:
            if before is None:
                del os.environ["OMP_NUM_THREADS"]
            else:
                os.environ["OMP_NUM_THREADS"] = before


def kabsch(src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares rotation (3, 3) and translation (3,) mapping ``src`` (M, 3) onto ``dst``
    (M, 3); batched, ``src`` and ``dst`` (S, M, 3) and ``weights`` (M,) or (S, M) give (S, 3, 3) and (S, 3)."""
    src, dst = np.asarray(src, dtype=np.float64), np.asarray(dst, dtype=np.float64)
    one = src.ndim == 2
    src, dst = (src[None], dst[None]) if one else (src, dst)
    w = np.ones(src.shape[:2]) if weights is None else np.broadcast_to(np.asarray(weights, dtype=np.float64),
                                                                       src.shape[:2])
    w = w / w.sum(axis=1, keepdims=True)
    cs, cd = np.einsum("sk,ski->si", w, src), np.einsum("sk,ski->si", w, dst)
    h = np.einsum("ski,skj->sij", src - cs[:, None], (dst - cd[:, None]) * w[:, :, None])
    u, _, vt = np.linalg.svd(h)
    v, ut = np.swapaxes(vt, 1, 2), np.swapaxes(u, 1, 2)
    flip = np.ones((len(h), 3))
    flip[:, 2] = np.sign(np.linalg.det(v @ ut))
    r = v @ (flip[:, :, None] * ut)
    t = cd - np.einsum("sij,sj->si", r, cs)
    return (r[0], t[0]) if one else (r, t)


@dataclass(frozen=True)
class IcpResult:
    """``rotation`` (3, 3), ``translation`` (3,) m; ``rmse_m`` over the kept correspondences;
    ``inlier_ratio``: fraction of source points within ``inlier_m`` of the target after the fit."""

    rotation: np.ndarray
    translation: np.ndarray
    rmse_m: float
    inlier_ratio: float
    iterations: int


def icp(src: np.ndarray, dst: np.ndarray, init_r=None, init_t=None, iterations: int = 50, trim: float = 0.2,
        inlier_m: float = 0.01, tol_m: float = 1e-6, anchor: tuple | None = None, tree=None,
        rotate: bool = True) -> IcpResult:
    """Trimmed point-to-point ICP (the worst ``trim`` fraction of pairs dropped each iteration).

    ``anchor = (a_src (3,), a_dst (3,), weight)`` adds one known correspondence (e.g. the gripper's
    contact point before and after a pull) carrying ``weight`` of the total weight; it pins the
    in-plane sliding that flat fronts otherwise allow. ``tree``: a prebuilt ``nn_tree(dst)``.
    ``rotate=False`` keeps ``init_r`` and fits the translation alone (a prismatic hypothesis: Kabsch
    on the pairs of a flat symmetric panel can jump to the 180° flip that maps it onto itself).
    """
    r = np.eye(3) if init_r is None else np.asarray(init_r, dtype=np.float64)
    t = np.zeros(3) if init_t is None else np.asarray(init_t, dtype=np.float64)
    return icp_starts(src, dst, [(r, t)], iterations, trim, inlier_m, tol_m, anchor, tree, rotate)[0]


def icp_starts(src: np.ndarray, dst: np.ndarray, starts, iterations: int = 50, trim: float = 0.2,
               inlier_m: float = 0.01, tol_m: float = 1e-6, anchor: tuple | None = None, tree=None,
               rotate: bool = True) -> list[IcpResult]:
    """:func:`icp` from each of ``starts`` (a sequence of ``(R (3, 3), t (3,))``) at once: one k-d tree
    query and one batched Kabsch per iteration for all the starts still moving (a start stops when its
    error changes by less than ``tol_m``, as :func:`icp` alone would). Same arguments as :func:`icp`;
    one :class:`IcpResult` per start, in order."""
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    tree = nn_tree(dst) if tree is None else tree
    r = np.array([np.asarray(m[0], dtype=np.float64) for m in starts]).reshape(-1, 3, 3)
    t = np.array([np.asarray(m[1], dtype=np.float64) for m in starts]).reshape(-1, 3)
    keep_n = max(3, int(len(src) * (1.0 - trim)))
    n_starts = len(r)
    prev, its = np.full(n_starts, np.inf), np.zeros(n_starts, int)
    active = np.arange(n_starts)
    for _ in range(iterations):
        if len(active) == 0:
            break
        its[active] += 1
        moved = np.einsum("nj,sij->sni", src, r[active]) + t[active, None]
        dist, idx = tree.query(moved.reshape(-1, 3))
        dist, idx = dist.reshape(len(active), -1), idx.reshape(len(active), -1)
        order = np.argpartition(dist, keep_n - 1, axis=1)[:, :keep_n]
        kept = np.take_along_axis(dist, order, axis=1)
        a, b = src[order], dst[np.take_along_axis(idx, order, axis=1)]
        w = np.ones(keep_n)
        if anchor is not None:
            a = np.concatenate([a, np.broadcast_to(anchor[0], (len(active), 1, 3))], axis=1)
            b = np.concatenate([b, np.broadcast_to(anchor[1], (len(active), 1, 3))], axis=1)
            w = np.append(w, anchor[2] / (1.0 - anchor[2]) * keep_n)
        if rotate:
            r[active], t[active] = kabsch(a, b, w)
        else:
            t[active] = np.einsum("k,ski->si", w / w.sum(), b - np.einsum("skj,sij->ski", a, r[active]))
        err = np.sqrt(np.mean(kept**2, axis=1))
        moving = np.abs(prev[active] - err) >= tol_m
        prev[active] = err
        active = active[moving]
    dist = tree.query(np.einsum("nj,sij->sni", src, r) + t[:, None])[0]
    kept = np.partition(dist, keep_n - 1, axis=1)[:, :keep_n]
    rmse = np.sqrt(np.mean(kept**2, axis=1))
    inliers = np.mean(dist < inlier_m, axis=1)
    return [IcpResult(r[i], t[i], float(rmse[i]), float(inliers[i]), int(its[i])) for i in range(n_starts)]


def motion_starts(src: np.ndarray, contact_before, contact_after, angles_deg=(0.0, 20.0, 45.0, 70.0, 95.0),
                  extra_starts=()) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start motions (R, t) for fitting a pulled part: identity, ``extra_starts``, and rotations about
    each principal axis of ``src`` by ``angles_deg`` (both signs); each translated so the contact
    lands on its after position."""
    from scipy.spatial.transform import Rotation

    c0, c1 = np.asarray(contact_before, dtype=np.float64), np.asarray(contact_after, dtype=np.float64)
    _, _, vt = np.linalg.svd(src - src.mean(axis=0), full_matrices=False)
    rots = [np.eye(3), *[np.asarray(r, dtype=np.float64) for r in extra_starts]]
    for axis in vt:
        for a in angles_deg[1:]:
            for sign in (-1.0, 1.0):
                rots.append(Rotation.from_rotvec(axis * sign * np.deg2rad(a)).as_matrix())
    return [(r, c1 - r @ c0) for r in rots]


def rotation_angle(r: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix."""
    return float(np.arccos(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)))


@dataclass(frozen=True)
class Screw:
    """A rigid motion read as a joint: ``axis`` (3,) unit; ``pivot`` (3,) m, a point of the axis
    (revolute; for prismatic the centroid it was read at); ``state``: rad (revolute) or m (prismatic)."""

    joint_type: str
    axis: np.ndarray
    pivot: np.ndarray
    state: float


def screw_from_motion(r: np.ndarray, t: np.ndarray, centre, revolute_min_rad: float = np.deg2rad(2.0)) -> Screw:
    """Screw axis of ``x ↦ R x + t``; rotations under ``revolute_min_rad`` are read as prismatic.

    ``centre`` (3,) m picks the pivot: the axis point closest to it (e.g. the part's centroid).
    """
    from scipy.spatial.transform import Rotation

    centre = np.asarray(centre, dtype=np.float64)
    rotvec = Rotation.from_matrix(r).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    if angle < revolute_min_rad:
        shift = float(np.linalg.norm(t + (r - np.eye(3)) @ centre))
        direction = (r @ centre + t) - centre
        axis = direction / max(np.linalg.norm(direction), 1e-12)
        return Screw(PRISMATIC, axis, centre, shift)
    u = rotvec / angle
    # points on the axis satisfy (I - R) q = t - (u·t) u; solve in the plane ⟂ u through ``centre``
    a = np.eye(3) - r
    b = t - np.dot(u, t) * u
    q, *_ = np.linalg.lstsq(np.vstack([a, u[None, :]]), np.concatenate([b, [np.dot(u, centre)]]), rcond=None)
    return Screw(REVOLUTE, u, q, angle)


def _neighbourhoods(xyz: np.ndarray, at: np.ndarray, k: int):
    """PCA of each point ``xyz[at]``'s ``k`` nearest neighbours: their distances (M, k), centroid
    (M, 3), and the eigenvalues (M, 3, ascending) and eigenvectors (M, 3, 3; columns) of their scatter
    — the smallest's vector is the best-fit plane's normal, its value k × the mean squared residual."""
    dist, idx = nn_tree(xyz).query(xyz[at], k=k)
    nb = xyz[idx]
    centre = nb.mean(axis=1)
    vals, vecs = np.linalg.eigh(np.einsum("nki,nkj->nij", nb - centre[:, None], nb - centre[:, None]))
    return dist, centre, vals, vecs


def estimate_normals(xyz: np.ndarray, eyes: np.ndarray, k: int = 12, at: np.ndarray | None = None,
                     with_curvature: bool = False):
    """Unit normals by PCA of the ``k`` nearest neighbours, turned towards the camera ``eyes`` (V, 3)
    that saw each point (metres, world frame): with several eyes, towards those that see it
    unoccluded (:func:`seen_from`; the nearest eye of a ring around free-standing furniture is often
    behind the face), else the nearest one. ``at``: indices of the points to compute (default all);
    returns (len(at), 3) — and, ``with_curvature``, each neighbourhood's surface variation
    λ₀ / (λ₀ + λ₁ + λ₂) (0 on a plane, 1/3 at most; high at creases and corners)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    at = np.arange(len(xyz)) if at is None else np.asarray(at)
    query = xyz[at]
    k = min(k, len(xyz))
    dist, _, vals, vecs = _neighbourhoods(xyz, at, k)
    normals = vecs[:, :, 0]
    eyes = np.unique(np.asarray(eyes, dtype=np.float64).reshape(-1, 3), axis=0)
    toward = eyes[nn_tree(eyes).query(query)[1]] - query
    if len(eyes) > 1 and len(query):
        spacing = float(np.median(dist[:, min(4, k - 1)])) if k > 1 else 0.01  # ≈ the sampling step
        seen = seen_from(xyz, at, eyes, max(spacing, 1e-4))
        to_eye = eyes[None, :, :] - query[:, None, :]
        to_eye /= np.maximum(np.linalg.norm(to_eye, axis=2, keepdims=True), 1e-12)
        vote = np.einsum("qvi,qv->qi", to_eye, seen.astype(np.float64))
        toward = np.where(seen.any(axis=1)[:, None], vote, toward)
    flip = np.einsum("ni,ni->n", normals, toward) < 0
    normals[flip] *= -1
    if with_curvature:
        return normals, vals[:, 0] / np.maximum(vals.sum(axis=1), 1e-12)
    return normals


VISIBILITY_CELL_SPACINGS = 2.5
"""The depth buffer of :func:`seen_from` has cells of this many point spacings at the nearest points."""


def roughness(xyz: np.ndarray, neighbours: int = 12, samples: int = 5000) -> float:
    """Median surface roughness (m) of a cloud (N, 3): the RMS distance of each of up to ``samples``
    evenly spaced points' ``neighbours`` nearest neighbours to their best-fit plane (0 for exact renders
    of flat faces; depth noise and misaligned views raise it)."""
    xyz = np.asarray(xyz, np.float64)
    k = min(neighbours, len(xyz))
    if k < 4:
        return 0.0
    at = np.linspace(0, len(xyz) - 1, min(samples, len(xyz))).astype(int)
    smallest = _neighbourhoods(xyz, at, k)[2][:, 0]
    return float(np.median(np.sqrt(np.maximum(smallest, 0.0) / k)))


def project_to_local_planes(xyz: np.ndarray, neighbours: int) -> np.ndarray:
    """(N, 3): each point moved along its neighbourhood's normal onto the best-fit plane of its
    ``neighbours`` nearest points (a one-step moving-least-squares projection: depth noise across a
    surface is averaged away, the surface stays where it is; edges round off by about the spacing)."""
    xyz = np.asarray(xyz, np.float64)
    k = min(neighbours, len(xyz))
    if k < 4:
        return xyz.copy()
    _, centre, _, vecs = _neighbourhoods(xyz, np.arange(len(xyz)), k)
    normal = vecs[:, :, 0]
    return xyz - np.einsum("ni,ni->n", xyz - centre, normal)[:, None] * normal


def seen_from(xyz: np.ndarray, at: np.ndarray, eyes: np.ndarray, spacing_m: float) -> np.ndarray:
    """(len(at), V) bool: whether point ``xyz[at]`` is the front-most surface of the cloud ``xyz``
    (N, 3) seen from eye ``v`` — a depth buffer per eye in angular cells of
    :data:`VISIBILITY_CELL_SPACINGS` point spacings (``spacing_m``, m) at the eye's nearest points;
    a point up to two spacings or half a cell behind the nearest in its cell still counts as seen."""
    out = np.zeros((len(at), len(eyes)), bool)
    for v, eye in enumerate(eyes):
        rel = xyz - eye
        depth = np.linalg.norm(rel, axis=1)
        ok = depth > 1e-9
        near = max(float(np.percentile(depth[ok], 5)) if ok.any() else 1.0, spacing_m)
        cell = VISIBILITY_CELL_SPACINGS * spacing_m / near
        elev = np.arcsin(np.clip(rel[:, 2] / np.maximum(depth, 1e-12), -1.0, 1.0))
        azim = np.arctan2(rel[:, 1], rel[:, 0])
        rows = np.floor((azim + np.pi) / cell).astype(np.int64)
        key = np.floor((elev + np.pi / 2) / cell).astype(np.int64) * (rows.max() + 1) + rows
        cells, which = np.unique(key, return_inverse=True)
        front = np.full(len(cells), np.inf)
        np.minimum.at(front, which, depth)
        d = depth[at]
        out[:, v] = d <= front[which[at]] + np.maximum(2.0 * spacing_m, 0.5 * cell * d)
    return out
