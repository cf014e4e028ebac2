"""A kitchen-sized object: a run of base units under a worktop, wall units on a back panel above it
and a tall fridge / oven column at one end, one URDF with 20+ movable joints (object frame of
:mod:`houseditto.validation_source.model`: metres, front −y)."""

from __future__ import annotations

import numpy as np

from houseditto.validation_source.categories import new_object
from houseditto.validation_source.kit import rounded, slab
from houseditto.validation_source.model import ObjectModel


def _u(rng, lo, hi) -> float:
    return float(rng.uniform(lo, hi))


BASE_UNITS = ("drawers", "doors", "door", "dishwasher", "oven", "mixed")


def _base_rows(kind: str, rng) -> tuple[float, list[tuple]]:
    """(width m, rows) of one base unit."""
    if kind == "drawers":
        return _u(rng, 0.4, 0.6), [("drawer", float(f), 1) for f in rng.uniform(0.8, 1.2, int(rng.integers(3, 5)))]
    if kind == "doors":
        return _u(rng, 0.7, 0.95), [("door", 1.0, 2)]
    if kind == "door":
        return _u(rng, 0.35, 0.55), [("door", 1.0, 1)]
    if kind == "dishwasher":
        return _u(rng, 0.45, 0.6), [("flap_down", 1.0, 1)]
    if kind == "oven":
        return _u(rng, 0.55, 0.62), [("drawer", 0.22, 1), ("flap_down", 0.78, 1)]
    return _u(rng, 0.6, 0.9), [("door", 0.78, 2), ("drawer", 0.22, 2)]


def kitchen(rng: np.random.Generator, name: str, min_joints: int = 22) -> ObjectModel:
    """Base units (drawers, doors, dishwasher, oven) are added until the kitchen has at least
    ``min_joints`` movable joints counting the wall units (one per ~0.6 m of run) and the column."""
    model, k = new_object(name, "kitchen", rng)
    p, base_h, d = _u(rng, 0.08, 0.12), _u(rng, 0.78, 0.84), _u(rng, 0.56, 0.62)
    col_w, col_h = _u(rng, 0.6, 0.7), _u(rng, 2.0, 2.2)
    col_first = bool(rng.random() < 0.5)
    x = col_w + 0.003 if col_first else 0.0
    run0, units, joints = x, [], 3
    order = list(rng.permutation(BASE_UNITS))
    while joints + int((x - run0) / 0.6) < min_joints or len(units) < 4:
        kind = order[len(units) % len(order)]
        w, rows = _base_rows(kind, rng)
        units.append((x, w, rows))
        joints += sum(n for _, _, n in rows)
        x += w + 0.002
    run1 = x - 0.002
    k.add_body(slab((run0 + 0.02, 0.06, 0.0), (run1 - 0.02, d - 0.02, p), 0.002))
    for ux, w, rows in units:
        k.rows(ux, w, d, p, base_h - p, rows)
    ov, th = _u(rng, 0.02, 0.04), _u(rng, 0.03, 0.04)
    k.add_body(rounded((run0, -ov, base_h), (run1, d + 0.01, base_h + th), 0.012, 0))
    wz0 = base_h + th + _u(rng, 0.5, 0.6)
    wz1 = min(col_h, wz0 + _u(rng, 0.55, 0.75))
    k.add_body(slab((run0, d + 0.01, base_h + th), (run1, d + 0.03, wz1), 0.003))  # the back panel
    wd = _u(rng, 0.3, 0.36)
    n_wall = max(2, round((run1 - run0) / 0.75))
    edges = np.linspace(run0, run1, n_wall + 1)
    for i in range(n_wall):
        w = float(edges[i + 1] - edges[i]) - 0.002
        rows = [("flap_up", 1.0, 1)] if w < 0.7 and rng.random() < 0.3 else [("door", 1.0, 2 if w > 0.65 else 1)]
        # the tall column stands proud of the wall units: their doors stop short of 90° so none swings into it
        k.rows(float(edges[i]), w, wd, wz0, wz1 - wz0, rows, yc=d + 0.01 - wd,
               door_travel=_u(rng, np.deg2rad(75), np.deg2rad(88)))
    cx = 0.0 if col_first else run1 + 0.003
    if rng.random() < 0.5:
        col = [("drawer", 0.18, 1), ("door", 0.57, 1), ("door", 0.25, 1)]
    else:
        col = [("drawer", 0.15, 1), ("flap_down", 0.3, 1), ("door", 0.55, 1)]
    k.add_body(slab((cx + 0.02, 0.06, 0.0), (cx + col_w - 0.02, d - 0.02, p), 0.002))  # the column's plinth
    k.rows(cx, col_w, d + 0.03, p, col_h - p, col)
    return model
