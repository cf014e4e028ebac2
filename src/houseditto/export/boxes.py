"""Oriented boxes of part segments: fit, inertia, and the poses a part takes over its joint range.

Frames and units: world frame, z up, metres, radians, kilograms. A box is ``(centre (3,), rot (3, 3),
size (3,))``: ``rot``'s columns are the box's axes in the world frame (right-handed), ``size`` the
full edge lengths along them. A part's pose at joint state ``s`` is the rigid motion of its joint
(:mod:`houseditto.conventions`: revolute = rotation by ``s`` rad about ``axis`` through ``pivot``,
prismatic = translation by ``s`` m along ``axis``) applied to its scanned (``s = 0``) box.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import REVOLUTE

MIN_THICKNESS_M = 0.01


def oriented_box(xyz: np.ndarray,
                 min_thickness_m: float = MIN_THICKNESS_M) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre (3,), rotation (3, 3) whose columns are the box axes, size (3,)) of a point set.

    Axes: principal axes of the points, largest spread first; extents: 2nd–98th percentiles along
    each axis, at least ``min_thickness_m``.
    """
    xyz = np.asarray(xyz, dtype=np.float64)
    mean = xyz.mean(axis=0)
    _, _, vt = np.linalg.svd(xyz - mean, full_matrices=False)
    rot = vt.T.copy()
    if np.linalg.det(rot) < 0:
        rot[:, 2] *= -1
    local = (xyz - mean) @ rot
    lo, hi = np.percentile(local, 2, axis=0), np.percentile(local, 98, axis=0)
    size = np.maximum(hi - lo, min_thickness_m)
    return mean + rot @ ((lo + hi) / 2.0), rot, size


def box_principal_inertia(mass_kg: float, size: np.ndarray) -> np.ndarray:
    """(3,) principal moments (kg·m²) of a solid box of edge lengths ``size`` about its own axes."""
    sx, sy, sz = np.asarray(size, dtype=np.float64)
    return mass_kg / 12.0 * np.array([sy * sy + sz * sz, sx * sx + sz * sz, sx * sx + sy * sy])


def box_inertia_tensor(mass_kg: float, rot: np.ndarray, size: np.ndarray) -> np.ndarray:
    """(3, 3) inertia tensor (kg·m²) about the box centre, expressed in the frame ``rot`` is given in."""
    rot = np.asarray(rot, dtype=np.float64)
    return rot @ np.diag(box_principal_inertia(mass_kg, size)) @ rot.T


def joint_motion(joint_type: str, axis, pivot, state: float) -> tuple[np.ndarray, np.ndarray]:
    """(R (3, 3), t (3,)) such that a point ``x`` of the part at state 0 is at ``R @ x + t`` at ``state``."""
    from scipy.spatial.transform import Rotation

    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    if joint_type == REVOLUTE:
        r = Rotation.from_rotvec(axis * float(state)).as_matrix()
        q = np.asarray(pivot, dtype=np.float64)
        return r, q - r @ q
    return np.eye(3), axis * float(state)


def sweep_states(part, box_size: np.ndarray, step_m: float = 0.02, max_steps: int = 200) -> np.ndarray:
    """States spanning the part's ``range`` finely enough that no point of its box moves more than
    ``step_m`` between two neighbours (revolute: by the box's farthest corner from the pivot)."""
    lo, hi = (float(v) for v in part.range)
    if part.joint_type == REVOLUTE:
        reach = np.linalg.norm(part.centre - np.asarray(part.pivot)) + 0.5 * float(np.linalg.norm(box_size))
        travel = abs(hi - lo) * reach
    else:
        travel = abs(hi - lo)
    n = int(np.clip(np.ceil(travel / step_m) + 1, 2, max_steps))
    return np.linspace(lo, hi, n)


def inside_boxes(xyz: np.ndarray, centres: np.ndarray, rots: np.ndarray, half: np.ndarray) -> np.ndarray:
    """(N,) bool: point inside any of the K boxes (``centres`` (K, 3), ``rots`` (K, 3, 3), ``half`` (K, 3))."""
    xyz = np.asarray(xyz, dtype=np.float64)
    inside = np.zeros(len(xyz), bool)
    for c, r, h in zip(centres, rots, half):
        local = (xyz - c) @ r
        inside |= np.all(np.abs(local) <= h, axis=1)
    return inside


