"""The categories of the validation source: seeded builders of :class:`ObjectModel` (object frame of
:mod:`houseditto.validation_source.model`: metres, origin at the front-left-bottom corner, front −y).

Proportions are drawn from wide ranges (0.3 m boxes to 2.4 m wardrobes); colours are one uniform
grey or a faint tint, the same for carcass and fronts; no textures.
"""

from __future__ import annotations

import numpy as np

from houseditto.validation_source.kit import Kit, Style, rounded, slab
from houseditto.validation_source.model import ObjectModel, Part


def _u(rng, lo, hi) -> float:
    return float(rng.uniform(lo, hi))


def grey(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A uniform grey (value 0.45–0.85) or one faintly tinted (channels within ±0.03)."""
    v = _u(rng, 0.45, 0.85)
    tint = rng.uniform(-0.03, 0.03, 3) if rng.random() < 0.5 else np.zeros(3)
    return (*(float(np.clip(v + t, 0.0, 1.0)) for t in tint), 1.0)


def new_object(name, category, rng, style: Style | None = None) -> tuple[ObjectModel, Kit]:
    """An empty model (root link ``body`` of 8–60 kg, one grey) and its :class:`Kit`."""
    model = ObjectModel(name, category, [Part("body", [], _u(rng, 8.0, 60.0))], grey(rng))
    return model, Kit(model, rng, style or Style.sample(rng))


def _plinth(k: Kit, w: float, d: float, h: float) -> None:
    if h > 0:
        k.add_body(slab((0.03, 0.05, 0.0), (w - 0.03, d - 0.03, h), 0.002))


def _top(k: Kit, w: float, d: float, z: float, rng, overhang: float | None = None) -> float:
    """A worktop / top slab on a carcass ending at height ``z``; returns its top height (m)."""
    th = _u(rng, 0.02, 0.04)
    ov = _u(rng, 0.0, 0.035) if overhang is None else overhang
    k.add_body(rounded((-ov / 2, -ov, z), (w + ov / 2, d + 0.005, z + th), min(0.012, th * 0.45), 0))
    return z + th


def cabinet(rng, name: str, size: str = "base") -> ObjectModel:
    """Free-standing door cabinet: small (0.3–0.5 m, one door), base (doors, drawer row), tall
    (1.2–1.8 m, doors over doors) or wardrobe (1.9–2.4 m, 2–3 doors, drawers below)."""
    model, k = new_object(name, "wardrobe" if size == "wardrobe" else "cabinet", rng)
    if size == "small":
        w, d, h, p = _u(rng, 0.3, 0.5), _u(rng, 0.28, 0.45), _u(rng, 0.3, 0.55), 0.0
        rows = [("door", 1.0, 1)]
    elif size == "tall":
        w, d, h, p = _u(rng, 0.5, 0.9), _u(rng, 0.35, 0.5), _u(rng, 1.2, 1.8), _u(rng, 0.04, 0.1)
        rows = [("door", _u(rng, 0.5, 0.65), 2 if w > 0.6 else 1), ("door", 0.4, 2 if w > 0.6 else 1)]
    elif size == "wardrobe":
        w, d, h, p = _u(rng, 0.9, 1.5), _u(rng, 0.52, 0.65), _u(rng, 1.9, 2.4), _u(rng, 0.05, 0.1)
        rows = [("door", 1.0, 3 if w > 1.25 else 2)]
        if rng.random() < 0.6:
            rows = [("drawer", 0.12, 2), ("drawer", 0.12, 1), ("door", 0.76, rows[0][2])]
    else:
        w, d, h, p = _u(rng, 0.55, 1.05), _u(rng, 0.4, 0.62), _u(rng, 0.6, 0.9), _u(rng, 0.0, 0.12)
        rows = [("door", 0.75, 2 if w > 0.75 else 1)]
        if rng.random() < 0.6:
            rows.append(("drawer", 0.25, 2 if w > 0.8 else 1))
    _plinth(k, w, d, p)
    k.rows(0.0, w, d, p, h - p, rows)
    if size != "small" and rng.random() < 0.5:
        _top(k, w, d, h, rng)
    return model


def drawer_unit(rng, name: str) -> ObjectModel:
    """3–6 drawers: a plain stack, or small drawers side by side over big ones."""
    model, k = new_object(name, "drawer_unit", rng)
    w, d, h, p = _u(rng, 0.4, 1.0), _u(rng, 0.35, 0.55), _u(rng, 0.5, 1.3), _u(rng, 0.0, 0.1)
    if rng.random() < 0.5:
        n = int(rng.integers(3, 7))
        rows = [("drawer", float(f), 1) for f in rng.uniform(0.7, 1.3, n)]
    else:
        big = int(rng.integers(1, 3))
        rows = [("drawer", 1.3, 1)] * big + [("drawer", 0.7, 2)] * int(rng.integers(1, 3))
    _plinth(k, w, d, p)
    k.rows(0.0, w, d, p, h - p, rows)
    _top(k, w, d, h, rng)
    return model


def microwave(rng, name: str) -> ObjectModel:
    """A rounded box with a side-hinged door over most of the front and a control strip."""
    model, k = new_object(name, "microwave", rng, Style.sample(rng, ("rounded",), ("bar", "grip", "none")))
    w, d, h = _u(rng, 0.45, 0.6), _u(rng, 0.32, 0.45), _u(rng, 0.26, 0.36)
    k.add_body(rounded((0.0, 0.0, 0.0), (w, d, h), 0.02, 1))
    split = w * _u(rng, 0.68, 0.78)
    k.add_body(slab((split + 0.004, -0.012, 0.01), (w - 0.01, 0.0, h - 0.01), 0.003))
    k.door((0.0, split, 0.0, h), "left", travel=_u(rng, np.deg2rad(95), np.deg2rad(120)))
    return model


def refrigerator(rng, name: str) -> ObjectModel:
    """Tall: a door over a freezer drawer, two doors side by side, or a freezer door over a door."""
    model, k = new_object(name, "refrigerator", rng, Style.sample(rng, ("rounded", "plain"), ("bar", "grip")))
    w, d, h, p = _u(rng, 0.55, 0.9), _u(rng, 0.6, 0.72), _u(rng, 1.6, 2.0), _u(rng, 0.03, 0.08)
    v = int(rng.integers(3))
    rows = ([("drawer", 0.3, 1), ("door", 0.7, 1)] if v == 0 else
            [("door", 1.0, 2)] if v == 1 else [("door", 0.68, 1), ("door", 0.32, 1)])
    _plinth(k, w, d, p)
    k.rows(0.0, w, d, p, h - p, rows)
    return model


def dishwasher(rng, name: str) -> ObjectModel:
    """A body with a bottom-hinged flap and a control strip along the top."""
    model, k = new_object(name, "dishwasher", rng, Style.sample(rng, ("plain", "rounded"), ("bar", "grip")))
    w, d, h, p = _u(rng, 0.44, 0.6), _u(rng, 0.55, 0.62), _u(rng, 0.8, 0.87), _u(rng, 0.08, 0.12)
    strip = _u(rng, 0.06, 0.1)
    _plinth(k, w, d, p)
    k.add_body(slab((0.0, 0.0, p), (w, d, h), 0.004), slab((0.0, -0.02, h - strip), (w, 0.0, h), 0.004))
    k.door((0.0, w, p, h - strip), "bottom")
    return model


def oven(rng, name: str) -> ObjectModel:
    """A range: bottom-hinged oven door over a storage drawer, controls on top."""
    model, k = new_object(name, "oven", rng, Style.sample(rng, ("plain", "rounded"), ("bar",)))
    w, d, h, p = _u(rng, 0.5, 0.75), _u(rng, 0.55, 0.65), _u(rng, 0.85, 0.92), _u(rng, 0.04, 0.08)
    strip = _u(rng, 0.08, 0.12)
    _plinth(k, w, d, p)
    k.rows(0.0, w, d, p, h - p - strip, [("drawer", 0.25, 1), ("flap_down", 0.75, 1)])
    k.add_body(slab((0.0, -0.03, h - strip), (w, d, h), 0.004))
    return model


def chest(rng, name: str, small: bool = False) -> ObjectModel:
    """An open-topped box (0.3 m boxes to 1.1 m chests) with a top-hinged lid."""
    model, k = new_object(name, "chest", rng)
    w = _u(rng, 0.28, 0.4) if small else _u(rng, 0.6, 1.1)
    d, h = w * _u(rng, 0.5, 0.8), w * _u(rng, 0.5, 0.75)
    t = k.s.t
    k.add_body(slab((0, 0, 0), (w, t, h)), slab((0, d - t, 0), (w, d, h)), slab((0, t, 0), (t, d - t, h)),
               slab((w - t, t, 0), (w, d - t, h)), slab((t, t, 0), (w - t, d - t, t)))
    ov = _u(rng, 0.005, 0.02)
    k.lid(-ov, w + ov, -ov, d + ov / 2, h + _u(rng, 0.001, 0.004), _u(rng, 0.015, 0.04))
    return model


def desk(rng, name: str) -> ObjectModel:
    """A desk: a worktop on a side panel and a pedestal of 2–4 drawers, maybe a drawer under the top."""
    model, k = new_object(name, "desk", rng)
    w, d, h = _u(rng, 1.0, 1.6), _u(rng, 0.55, 0.75), _u(rng, 0.72, 0.78)
    ped = _u(rng, 0.38, 0.48)
    t = k.s.t
    top_z = h - 0.03
    k.add_body(rounded((0.0, -0.02, top_z), (w, d, h), 0.01, 0), slab((w - 0.03, 0.05, 0.0), (w, d - 0.02, top_z)))
    n = int(rng.integers(2, 5))
    k.rows(0.0, ped, d - 0.04, 0.0, top_z, [("drawer", 1.0, 1)] * n, yc=0.02)
    if rng.random() < 0.6:  # a shallow drawer in a frame under the top, between pedestal and leg
        x0, x1, z0 = ped + 0.08, w - 0.11, top_z - 0.11
        k.add_body(slab((x0, 0.02, z0), (x0 + t, d - 0.1, top_z)), slab((x1 - t, 0.02, z0), (x1, d - 0.1, top_z)),
                   slab((x0, 0.02, z0 - t), (x1, d - 0.1, z0)))
        k.drawer((x0, x1, z0 - t, top_z), (x0 + t, x1 - t, z0, top_z - 0.004), d - 0.12, yc=0.02)
    return model


def sliding_cabinet(rng, name: str) -> ObjectModel:
    """A sideboard with two sliding doors on front and back tracks, each opening half the width."""
    model, k = new_object(name, "sliding_cabinet", rng, Style.sample(rng, ("plain",), ("none", "grip")))
    w, d, h, p = _u(rng, 0.9, 1.8), _u(rng, 0.35, 0.5), _u(rng, 0.55, 1.1), _u(rng, 0.03, 0.1)
    _plinth(k, w, d, p)
    k.box_carcass(0.0, w, d, p, h - p)
    t, tf, c = k.s.t, k.s.tf, 0.004
    overlap = _u(rng, 0.02, 0.05)
    z0, z1 = p + t + c, h - t - c
    mid = w / 2
    travel = mid - t - overlap - 0.03
    k.slider((t + c, mid + overlap, z0, z1), 0.006 + tf, 1.0, travel)
    k.slider((mid - overlap, w - t - c, z0, z1), 0.012 + 2 * tf, -1.0, travel)
    return model


def clutter_box(rng, name: str) -> ObjectModel:
    """A static box (a crate, a bin) with no moving part."""
    model, k = new_object(name, "clutter", rng)
    s = rng.uniform(0.15, 0.5, 3)
    k.add_body(slab((0, 0, 0), tuple(s), _u(rng, 0.003, 0.02)))
    return model


def table(rng, name: str) -> ObjectModel:
    """A static table: a rounded top on four legs."""
    model, k = new_object(name, "table", rng)
    w, d, h, leg = _u(rng, 0.7, 1.4), _u(rng, 0.6, 0.9), _u(rng, 0.7, 0.76), _u(rng, 0.04, 0.06)
    k.add_body(rounded((0, 0, h - 0.03), (w, d, h), 0.012, 0))
    for x in (0.04, w - 0.04 - leg):
        for y in (0.04, d - 0.04 - leg):
            k.add_body(slab((x, y, 0), (x + leg, y + leg, h - 0.03), 0.005))
    return model


BUILDERS = {
    "cabinet_small": lambda rng, n: cabinet(rng, n, "small"), "cabinet": cabinet,
    "cabinet_tall": lambda rng, n: cabinet(rng, n, "tall"), "wardrobe": lambda rng, n: cabinet(rng, n, "wardrobe"),
    "drawer_unit": drawer_unit, "microwave": microwave, "refrigerator": refrigerator, "dishwasher": dishwasher,
    "oven": oven, "chest": chest, "box": lambda rng, n: chest(rng, n, small=True), "desk": desk,
    "sliding_cabinet": sliding_cabinet, "clutter_box": clutter_box, "table": table,
}
"""Builder name → ``f(rng, object_name) -> ObjectModel``."""
