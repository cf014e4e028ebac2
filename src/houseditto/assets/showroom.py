"""The broad training world: domain-randomised apartments and free-standing showroom scenes.

:func:`write_broad_scene` draws, from the scene seed alone, either

* a **showroom** (:func:`write_showroom`): a floor slab and no walls, 2–6 objects standing free at any
  yaw — any category of :mod:`houseditto.assets.furniture` or a :func:`modular_cabinet` (0.3 m boxes
  to 2.4 m cabinets, any grid of doors, drawers, flaps and fixed panels) — some standing on another
  object, with static clutter boxes on the floor and on tops. ``scene.json`` declares no rooms, so a
  scan uses the floor-plan-free ring of viewpoints a user's scene gets; or
* a **randomised apartment**: the plain generator's floor plan with every object's build style,
  proportions (in plan), physics and looks randomised (:mod:`houseditto.assets.randomise`).

Frames and units as in :mod:`houseditto.assets.apartment` (metres, z up, floor at z = 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from houseditto.assets.apartment import Layout, Placed, _aabb, _write_scene, generate_apartment
from houseditto.assets.furniture import build
from houseditto.assets.parts import DEFAULT_STYLE, FRONT_M, PAINTS, BuildStyle, Front, ModelBuilder, pick_colour
from houseditto.assets.randomise import Randomisation, draw_style, randomise
from houseditto.assets.urdf_model import ArticulatedModel, Box, Link

SHOWROOM_CATEGORIES = ("modular_cabinet", "base_cabinet", "drawer_chest", "refrigerator", "dishwasher", "oven",
                       "microwave", "nightstand", "storage_chest", "pantry", "sliding_wardrobe", "shelf", "table")
"""What a showroom draws from (``modular_cabinet`` counts :attr:`ShowroomConfig.modular_weight` times)."""


@dataclass(frozen=True)
class ShowroomConfig:
    """What a broad scene is made of (see the module docstring)."""

    showroom_p: float = 0.6
    """Probability that a broad scene is a showroom (else a randomised apartment)."""
    objects: tuple[int, int] = (2, 6)
    """Range of free-standing objects in a showroom (inclusive)."""
    modular_weight: float = 4.0
    """Weight of ``modular_cabinet`` among :data:`SHOWROOM_CATEGORIES` (every other category: 1)."""
    stack_p: float = 0.3
    """Probability that an object stands on an earlier one (when one is low and large enough)."""
    max_host_height_m: float = 1.2
    """Objects this tall or taller carry nothing on top."""
    clutter: tuple[int, int] = (0, 6)
    """Range of static clutter boxes."""
    clutter_size_m: tuple[float, float] = (0.05, 0.4)
    """Edge range of a clutter box (m)."""
    front_clearance_m: float = 0.7
    """Free floor kept in front of every object (room to open it)."""
    randomisation: Randomisation = field(default_factory=Randomisation)
    """Looks, style, proportions and physics of every object."""


def _cells(b: ModelBuilder, column: Front, rng) -> list[tuple[str, Front]]:
    """A column split into 1–4 cells, each a door, drawer, flap or fixed panel (bottom to top)."""
    n = int(rng.integers(1, max(1, min(4, int(column.height / 0.18))) + 1))
    cells = column.rows(rng.uniform(0.6, 1.4, n))
    out = []
    for k, c in enumerate(cells):
        kinds = ["door", "fixed"] if c.height > 0.25 else ["fixed"]
        if c.height < 0.5 and c.width > 0.15:
            kinds += ["drawer", "drawer"]
        if k == 0 and c.height < 0.8:
            kinds.append("flap_bottom")
        if k == n - 1 and c.height < 0.8:
            kinds.append("flap_top")
        out.append((str(rng.choice(kinds)), c))
    return out


def modular_cabinet(rng, name, style: BuildStyle = DEFAULT_STYLE) -> ArticulatedModel:
    """A box cabinet of any size (0.3–2.4 m wide and tall) with a grid of fronts: columns of cells;
    side-hinged doors hinge on the outer sides only (inner columns hold drawers, flaps and panels)."""
    b = ModelBuilder(name, "modular_cabinet", rng, style)
    w, h, d = float(rng.uniform(0.3, 2.4)), float(rng.uniform(0.3, 2.4)), float(rng.uniform(0.3, 0.7))
    body = pick_colour(rng, PAINTS)
    front_c = body if rng.random() < 0.5 else pick_colour(rng, PAINTS)
    z0 = float(rng.choice([0.0, rng.uniform(0.03, 0.15)]))
    if z0 > 0:
        b.box((d - 0.04, w - 0.04, z0), (0.0, 0.0, z0 / 2), body)
    opening = b.carcass(w, d, z0, z0 + h, body, shelves=int(h > 0.8))
    n_cols = int(rng.integers(1, max(1, min(4, int(w / 0.3))) + 1))
    columns = opening.columns(n_cols) if n_cols > 1 else [opening]
    x_front = d / 2
    for i, col in enumerate(columns):
        outer = "left" if i == 0 else "right" if i == n_cols - 1 else None
        for kind, cell in _cells(b, col, rng):
            handle = b.pick_handle()
            if kind == "door" and outer is not None:
                hinge = outer if n_cols > 1 else str(rng.choice(["left", "right"]))
                b.door(cell, x_front, hinge, front_c, handle, body)
            elif kind == "drawer" and cell.width > 2 * 0.018 + 0.03:
                b.drawer(cell, x_front, d * 0.85, front_c, body, handle, body)
            elif kind in ("flap_bottom", "flap_top"):
                b.door(cell, x_front, kind.removeprefix("flap_"), front_c, handle, body)
            else:
                b.box((FRONT_M, cell.width, cell.height),
                      (x_front + FRONT_M / 2, (cell.y0 + cell.y1) / 2, (cell.z0 + cell.z1) / 2), front_c)
    return b.model


def _object(category: str, rng, cfg: ShowroomConfig, name: str) -> ArticulatedModel:
    style = draw_style(rng, cfg.randomisation)
    seed = int(rng.integers(2**31))
    if category == "modular_cabinet":
        model = modular_cabinet(np.random.default_rng(seed), name, style)
    else:
        model = build(category, seed, name, style)
    lo, _ = model.bounds()
    if lo[2] > 0.05:  # a wall unit stands on the floor in a showroom
        for link in model.links[:1]:
            link.boxes.append(Box((0.05, 0.05, float(lo[2])), (0.0, 0.0, float(lo[2]) / 2), link.boxes[0].rgba))
    return randomise(model, rng, cfg.randomisation)


def _front_zone(model: ArticulatedModel, pos, yaw, depth: float):
    """World AABB of the floor in front of an object at (pos, yaw): its front face pushed ``depth`` out."""
    lo, hi = model.bounds()
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pts = np.array([[x, y, z] for x in (hi[0], hi[0] + depth) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    w = pts @ rot.T + pos
    return w.min(axis=0), w.max(axis=0)


def _stack_on(model, host: Placed, rng) -> tuple[np.ndarray, float] | None:
    """A pose for ``model`` on top of ``host`` (front flush-ish with the host's), or None if it does not fit."""
    lo, hi = model.bounds()
    hlo, hhi = host.model.bounds()
    if hi[1] - lo[1] > hhi[1] - hlo[1] or hi[0] - lo[0] > hhi[0] - hlo[0]:
        return None
    local = np.array([hhi[0] - hi[0] - 0.02, rng.uniform(hlo[1] - lo[1], hhi[1] - hi[1]), hhi[2]])
    c, s = np.cos(host.yaw), np.sin(host.yaw)
    pos = host.position + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]])
    return pos, host.yaw