def swept_boxes(part, margin_m: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The part's box at each of :func:`sweep_states`: (centres (K, 3), rots (K, 3, 3), half sizes (K, 3)),
    half sizes grown by ``margin_m``."""
    centre, rot, size = oriented_box(part.segment_xyz)
    centres, rots = [], []
    for s in sweep_states(part, size):
        r, t = joint_motion(part.joint_type, part.axis, part.pivot, s)
        centres.append(r @ centre + t)
        rots.append(r @ rot)
    return np.asarray(centres), np.asarray(rots), np.repeat((size / 2.0 + margin_m)[None], len(centres), axis=0)


def swept_part_mask(xyz: np.ndarray, parts, margin_m: float = 0.01) -> np.ndarray:
    """(N,) bool: the point lies in the volume some part's box sweeps over its joint range (+ margin)."""
    xyz = np.asarray(xyz, dtype=np.float64)
    mask = np.zeros(len(xyz), bool)
    if not len(xyz):
        return mask
    for p in parts:
        c, rots, half = swept_boxes(p, margin_m)
        # a cheap bound first: only points near the swept region are tested box by box
        reach = float(np.linalg.norm(half[0]))
        near = np.all((xyz >= c.min(axis=0) - reach) & (xyz <= c.max(axis=0) + reach), axis=1)
        idx = np.flatnonzero(near & ~mask)
        if len(idx):
            mask[idx] |= inside_boxes(xyz[idx], c, rots, half)
    return mask


def boxes_overlap(c1, r1, h1, centres, rots, halves, eps: float = 1e-9) -> np.ndarray:
    """(K,) bool: whether the oriented box (centre (3,), axes as columns (3, 3), half sizes (3,))
    intersects each of K others (``centres`` (K, 3), ``rots`` (K, 3, 3), ``halves`` (K, 3)):
    separating-axis test over the 15 candidate axes per pair, all pairs at once (an edge-edge axis of
    parallel edges is no candidate)."""
    r1 = np.asarray(r1, dtype=np.float64)
    rots = np.asarray(rots, dtype=np.float64).reshape(-1, 3, 3)
    k = len(rots)
    edges = np.cross(np.broadcast_to(r1.T[None, :, None, :], (k, 3, 3, 3)), np.swapaxes(rots, 1, 2)[:, None, :, :])
    axes = np.concatenate([np.broadcast_to(r1.T, (k, 3, 3)), np.swapaxes(rots, 1, 2), edges.reshape(k, 9, 3)], axis=1)
    norms = np.linalg.norm(axes, axis=2, keepdims=True)
    axes = np.where(norms > 1e-9, axes / np.where(norms > 1e-9, norms, 1.0), 0.0)
    d = np.asarray(centres, dtype=np.float64).reshape(-1, 3) - np.asarray(c1, dtype=np.float64)
    ra = np.abs(axes @ r1) @ np.asarray(h1, dtype=np.float64)
    rb = np.einsum("kaj,kj->ka", np.abs(axes @ rots), np.asarray(halves, dtype=np.float64).reshape(-1, 3))
    return np.all(np.abs(np.einsum("kai,ki->ka", axes, d)) <= ra + rb + eps, axis=1)


def shrink_clear(lo: np.ndarray, hi: np.ndarray, rot: np.ndarray, obstacles) -> tuple[np.ndarray, np.ndarray] | None:
    """Shrink the box with axes ``rot`` (columns) and extents ``lo``..``hi`` (3,) along them (coordinates
    ``rot.T @ x``) until it meets none of the ``obstacles`` (iterable of (centre, rot, half) oriented
    boxes), in their order: each overlap is removed by moving the one face that keeps the most volume to
    the far side of the obstacle's extent along that axis. ``None`` when nothing is left."""
    lo, hi, rot = np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64), np.asarray(rot, dtype=np.float64)
    obstacles = list(obstacles)
    if not obstacles:
        return lo, hi
    centres, rots, halves = (np.array([o[i] for o in obstacles], dtype=np.float64) for i in range(3))
    i = 0
    while i < len(obstacles):  # the next obstacle the box meets, tested against all those left at once
        hit = np.flatnonzero(boxes_overlap(rot @ ((lo + hi) / 2.0), rot, (hi - lo) / 2.0,
                                           centres[i:], rots[i:], halves[i:]))
        if not len(hit):
            break
        i += int(hit[0])
        mid = rot.T @ centres[i]
        rad = np.abs(rot.T @ rots[i]) @ halves[i]
        best, best_vol = None, 0.0
        for k in range(3):
            for side, value in ((1, mid[k] - rad[k]), (0, mid[k] + rad[k])):
                a, b = lo.copy(), hi.copy()
                if side:
                    b[k] = min(b[k], value)
                else:
                    a[k] = max(a[k], value)
                vol = float(np.prod(np.maximum(b - a, 0.0)))
                if np.all(b - a > 1e-4) and vol > best_vol:
                    best, best_vol = (a, b), vol
        if best is None:
            return None
        lo, hi = best
        i += 1
    return lo, hi
