"""Procedural apartments: rooms, walls with doorways, furniture against the walls, no interpenetration.

A generated apartment is written as a ``scene.json`` (:mod:`houseditto.assets.scene_spec`) plus one
URDF per object and ``ground_truth.json`` (every movable joint, world frame). World frame: metres, z
up, floor at z = 0, the apartment's rooms in the quadrant x, y ≥ 0.

Seeds define splits (:mod:`houseditto.assets.splits`: train, val, dev-test, the sealed test split, and
the demo apartment outside them all).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from houseditto.assets.furniture import CATEGORIES, build
from houseditto.assets.scene_spec import SceneObject, SceneSpec
from houseditto.assets.splits import DEMO_SEED as DEMO_SEED  # re-exported: the splits live in assets.splits
from houseditto.assets.splits import SPLIT_SEED_BASE as SPLIT_SEED_BASE
from houseditto.assets.splits import split_seed as split_seed
from houseditto.assets.urdf_model import ArticulatedModel, Box, Link
from houseditto.conventions import yaw_to_quat
from houseditto.io_utils import atomic_write_json, atomic_write_text

WALL_H_M = 2.6
WALL_T_M = 0.1
DOORWAY_W_M = 1.0
MAX_MOVABLE, MIN_MOVABLE = 40, 5

ROOM_TYPES = ("kitchen", "bedroom", "living_room", "bathroom", "bedroom", "living_room")
WISHLIST = {
    "kitchen": ["refrigerator", "base_cabinet", "dishwasher", "base_cabinet", "oven", "base_cabinet",
                "pantry", "counter", "base_cabinet", "wall_cabinet", "wall_cabinet", "wall_cabinet",
                "microwave", "table"],
    "bedroom": ["bed", "nightstand", "nightstand", "sliding_wardrobe", "drawer_chest", "pantry",
                "storage_chest", "shelf"],
    "living_room": ["sofa", "base_cabinet", "drawer_chest", "shelf", "storage_chest", "table",
                    "drawer_chest", "base_cabinet", "wall_cabinet"],
    "bathroom": ["toilet", "base_cabinet", "wall_cabinet", "drawer_chest"],
}


@dataclass(frozen=True)
class Room:
    """Axis-aligned room interior ``[x0, x1] × [y0, y1]`` (m, world frame, inside the walls)."""

    kind: str
    x0: float
    y0: float
    x1: float
    y1: float


@dataclass
class Placed:
    """An object placed in the world: pose (position, yaw about z) and its world AABB."""

    model: ArticulatedModel
    position: np.ndarray
    yaw: float
    lo: np.ndarray
    hi: np.ndarray


def _aabb(model: ArticulatedModel, pos, yaw) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = model.bounds()
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    w = corners @ rot.T + pos
    return w.min(axis=0), w.max(axis=0)


def _overlap(alo, ahi, blo, bhi, margin=0.0) -> bool:
    return bool(np.all(alo < bhi - margin) and np.all(blo < ahi - margin))


class Layout:
    """Bodies and keep-out zones placed so far; the single place overlap is decided."""

    def __init__(self):
        self.bodies: list[tuple[np.ndarray, np.ndarray]] = []
        self.zones: list[tuple[np.ndarray, np.ndarray]] = []

    def free(self, lo, hi, zone=None, host=None) -> bool:
        """``lo``/``hi`` clear of every body and zone by 1 cm (``host``, a body it stands on, aside)."""
        if any(_overlap(lo, hi, a, b, -0.01) for a, b in self.bodies + self.zones
               if host is None or a is not host[0]):
            return False
        return zone is None or not any(_overlap(*zone, a, b) for a, b in self.bodies)

    def add(self, lo, hi, zone=None) -> None:
        self.bodies.append((lo, hi))
        if zone is not None:
            self.zones.append(zone)


def _walls_of(room: Room):
    """(start (2,), end (2,), inward normal (2,)) of the room's four inner wall faces."""
    return [
        (np.array([room.x0, room.y0]), np.array([room.x1, room.y0]), np.array([0.0, 1.0])),
        (np.array([room.x1, room.y0]), np.array([room.x1, room.y1]), np.array([-1.0, 0.0])),
        (np.array([room.x1, room.y1]), np.array([room.x0, room.y1]), np.array([0.0, -1.0])),
        (np.array([room.x0, room.y1]), np.array([room.x0, room.y0]), np.array([1.0, 0.0])),
    ]


