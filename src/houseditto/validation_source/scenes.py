"""Scenes of the validation source: free-standing objects on a floor slab (no walls), each group
of objects at a random yaw, some clutter; written as ``scene.json`` + URDF/OBJ and a manifest.

World frame: metres, z up, the floor's top at z = 0. Every object's URDF root frame is its object
frame (front-left-bottom corner, front −y), placed by ``scene.json`` position and yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from houseditto.assets.scene_spec import SceneObject, SceneSpec
from houseditto.conventions import yaw_to_quat
from houseditto.io_utils import atomic_write_json
from houseditto.validation_source.categories import BUILDERS, grey
from houseditto.validation_source.kit import slab
from houseditto.validation_source.kitchen import kitchen
from houseditto.validation_source.model import REVOLUTE, ObjectModel, Part, write_object

MANIFEST_FORMAT_VERSION = 1
DEFAULT_SCENES = 10
OPENING_CLEARANCE_M = 0.5
"""Free floor kept in front of every group beyond its footprint, for doors to swing (m)."""

RECIPES: list[list] = [
    ["box", "cabinet_small", "clutter_box"],
    ["refrigerator", "dishwasher", "clutter_box", "table"],
    ["wardrobe", "drawer_unit", "box"],
    ["desk", "sliding_cabinet", "cabinet_tall", "clutter_box"],
    [("stack", "cabinet", "microwave"), "oven", "chest"],
    ["kitchen", "clutter_box"],
    [("row", "drawer_unit", "cabinet", "drawer_unit"), "refrigerator", "table"],
    [("stack", "cabinet", "cabinet_small"), "dishwasher", ("stack", "table", "microwave")],
    ["wardrobe", "sliding_cabinet", "chest", "clutter_box", "clutter_box"],
    ["oven", "refrigerator", "desk", "box", ("row", "drawer_unit", "cabinet_small")],
]
"""One entry per default scene: builder names, ``("row", ...)`` side by side or ``("stack", a, b)``
(b standing on a); every group gets its own yaw. Recipe 5 is the kitchen."""


@dataclass
class Placed:
    """An object model and its pose: ``position`` (3,) m of its object frame, ``yaw`` rad about z."""

    model: ObjectModel
    position: np.ndarray
    yaw: float


def _build(kind: str, rng, name: str) -> ObjectModel:
    return kitchen(rng, name, int(rng.integers(22, 29))) if kind == "kitchen" else BUILDERS[kind](rng, name)


def _group(entry, rng, names: dict) -> list[tuple[ObjectModel, np.ndarray]]:
    """Models of one recipe entry with their offsets in the group frame (m)."""
    def make(kind):
        i = names.get(kind, 0)
        names[kind] = i + 1
        return _build(kind, rng, f"{kind}_{i}")

    if isinstance(entry, str):
        return [(make(entry), np.zeros(3))]
    if entry[0] == "stack":
        base, top = make(entry[1]), make(entry[2])
        (blo, bhi), (tlo, thi) = base.bounds(), top.bounds()
        off = np.array([(bhi[0] + blo[0] - thi[0] - tlo[0]) / 2, 0.03 - tlo[1], bhi[2] + 0.001 - tlo[2]])
        return [(base, np.zeros(3)), (top, off)]
    out, x = [], 0.0
    for kind in entry[1:]:
        m = make(kind)
        lo, hi = m.bounds()
        out.append((m, np.array([x - lo[0], 0.0, 0.0])))
        x += hi[0] - lo[0] + float(rng.uniform(0.005, 0.03))
    return out


def _footprint(members) -> tuple[np.ndarray, np.ndarray]:
    lo = np.min([m.bounds()[0] + o for m, o in members], axis=0)
    hi = np.max([m.bounds()[1] + o for m, o in members], axis=0)
    return lo, hi


def _widest_front(members) -> float:
    """The largest extent (m) of any hinged part of the group: how far a door may swing out."""
    sizes = [float(max(p.bounds()[1] - p.bounds()[0])) for m, _ in members for p in m.movable if p.kind == REVOLUTE]
    return max([0.0, *sizes])


def layout(recipe: list, rng: np.random.Generator) -> list[Placed]:
    """Build a recipe's objects and scatter its groups on the floor without overlap: each group is a
    disc (its footprint's half-diagonal plus room for its doors to swing) at a random yaw."""
    names: dict = {}
    groups = [_group(e, rng, names) for e in recipe]
    discs, placed = [], []
    for members in groups:
        lo, hi = _footprint(members)
        centre = (lo + hi) / 2.0
        radius = float(np.linalg.norm((hi - lo)[:2]) / 2.0 + max(OPENING_CLEARANCE_M, _widest_front(members)) / 2)
        for attempt in range(2000):
            half = 0.5 + 0.002 * attempt + sum(r for _, r in discs)
            xy = rng.uniform(-half, half, 2) if discs else np.zeros(2)
            if all(np.linalg.norm(xy - c) >= radius + r for c, r in discs):
                break
        discs.append((xy, radius))
        yaw = float(rng.uniform(-math.pi, math.pi))
        c, s = math.cos(yaw), math.sin(yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        for model, off in members:
            local = off - np.array([centre[0], centre[1], 0.0])
            placed.append(Placed(model, np.array([xy[0], xy[1], 0.0]) + rz @ local, yaw))
    return placed


def _floor(placed: list[Placed], rng) -> ObjectModel:
    """A floor slab (top at z = 0) under every object with a 0.4 m margin."""
    pts = []
    for p in placed:
        lo, hi = p.model.bounds()
        c, s = math.cos(p.yaw), math.sin(p.yaw)
        for x in (lo[0], hi[0]):
            for y in (lo[1], hi[1]):
                pts.append(p.position[:2] + np.array([c * x - s * y, s * x + c * y]))
    lo, hi = np.min(pts, axis=0) - 0.4, np.max(pts, axis=0) + 0.4
    body = Part("floor", [slab((lo[0], lo[1], -0.05), (hi[0], hi[1], 0.0), 0.01)], 0.0)
    return ObjectModel("floor", "floor", [body], grey(rng))


def write_scene(recipe: list, out_dir: str | Path, seed: int, name: str) -> dict:
    """Build and write one scene into ``out_dir`` (scene.json, objects/*.urdf, objects/*/*.obj);
    returns its manifest entry."""
    out_dir = Path(out_dir)
    rng = np.random.default_rng(seed)
    placed = layout(recipe, rng)
    floor = _floor(placed, rng)
    folder = out_dir / "objects"
    objects = [SceneObject(write_object(floor, folder, rng).resolve(), (0.0, 0.0, 0.0), name="floor",
                           category="floor")]
    entry = []
    for p in placed:
        urdf = write_object(p.model, folder, np.random.default_rng(rng.integers(2**32)))
        quat = tuple(float(q) for q in yaw_to_quat(p.yaw))
        objects.append(SceneObject(urdf.resolve(), tuple(float(v) for v in p.position), quat, 1.0, p.model.name,
                                   p.model.category))
        kinds = [q.kind for q in p.model.movable]
        entry.append({"name": p.model.name, "category": p.model.category, "joints": len(kinds),
                      "revolute": kinds.count("revolute"), "prismatic": kinds.count("prismatic")})
    meta = {"generator": "houseditto.validation_source", "seed": int(seed), "walls": False}
    SceneSpec(objects, name, meta).save(out_dir / "scene.json")
    return {"name": name, "path": f"{out_dir.name}/scene.json", "joints": sum(o["joints"] for o in entry),
            "objects": entry}


def build_validation_set(out: str | Path, scenes: int = DEFAULT_SCENES, seed: int = 0) -> dict:
    """Write ``scenes`` scenes into ``out/scene_NN/`` and ``out/manifest.json``; returns the manifest.
    Scene ``i`` follows ``RECIPES[i % len(RECIPES)]`` with its own seed drawn from ``seed``."""
    if scenes < 1:
        raise ValueError("scenes must be at least 1")
    out = Path(out)
    seeds = np.random.default_rng(seed).integers(2**31, size=scenes)
    entries = [write_scene(RECIPES[i % len(RECIPES)], out / f"scene_{i:02d}", int(seeds[i]), f"val_{seed}_{i:02d}")
               for i in range(scenes)]
    manifest = {"format_version": MANIFEST_FORMAT_VERSION, "generator": "houseditto.validation_source",
                "seed": int(seed), "front_axis_object_frame": [0.0, -1.0, 0.0],
                "total_joints": sum(e["joints"] for e in entries), "scenes": entries}
    atomic_write_json(out / "manifest.json", manifest)
    return manifest