def _place_free(model, layout: Layout, rng, half_extent: float, cfg: ShowroomConfig) -> Placed | None:
    for _ in range(60):
        yaw = float(rng.uniform(-np.pi, np.pi))
        pos = np.array([rng.uniform(-half_extent, half_extent), rng.uniform(-half_extent, half_extent), 0.0])
        lo, hi = _aabb(model, pos, yaw)
        zone = _front_zone(model, pos, yaw, cfg.front_clearance_m)
        if layout.free(lo, hi, zone):
            layout.add(lo, hi, zone)
            return Placed(model, pos, yaw, lo, hi)
    return None


def _clutter(rng, cfg: ShowroomConfig, placed: list[Placed], layout: Layout, half_extent: float) -> list[Placed]:
    out = []
    for k in range(int(rng.integers(cfg.clutter[0], cfg.clutter[1] + 1))):
        size = tuple(float(v) for v in rng.uniform(*cfg.clutter_size_m, 3))
        model = ArticulatedModel(f"clutter_{k}", "clutter", [Link("base", [
            Box(size, (0.0, 0.0, size[2] / 2), (*rng.uniform(0.05, 0.95, 3), 1.0))], mass_kg=1.0)])
        tops = [p for p in placed if p.hi[2] < cfg.max_host_height_m + 0.3]
        if tops and rng.random() < 0.5:
            host = tops[int(rng.integers(len(tops)))]
            hlo, hhi = host.model.bounds()
            local = np.array([rng.uniform(hlo[0] * 0.6, 0.0), rng.uniform(hlo[1], hhi[1]) * 0.6, hhi[2]])
            c, s = np.cos(host.yaw), np.sin(host.yaw)
            pos = host.position + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]])
            yaw = host.yaw + float(rng.uniform(-0.5, 0.5))
            lo, hi = _aabb(model, pos, yaw)
            if layout.free(lo, hi, host=(host.lo, host.hi)):
                layout.add(lo, hi)
                out.append(Placed(model, pos, yaw, lo, hi))
            continue
        p = _place_free(model, layout, rng, half_extent, cfg)
        if p is not None:
            out.append(p)
    return out


