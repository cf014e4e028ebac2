"""Procedural furniture categories: each builder maps a seeded RNG to an :class:`ArticulatedModel`.

Sizes are metres; the object frame is that of :mod:`houseditto.conventions` (front faces +x).
``CATEGORIES`` is the registry: name → :class:`Category` (builder + how it is placed in a room).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from houseditto.assets.parts import (
    APPLIANCE,
    DEFAULT_STYLE,
    FRONT_M,
    METALS,
    PAINTS,
    WOODS,
    BuildStyle,
    Front,
    ModelBuilder,
    pick_colour,
)
from houseditto.assets.urdf_model import ArticulatedModel


def _u(rng, lo, hi) -> float:
    return float(rng.uniform(lo, hi))


def _colours(rng, body=WOODS, front=None):
    body_c = pick_colour(rng, body)
    front_c = body_c if (front is None or rng.random() < 0.4) else pick_colour(rng, front)
    return body_c, front_c, pick_colour(rng, METALS)


def _door_row(b: ModelBuilder, f: Front, x_front, front_c, metal, n_doors: int) -> None:
    """One or two side-hinged doors across ``f`` (two doors hinge on the outer sides)."""
    rng = b.rng
    if n_doors == 1:
        b.door(f, x_front, str(rng.choice(["left", "right"])), front_c, b.pick_handle(), metal)
    else:
        left, right = f.columns(2)
        handle = b.pick_handle()
        b.door(left, x_front, "left", front_c, handle, metal)
        b.door(right, x_front, "right", front_c, handle, metal)


def base_cabinet(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "base_cabinet", rng, style)
    w, d, h, plinth = _u(rng, 0.4, 1.0), _u(rng, 0.5, 0.6), _u(rng, 0.8, 0.9), 0.1
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    b.box((d - 0.06, w - 0.04, plinth), (-0.03, 0.0, plinth / 2), (0.1, 0.1, 0.1, 1.0))
    opening = b.carcass(w, d, plinth, h, body, shelves=1)
    b.box((d + 0.03, w + 0.01, 0.03), (0.015, 0.0, h + 0.015), pick_colour(rng, PAINTS))
    x_front = d / 2
    if rng.random() < 0.4:
        doors, top = opening.rows([0.78, 0.22])
        b.drawer(top, x_front, d * 0.85, front_c, body, b.pick_handle(), metal)
    else:
        doors = opening
    _door_row(b, doors, x_front, front_c, metal, 1 if w < 0.6 or rng.random() < 0.3 else 2)
    return b.model


def drawer_chest(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "drawer_chest", rng, style)
    w, d, h = _u(rng, 0.5, 1.2), _u(rng, 0.4, 0.55), _u(rng, 0.6, 1.3)
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    leg = _u(rng, 0.03, 0.12)
    b.box((d - 0.04, w - 0.04, leg), (0.0, 0.0, leg / 2), body)
    opening = b.carcass(w, d, leg, h, body)
    n = int(rng.integers(1, 6))
    handle = b.pick_handle()
    for row in opening.rows(rng.uniform(0.8, 1.2, n)):
        b.drawer(row, d / 2, d * 0.85, front_c, body, handle, metal)
    return b.model


def wall_cabinet(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "wall_cabinet", rng, style)
    w, d, h, z0 = _u(rng, 0.4, 0.9), _u(rng, 0.3, 0.38), _u(rng, 0.5, 0.8), _u(rng, 1.4, 1.5)
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    opening = b.carcass(w, d, z0, z0 + h, body, shelves=1)
    if rng.random() < 0.25:
        b.door(opening, d / 2, "top", front_c, b.pick_handle(), metal)
    else:
        _door_row(b, opening, d / 2, front_c, metal, 1 if w < 0.6 else 2)
    return b.model


def pantry(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "pantry", rng, style)
    w, d, h = _u(rng, 0.8, 1.2), _u(rng, 0.55, 0.65), _u(rng, 1.8, 2.2)
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    opening = b.carcass(w, d, 0.0, h, body, shelves=3)
    _door_row(b, opening, d / 2, front_c, metal, 2)
    return b.model


def refrigerator(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "refrigerator", rng, style)
    w, d, h = _u(rng, 0.6, 0.9), _u(rng, 0.65, 0.75), _u(rng, 1.6, 1.9)
    body = pick_colour(rng, APPLIANCE)
    metal = pick_colour(rng, METALS)
    opening = b.carcass(w, d, 0.0, h, body, shelves=2)
    layout = rng.choice(["single", "top_freezer", "side_by_side"])
    if rng.random() < 0.4:
        drawer_f, opening = opening.rows([0.22, 0.78])
        b.drawer(drawer_f, d / 2, d * 0.8, body, body, "bar", metal)
    hinge = str(rng.choice(["left", "right"]))
    if layout == "single":
        b.door(opening, d / 2, hinge, body, "bar", metal)
    elif layout == "top_freezer":
        low, high = opening.rows([0.7, 0.3])
        b.door(low, d / 2, hinge, body, "bar", metal)
        b.door(high, d / 2, hinge, body, "bar", metal)
    else:
        _door_row(b, opening, d / 2, body, metal, 2)
    return b.model


def dishwasher(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "dishwasher", rng, style)
    w, d, h = _u(rng, 0.45, 0.6), _u(rng, 0.55, 0.6), _u(rng, 0.82, 0.88)
    body = pick_colour(rng, APPLIANCE)
    opening = b.carcass(w, d, 0.0, h, body, shelves=1)
    plinth, door_f = opening.rows([0.1, 0.9])
    b.box((0.01, plinth.width, plinth.height), (d / 2 + 0.005, 0.0, (plinth.z0 + plinth.z1) / 2), body)
    b.door(door_f, d / 2, "bottom", body, str(rng.choice(["bar", "none"])), pick_colour(rng, METALS))
    return b.model


def oven(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "oven", rng, style)
    w, d, h = _u(rng, 0.55, 0.75), _u(rng, 0.55, 0.62), _u(rng, 0.85, 0.92)
    body = pick_colour(rng, APPLIANCE)
    metal = pick_colour(rng, METALS)
    opening = b.carcass(w, d, 0.0, h, body, shelves=1)
    low, door_f, panel = opening.rows([0.2, 0.65, 0.15])
    b.box((0.015, panel.width, panel.height), (d / 2 + 0.0075, 0.0, (panel.z0 + panel.z1) / 2),
          (0.1, 0.1, 0.1, 1.0))
    b.door(door_f, d / 2, "bottom", (0.12, 0.12, 0.13, 1.0), "bar", metal)
    if rng.random() < 0.5:
        b.drawer(low, d / 2, d * 0.8, body, body, "bar", metal)
    else:
        b.box((0.01, low.width, low.height), (d / 2 + 0.005, 0.0, (low.z0 + low.z1) / 2), body)
    b.box((d, w, 0.02), (0.0, 0.0, h + 0.01), (0.1, 0.1, 0.1, 1.0))
    return b.model


def microwave(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "microwave", rng, style)
    w, d, h = _u(rng, 0.45, 0.6), _u(rng, 0.35, 0.45), _u(rng, 0.27, 0.35)
    body = pick_colour(rng, APPLIANCE)
    opening = b.carcass(w, d, 0.0, h, body)
    door_f = Front(opening.y0, opening.y0 + 0.72 * opening.width, opening.z0, opening.z1)
    panel = Front(door_f.y1 + 0.004, opening.y1, opening.z0, opening.z1)
    b.box((FRONT_M, panel.width, panel.height), (d / 2 + FRONT_M / 2, (panel.y0 + panel.y1) / 2,
                                                 (panel.z0 + panel.z1) / 2), (0.1, 0.1, 0.1, 1.0))
    b.door(door_f, d / 2, "left", (0.1, 0.1, 0.12, 1.0), str(rng.choice(["bar", "none"])),
           pick_colour(rng, METALS), upper=float(rng.uniform(np.deg2rad(90), np.deg2rad(110))))
    return b.model


def nightstand(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "nightstand", rng, style)
    w, d, h = _u(rng, 0.4, 0.55), _u(rng, 0.35, 0.45), _u(rng, 0.5, 0.65)
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    leg = 0.05
    b.box((d - 0.04, w - 0.04, leg), (0.0, 0.0, leg / 2), body)
    opening = b.carcass(w, d, leg, h, body)
    low, top = opening.rows([0.68, 0.32])
    b.drawer(top, d / 2, d * 0.85, front_c, body, b.pick_handle(), metal)
    b.door(low, d / 2, str(rng.choice(["left", "right"])), front_c, b.pick_handle(), metal)
    return b.model


def storage_chest(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "storage_chest", rng, style)
    w, d, h = _u(rng, 0.7, 1.1), _u(rng, 0.4, 0.55), _u(rng, 0.4, 0.55)
    body = pick_colour(rng, WOODS)
    b.carcass(w, d, 0.0, h, body, top=False)
    b.box((FRONT_M, w - 0.036, h - 0.018), (d / 2 - FRONT_M / 2, 0.0, h / 2 + 0.009), body)
    b.lid(w, d, h, body, b.pick_handle(), pick_colour(rng, METALS))
    return b.model


def toilet(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "toilet", rng, style)
    white = pick_colour(rng, [(0.96, 0.96, 0.96)])
    bowl_w, bowl_d, seat_h = _u(rng, 0.36, 0.42), _u(rng, 0.5, 0.6), _u(rng, 0.4, 0.45)
    tank_d = 0.18
    x_tank = -bowl_d / 2 - tank_d / 2 + 0.1
    b.box((bowl_d - 0.1, bowl_w * 0.6, seat_h - 0.03), (0.05, 0.0, (seat_h - 0.03) / 2), white)
    b.box((bowl_d - 0.1, bowl_w, 0.06), (0.05, 0.0, seat_h - 0.06), white)
    b.box((tank_d, bowl_w + 0.04, 0.38), (x_tank, 0.0, seat_h + 0.16), white)
    lid_depth = bowl_d - 0.12
    b.lid(bowl_w, lid_depth, seat_h - 0.03, white, "none", white, x_back=0.05 - lid_depth / 2 + 0.01,
          upper=float(rng.uniform(np.deg2rad(75), np.deg2rad(90))))
    return b.model


def room_door(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    """A hinged door in a doorway; object frame at the doorway's floor centre, opening towards +x."""
    b = ModelBuilder(name, "room_door", rng, style)
    w, h, t = _u(rng, 0.78, 0.9), _u(rng, 2.0, 2.1), 0.04
    frame_c = pick_colour(rng, [(0.95, 0.95, 0.95), *WOODS])
    door_c = pick_colour(rng, [*PAINTS, *WOODS])
    post = 0.05
    for sy in (-1, 1):
        b.box((0.12, post, h + post), (0.0, sy * (w / 2 + post / 2), (h + post) / 2), frame_c)
    b.box((0.12, w, post), (0.0, 0.0, h + post / 2), frame_c)
    f = Front(-w / 2 + 0.003, w / 2 - 0.003, 0.01, h - 0.003)
    hinge = str(rng.choice(["left", "right"]))
    b.door(f, 0.06 - t, hinge, door_c, "bar", pick_colour(rng, METALS),
           upper=float(np.deg2rad(rng.uniform(85, 100))), mass=float(rng.uniform(8, 15)), thickness=t)
    return b.model