def _front_zone(lo, hi, normal2, depth=0.65):
    """Floor region in front of an object (the room a user needs to open it), world AABB."""
    zlo, zhi = lo.copy(), hi.copy()
    ax = 0 if abs(normal2[0]) > 0.5 else 1
    if normal2[ax] > 0:
        zlo[ax], zhi[ax] = hi[ax], hi[ax] + depth
    else:
        zlo[ax], zhi[ax] = lo[ax] - depth, lo[ax]
    return zlo, zhi


def _try_wall(model, room, layout, rng, host: Placed | None = None) -> Placed | None:
    """Place ``model`` with its back against one of the room's walls (or on top of ``host``)."""
    lo, hi = model.bounds()
    walls = _walls_of(room)
    order = rng.permutation(len(walls))
    for wi in order:
        a, b, n = walls[wi]
        yaw = float(np.arctan2(n[1], n[0]))
        length = float(np.linalg.norm(b - a))
        t_dir = (b - a) / length
        half_w = (hi[1] - lo[1]) / 2
        if length < 2 * half_w + 0.04:
            continue
        offsets = np.arange(half_w + 0.02, length - half_w - 0.02, 0.05)
        offsets = offsets[rng.permutation(len(offsets))]
        for off in offsets:
            xy = a + t_dir * off + n * (-lo[0] + 0.01)
            z = 0.0 if host is None else float(host.hi[2])
            pos = np.array([xy[0], xy[1], z])
            wlo, whi = _aabb(model, pos, yaw)
            on_host = host is None or (np.all(wlo[:2] >= host.lo[:2] - 1e-6) and np.all(whi[:2] <= host.hi[:2] + 1e-6))
            if not on_host:
                continue
            zone = _front_zone(wlo, whi, n) if model.joints else None
            if layout.free(wlo, whi, zone, None if host is None else (host.lo, host.hi)):
                layout.add(wlo, whi, zone)
                return Placed(model, pos, yaw, wlo, whi)
    return None


def _try_free(model, room, layout, rng) -> Placed | None:
    if min(room.x1 - room.x0, room.y1 - room.y0) < 2.0:
        return None
    margin = np.array([0.5, 0.5, 0.0])  # room to walk around a free-standing table
    for _ in range(40):
        yaw = float(rng.choice([0.0, np.pi / 2]))
        pos = np.array([rng.uniform(room.x0 + 0.8, room.x1 - 0.8), rng.uniform(room.y0 + 0.8, room.y1 - 0.8), 0.0])
        wlo, whi = _aabb(model, pos, yaw)
        if layout.free(wlo - margin, whi + margin):
            layout.add(wlo, whi)
            return Placed(model, pos, yaw, wlo, whi)
    return None