def showroom(seed: int, cfg: ShowroomConfig = ShowroomConfig()) -> tuple[list[Placed], ArticulatedModel]:
    """Placed objects and the floor slab of showroom ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, 0x5A0])
    weights = np.array([cfg.modular_weight if c == "modular_cabinet" else 1.0 for c in SHOWROOM_CATEGORIES])
    n = int(rng.integers(cfg.objects[0], cfg.objects[1] + 1))
    half_extent = 0.5 + 0.5 * n
    layout, placed = Layout(), []
    for i in range(n):
        category = str(SHOWROOM_CATEGORIES[rng.choice(len(weights), p=weights / weights.sum())])
        model = _object(category, rng, cfg, f"{category}_{i}")
        hosts = [p for p in placed if p.hi[2] < cfg.max_host_height_m and p.model.category != "table"]
        pose = None
        if hosts and rng.random() < cfg.stack_p:
            host = hosts[int(rng.integers(len(hosts)))]
            pose = _stack_on(model, host, rng)
            if pose is not None:
                lo, hi = _aabb(model, *pose)
                if layout.free(lo, hi, host=(host.lo, host.hi)):
                    layout.add(lo, hi)
                    placed.append(Placed(model, pose[0], pose[1], lo, hi))
                    continue
        p = _place_free(model, layout, rng, half_extent, cfg)
        if p is not None:
            placed.append(p)
    placed += _clutter(rng, cfg, placed, layout, half_extent)
    side = 2 * half_extent + 2.0
    floor_c = (*np.full(3, rng.uniform(0.3, 0.8)), 1.0)
    structure = ArticulatedModel("structure", "structure", [Link("base", [
        Box((side, side, 0.1), (0.0, 0.0, -0.05), floor_c)], mass_kg=1000.0)])
    return placed, structure


def write_showroom(seed: int, out_dir: str | Path, cfg: ShowroomConfig = ShowroomConfig()) -> Path:
    """Write showroom ``seed`` into ``out_dir`` (scene.json, assets/*.urdf, ground_truth.json)."""
    placed, structure = showroom(seed, cfg)
    meta = {"generator": "houseditto.assets.showroom", "seed": int(seed), "kind": "showroom"}
    return _write_scene(out_dir, f"showroom_{seed}", placed, structure, meta)


def write_broad_scene(seed: int, out_dir: str | Path, cfg: ShowroomConfig = ShowroomConfig()) -> Path:
    """Broad scene ``seed``: a showroom or a randomised apartment (see the module docstring)."""
    rng = np.random.default_rng([seed, 0xB40AD])
    if rng.random() < cfg.showroom_p:
        return write_showroom(seed, out_dir, cfg)
    rooms, placed, structure = generate_apartment(seed, randomisation=cfg.randomisation)
    meta = {"generator": "houseditto.assets.showroom.write_broad_scene", "seed": int(seed), "kind": "apartment",
            "rooms": [{"kind": r.kind, "x0": r.x0, "y0": r.y0, "x1": r.x1, "y1": r.y1} for r in rooms]}
    return _write_scene(out_dir, f"broad_apartment_{seed}", placed, structure, meta)


WORLDS = {"apartment": "the plain generator's apartments", "broad": "showrooms and randomised apartments"}
"""Scene generators a collection can draw from (:func:`write_world_scene`)."""


def write_world_scene(world: str, seed: int, out_dir: str | Path) -> Path:
    """Scene ``seed`` of generator ``world`` (one of :data:`WORLDS`) into ``out_dir``."""
    from houseditto.assets.apartment import write_apartment

    if world == "apartment":
        return write_apartment(seed, out_dir)
    if world == "broad":
        return write_broad_scene(seed, out_dir)
    raise ValueError(f"unknown world {world!r}; choose from {', '.join(WORLDS)}")