def sliding_wardrobe(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "sliding_wardrobe", rng, style)
    w, d, h = _u(rng, 1.2, 2.0), _u(rng, 0.58, 0.65), _u(rng, 2.0, 2.2)
    body, front_c, metal = _colours(rng, WOODS, PAINTS)
    opening = b.carcass(w, d, 0.0, h, body, shelves=1)
    left, right = opening.columns(2)
    fixed, moving = (left, right) if rng.random() < 0.5 else (right, left)
    b.box((FRONT_M, fixed.width, fixed.height), (d / 2 + FRONT_M / 2, (fixed.y0 + fixed.y1) / 2,
                                                 (fixed.z0 + fixed.z1) / 2), front_c)
    direction = -1.0 if moving is right else 1.0
    b.slider(moving, d / 2 + FRONT_M + 0.005, direction, float(rng.uniform(0.8, 0.95) * moving.width),
             front_c, str(rng.choice(["bar", "none"])), metal)
    return b.model


# --- static distractors -----------------------------------------------------------------------

def table(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "table", rng, style)
    w, d, h = _u(rng, 0.8, 1.6), _u(rng, 0.6, 1.0), _u(rng, 0.7, 0.78)
    c = pick_colour(rng, WOODS)
    b.box((d, w, 0.04), (0.0, 0.0, h - 0.02), c)
    for sx in (-1, 1):
        for sy in (-1, 1):
            b.box((0.05, 0.05, h - 0.04), (sx * (d / 2 - 0.05), sy * (w / 2 - 0.05), (h - 0.04) / 2), c)
    return b.model