def _room_grid(rng, n_rooms: int) -> list[Room]:
    rows = 1 if n_rooms <= 3 else 2
    per_row = [n_rooms] if rows == 1 else [int(np.ceil(n_rooms / 2)), n_rooms // 2]
    width = float(sum(rng.uniform(3.0, 4.5) for _ in range(max(per_row))))
    rooms, y = [], 0.0
    kinds = list(ROOM_TYPES[:n_rooms])
    for k in per_row:
        depth = float(rng.uniform(3.0, 4.5))
        cuts = np.sort(rng.uniform(0.0, 1.0, k - 1)) if k > 1 else np.array([])
        edges = np.concatenate([[0.0], cuts, [1.0]])
        edges = 0.3 * edges + 0.7 * np.linspace(0, 1, k + 1)  # every room keeps ≥ 70% of its share
        xs = edges * width
        for i in range(k):
            rooms.append(Room(kinds.pop(0), xs[i] + WALL_T_M / 2, y + WALL_T_M / 2,
                              xs[i + 1] - WALL_T_M / 2, y + depth - WALL_T_M / 2))
        y += depth
    return rooms


def _doorways(rooms: list[Room], rng) -> list[tuple[np.ndarray, float]]:
    """Doorway centres (x, y) on shared walls and the yaw a door there opens towards (into a room)."""
    out = []
    for i, a in enumerate(rooms):
        for b in rooms[i + 1:]:
            if abs(a.x1 + WALL_T_M - b.x0) < 1e-6:  # side by side, shared wall at x
                lo, hi = max(a.y0, b.y0), min(a.y1, b.y1)
                if hi - lo > DOORWAY_W_M + 0.6:
                    out.append((np.array([a.x1 + WALL_T_M / 2, rng.uniform(lo + 0.8, hi - 0.8)]), 0.0))
            elif abs(a.y1 + WALL_T_M - b.y0) < 1e-6:  # stacked, shared wall at y
                lo, hi = max(a.x0, b.x0), min(a.x1, b.x1)
                if hi - lo > DOORWAY_W_M + 0.6:
                    out.append((np.array([rng.uniform(lo + 0.8, hi - 0.8), a.y1 + WALL_T_M / 2]), np.pi / 2))
    return out


def _structure(rooms: list[Room], doorways, name: str) -> ArticulatedModel:
    """Floor and walls as one static body (world frame = link frame), with gaps at doorways."""
    grey, wall_c = (0.55, 0.52, 0.5, 1.0), (0.93, 0.91, 0.87, 1.0)
    xmin, ymin = min(r.x0 for r in rooms) - WALL_T_M, min(r.y0 for r in rooms) - WALL_T_M
    xmax, ymax = max(r.x1 for r in rooms) + WALL_T_M, max(r.y1 for r in rooms) + WALL_T_M
    boxes = [Box((xmax - xmin, ymax - ymin, 0.1), ((xmin + xmax) / 2, (ymin + ymax) / 2, -0.05), grey)]
    lines: set[tuple] = set()
    for r in rooms:
        xs, ys = (r.x0 - WALL_T_M / 2, r.x1 + WALL_T_M / 2), (r.y0 - WALL_T_M / 2, r.y1 + WALL_T_M / 2)
        lines |= {(0, ys[0], xs[0], xs[1]), (0, ys[1], xs[0], xs[1]), (1, xs[0], ys[0], ys[1]),
                  (1, xs[1], ys[0], ys[1])}
    segments = _merge_lines(lines)
    for axis, c, a, b in segments:
        # a wall along axis 0 (x) at y = c holds the doorways with yaw π/2 whose y is c, and vice versa
        gaps = sorted(float(p[axis]) for p, yaw in doorways
                      if (axis == 0) == (abs(yaw) > 0.1) and abs(p[1 - axis] - c) < 1e-6)
        cuts = [a]
        for g in gaps:
            cuts += [g - DOORWAY_W_M / 2 - 0.05, g + DOORWAY_W_M / 2 + 0.05]
        cuts.append(b)
        for s, e in zip(cuts[::2], cuts[1::2]):
            if e - s < 1e-3:
                continue
            mid = (s + e) / 2
            size = (e - s + WALL_T_M, WALL_T_M, WALL_H_M) if axis == 0 else (WALL_T_M, e - s + WALL_T_M, WALL_H_M)
            centre = (mid, c, WALL_H_M / 2) if axis == 0 else (c, mid, WALL_H_M / 2)
            boxes.append(Box(size, centre, wall_c))
        for g in gaps:  # lintel above the doorway
            size = (DOORWAY_W_M + 0.1, WALL_T_M, WALL_H_M - 2.15) if axis == 0 else (WALL_T_M, DOORWAY_W_M + 0.1,
                                                                                     WALL_H_M - 2.15)
            centre = (g, c, (WALL_H_M + 2.15) / 2) if axis == 0 else (c, g, (WALL_H_M + 2.15) / 2)
            boxes.append(Box(size, centre, wall_c))
    return ArticulatedModel(name, "structure", [Link("base", boxes, mass_kg=1000.0)])


def _merge_lines(lines: set[tuple]) -> list[tuple]:
    """Merge collinear overlapping wall centre-lines (axis, coordinate, start, end)."""
    out = []
    for axis, c in sorted({(ln[0], round(ln[1], 6)) for ln in lines}):
        spans = sorted((ln[2], ln[3]) for ln in lines if ln[0] == axis and abs(ln[1] - c) < 1e-6)
        cur = list(spans[0])
        for s, e in spans[1:]:
            if s <= cur[1] + 1e-6:
                cur[1] = max(cur[1], e)
            else:
                out.append((axis, c, cur[0], cur[1]))
                cur = [s, e]
        out.append((axis, c, cur[0], cur[1]))
    return out


def generate_apartment(seed: int, n_rooms: int | None = None, randomisation=None
                       ) -> tuple[list[Room], list[Placed], ArticulatedModel]:
    """Rooms, placed objects and the static structure of apartment ``seed`` (deterministic).
    ``randomisation`` (a :class:`~houseditto.assets.randomise.Randomisation`): every object's build
    style, proportions in plan, physics and looks drawn from a second generator of the same seed."""
    from houseditto.assets.randomise import draw_style, randomise, stretch

    rng = np.random.default_rng(seed)
    dr_rng = np.random.default_rng([seed, 0xD0]) if randomisation is not None else None

    def make(category: str, name: str):
        if dr_rng is None:
            return build(category, int(rng.integers(2**31)), name)
        model = build(category, int(rng.integers(2**31)), name, draw_style(dr_rng, randomisation))
        if category != "room_door":
            stretch(model, (*dr_rng.uniform(*randomisation.stretch, 2), 1.0))
        return randomise(model, dr_rng, randomisation, stretch_model=False)
    n_rooms = int(rng.integers(1, 7)) if n_rooms is None else n_rooms
    if not 1 <= n_rooms <= 6:
        raise ValueError(f"n_rooms must be in 1..6, got {n_rooms}")
    rooms = _room_grid(rng, n_rooms)
    doorways = _doorways(rooms, rng)
    layout = Layout()
    placed: list[Placed] = []
    n_movable = 0

    def add(category: str, room: Room) -> None:
        nonlocal n_movable
        model = make(category, f"{category}_{len(placed)}")
        if n_movable + len(model.joints) > MAX_MOVABLE:
            return
        placement = CATEGORIES[category].placement
        p = None
        if placement == "free":
            p = _try_free(model, room, layout, rng)
        elif placement == "counter":
            hosts = [q for q in placed if q.model.category in ("base_cabinet", "counter")
                     and room.x0 <= q.position[0] <= room.x1 and room.y0 <= q.position[1] <= room.y1]
            for host in hosts:
                p = _try_wall(model, room, layout, rng, host)
                if p:
                    break
        else:
            p = _try_wall(model, room, layout, rng)
        if p is not None:
            placed.append(p)
            n_movable += len(model.joints)

    # doorway keep-outs (the swing of a room door and the passage) come first
    for centre, yaw in doorways:
        half = np.array([DOORWAY_W_M / 2 + 0.05, DOORWAY_W_M / 2 + 0.05])
        ext = np.array([1.1, half[1]]) if abs(yaw) < 0.1 else np.array([half[0], 1.1])
        layout.zones.append((np.array([*(centre - ext), 0.0]), np.array([*(centre + ext), WALL_H_M])))
    for centre, yaw in doorways:
        if rng.random() < 0.6:
            model = make("room_door", f"room_door_{len(placed)}")
            yaw = yaw + (np.pi if rng.random() < 0.5 else 0.0)
            pos = np.array([centre[0], centre[1], 0.0])
            lo, hi = _aabb(model, pos, yaw)
            placed.append(Placed(model, pos, yaw, lo, hi))
            n_movable += len(model.joints)
    for room in rooms:
        wish = WISHLIST[room.kind]
        for category in wish:
            if category in ("pantry", "storage_chest", "shelf", "table") and rng.random() < 0.4:
                continue
            add(category, room)
    extra = ["drawer_chest", "base_cabinet", "nightstand"]
    for attempt in range(30):
        if n_movable >= MIN_MOVABLE:
            break
        add(extra[attempt % 3], rooms[attempt % len(rooms)])
    structure = _structure(rooms, doorways, "structure")
    return rooms, placed, structure


def write_apartment(seed: int, out_dir: str | Path, n_rooms: int | None = None) -> Path:
    """Generate apartment ``seed`` into ``out_dir`` (scene.json, assets/*.urdf, ground_truth.json)."""
    rooms, placed, structure = generate_apartment(seed, n_rooms)
    meta = {"generator": "houseditto.assets.apartment", "seed": int(seed),
            "rooms": [{"kind": r.kind, "x0": r.x0, "y0": r.y0, "x1": r.x1, "y1": r.y1} for r in rooms]}
    return _write_scene(out_dir, f"apartment_{seed}", placed, structure, meta)


def write_object_scene(category: str, seed: int, out_dir: str | Path, with_floor: bool = True) -> Path:
    """The smallest scene: one object of ``category`` at the origin, front facing +x, standing (like
    furniture in a home) 10 cm in front of a wall, on a floor. ``scene.json`` declares the 3 m × 3 m room in
    front of the wall, so scans use the room viewpoint grid as in apartments.
    ``with_floor=False``: the bare object (no floor, wall or room)."""
    model = build(category, seed, f"{category}_0")
    pos = np.zeros(3)
    lo, hi = _aabb(model, pos, 0.0)
    structure = None
    meta = {"generator": "houseditto.assets.apartment.write_object_scene", "seed": int(seed),
            "category": category}
    if with_floor:
        back = float(lo[0]) - 0.1  # room behind for lids hinged at the back
        floor = Box((3.0, 3.0, 0.1), (back + 1.5, 0.0, -0.05), (0.55, 0.52, 0.5, 1.0))
        wall = Box((0.1, 3.0, 2.6), (back - 0.05, 0.0, 1.3), (0.93, 0.91, 0.87, 1.0))  # apartment walls
        structure = ArticulatedModel("structure", "structure", [Link("base", [floor, wall], mass_kg=1000.0)])
        meta["rooms"] = [{"kind": "room", "x0": back, "y0": -1.5, "x1": back + 3.0, "y1": 1.5}]
    return _write_scene(out_dir, f"{category}_{seed}", [Placed(model, pos, 0.0, lo, hi)], structure, meta)


def _write_scene(out_dir, name: str, placed: list[Placed], structure: ArticulatedModel | None, meta) -> Path:
    from houseditto.assets.ground_truth import model_joints_world

    out_dir = Path(out_dir)
    assets = out_dir / "assets"
    objects, joints = [], []
    if structure is not None:
        atomic_write_text(assets / "structure.urdf", structure.to_urdf())
        objects.append(SceneObject((assets / "structure.urdf").resolve(), (0.0, 0.0, 0.0), name="structure",
                                   category="structure"))
    for p in placed:
        urdf = assets / f"{p.model.name}.urdf"
        atomic_write_text(urdf, p.model.to_urdf())
        quat = tuple(map(float, yaw_to_quat(p.yaw)))
        joints += [j.to_dict() for j in model_joints_world(p.model, len(objects), p.position, quat)]
        objects.append(SceneObject(urdf.resolve(), tuple(map(float, p.position)), quat, 1.0, p.model.name,
                                   p.model.category))
    atomic_write_json(out_dir / "ground_truth.json", {"format_version": 1, "frame": "world", "units": "m, rad",
                                                      "joints": joints})
    return SceneSpec(objects, name, meta).save(out_dir / "scene.json")