def shelf(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "shelf", rng, style)
    w, d, h = _u(rng, 0.6, 1.2), _u(rng, 0.3, 0.4), _u(rng, 1.0, 2.0)
    b.carcass(w, d, 0.0, h, pick_colour(rng, WOODS), shelves=int(rng.integers(2, 5)))
    return b.model


def counter(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "counter", rng, style)
    w, d, h = _u(rng, 0.6, 1.2), _u(rng, 0.55, 0.62), _u(rng, 0.85, 0.92)
    b.box((d - 0.02, w, h - 0.03), (-0.01, 0.0, (h - 0.03) / 2), pick_colour(rng, PAINTS))
    b.box((d, w, 0.03), (0.0, 0.0, h - 0.015), pick_colour(rng, PAINTS))
    return b.model


def sofa(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "sofa", rng, style)
    w, d = _u(rng, 1.5, 2.2), _u(rng, 0.8, 0.95)
    c = pick_colour(rng, PAINTS)
    b.box((d, w, 0.42), (0.0, 0.0, 0.21), c)
    b.box((0.2, w, 0.45), (-d / 2 + 0.1, 0.0, 0.42 + 0.225), c)
    for sy in (-1, 1):
        b.box((d, 0.18, 0.2), (0.0, sy * (w / 2 - 0.09), 0.52), c)
    return b.model


def bed(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    b = ModelBuilder(name, "bed", rng, style)
    w, length = _u(rng, 0.9, 1.8), _u(rng, 1.95, 2.1)
    frame = pick_colour(rng, WOODS)
    b.box((length, w, 0.3), (0.0, 0.0, 0.15), frame)
    b.box((length - 0.05, w - 0.05, 0.2), (0.02, 0.0, 0.4), pick_colour(rng, PAINTS))
    b.box((0.06, w, 1.0), (-length / 2 + 0.03, 0.0, 0.5), frame)
    return b.model


@dataclass(frozen=True)
class Category:
    """A furniture category: ``placement`` is 'floor' (against a wall), 'wall' (hung above base
    units), 'counter' (stands on a counter-height unit), 'free' (anywhere on the floor) or 'doorway'."""

    build: Callable[[np.random.Generator, str, BuildStyle], ArticulatedModel]
    placement: str
    articulated: bool = True


CATEGORIES: dict[str, Category] = {
    "base_cabinet": Category(base_cabinet, "floor"),
    "drawer_chest": Category(drawer_chest, "floor"),
    "wall_cabinet": Category(wall_cabinet, "wall"),
    "pantry": Category(pantry, "floor"),
    "refrigerator": Category(refrigerator, "floor"),
    "dishwasher": Category(dishwasher, "floor"),
    "oven": Category(oven, "floor"),
    "microwave": Category(microwave, "counter"),
    "nightstand": Category(nightstand, "floor"),
    "storage_chest": Category(storage_chest, "floor"),
    "toilet": Category(toilet, "floor"),
    "room_door": Category(room_door, "doorway"),
    "sliding_wardrobe": Category(sliding_wardrobe, "floor"),
    "table": Category(table, "free", articulated=False),
    "shelf": Category(shelf, "floor", articulated=False),
    "counter": Category(counter, "floor", articulated=False),
    "sofa": Category(sofa, "floor", articulated=False),
    "bed": Category(bed, "floor", articulated=False),
}
ARTICULATED = tuple(k for k, c in CATEGORIES.items() if c.articulated)


def build(category: str, seed: int, name: str | None = None, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    """Build one object of ``category`` deterministically from ``seed`` (and ``style``)."""
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; choose from {', '.join(CATEGORIES)}")
    rng = np.random.default_rng(seed)
    return CATEGORIES[category].build(rng, name or f"{category}_{seed}", style)
