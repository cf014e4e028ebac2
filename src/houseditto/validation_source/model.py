"""An articulated object of the validation source and its URDF + OBJ files.

The builder describes an object in its own **object frame** (metres, z up): origin at the front-left-
bottom corner of the footprint, width along +x, depth along +y (the front faces −y), height along +z.
Geometry is given at the closed state, in that frame. The writer then expresses it in URDF the way
other tools do, chosen from the object's seed: link frames at a part's corner, centre or hinge end,
rotated link and inertial frames, joint origins away from the parent's origin, revolute axes scaled
(``0 0 -2``) and of either sign with the limit range on the matching side, ``<dynamics>`` set, visual
meshes in a frame of their own. The kinematics are the same whatever the choices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from houseditto.io_utils import atomic_write_text
from houseditto.validation_source.mesh import Mesh, merge, obj_text

FIXED, REVOLUTE, PRISMATIC = "fixed", "revolute", "prismatic"


@dataclass(frozen=True)
class Piece:
    """A convex piece of a part: ``mesh`` (object frame, closed state) and its axis-aligned
    collision box (``box_centre`` (3,), ``box_size`` (3,), metres, object frame)."""

    mesh: Mesh
    box_centre: tuple[float, float, float]
    box_size: tuple[float, float, float]


@dataclass
class Part:
    """A link of the object. ``kind``: fixed | revolute | prismatic (the joint to ``parent``);
    ``axis`` (3,) unit, object frame, the direction of positive (opening) travel by the right-hand
    rule; ``point`` (3,) a point on a revolute axis (m, object frame); ``travel`` the opening range
    (rad or m, > 0)."""

    name: str
    pieces: list[Piece]
    mass_kg: float
    parent: str | None = None
    kind: str = FIXED
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    point: tuple[float, float, float] = (0.0, 0.0, 0.0)
    travel: float = 0.0

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) (3,) of the part's meshes (m, object frame, closed state)."""
        lo = np.min([p.mesh.bounds()[0] for p in self.pieces], axis=0)
        hi = np.max([p.mesh.bounds()[1] for p in self.pieces], axis=0)
        return lo, hi


@dataclass
class ObjectModel:
    """One object: ``parts[0]`` is the root (the carcass); ``rgba`` per part name (default ``colour``)."""

    name: str
    category: str
    parts: list[Part]
    colour: tuple[float, float, float, float]
    part_colour: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)

    def add(self, part: Part) -> Part:
        self.parts.append(part)
        return part

    @property
    def movable(self) -> list[Part]:
        return [p for p in self.parts if p.kind != FIXED]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) (3,) of the closed object (m, object frame)."""
        lo, hi = zip(*(p.bounds() for p in self.parts))
        return np.min(lo, axis=0), np.max(hi, axis=0)


# --- rotations -----------------------------------------------------------------------------------
def rot(axis: int, angle: float) -> np.ndarray:
    """(3, 3) rotation by ``angle`` rad about coordinate ``axis`` (0 x, 1 y, 2 z)."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = (axis + 1) % 3, (axis + 2) % 3
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def rpy_of(r: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (rad) of ``r`` = Rz(yaw) Ry(pitch) Rx(roll)."""
    if abs(r[2, 0]) < 1.0 - 1e-10:
        return (math.atan2(r[2, 1], r[2, 2]), math.asin(-r[2, 0]), math.atan2(r[1, 0], r[0, 0]))
    pitch = math.copysign(math.pi / 2.0, -r[2, 0])  # gimbal lock: put all of the turn into yaw
    return (0.0, pitch, math.atan2(-r[0, 1], r[1, 1]))


def rpy_matrix(rpy) -> np.ndarray:
    return rot(2, rpy[2]) @ rot(1, rpy[1]) @ rot(0, rpy[0])


_FRAME_TURNS = ((0, 0.0), (2, math.pi / 2), (2, -math.pi / 2), (2, math.pi), (0, math.pi / 2), (1, -math.pi / 2))


# --- writing -------------------------------------------------------------------------------------
def _f(v) -> str:
    return " ".join(f"{float(x) + 0.0:.9g}" for x in np.ravel(v))


@dataclass(frozen=True)
class _Frame:
    origin: np.ndarray
    rotation: np.ndarray

    def to_local(self, p) -> np.ndarray:
        return (np.asarray(p, dtype=np.float64) - self.origin) @ self.rotation


def _choose_frame(part: Part, rng: np.random.Generator) -> _Frame:
    """Where the link frame goes (object frame): on the hinge line for revolute parts, else at a
    corner or the centre of the part; turned by one of a few rotations or a random one."""
    lo, hi = part.bounds()
    if part.kind == REVOLUTE:
        a, q = np.asarray(part.axis), np.asarray(part.point)
        ts = [(c - q) @ a for c in (lo, hi)]
        origin = q + a * float(rng.choice([min(ts), max(ts), (ts[0] + ts[1]) / 2.0]))
    else:
        origin = [lo, hi, (lo + hi) / 2.0][int(rng.integers(3))]
    pick = int(rng.integers(len(_FRAME_TURNS) + 1))
    if pick == len(_FRAME_TURNS):
        r = rpy_matrix(rng.uniform(-math.pi, math.pi, 3))
    else:
        r = rot(*_FRAME_TURNS[pick])
    return _Frame(np.asarray(origin, dtype=np.float64), r)


def write_object(model: ObjectModel, folder: Path, rng: np.random.Generator) -> Path:
    """Write ``folder/<name>.urdf`` and its meshes ``folder/<name>/<part>.obj``; returns the URDF path.
    The URDF's root link frame is the object frame."""
    frames = {}
    for i, part in enumerate(model.parts):
        frames[part.name] = _Frame(np.zeros(3), np.eye(3)) if i == 0 else _choose_frame(part, rng)
    out = ['<?xml version="1.0" encoding="utf-8"?>',
           f"<!-- houseditto.validation_source: {model.category} -->", f"<robot name={quoteattr(model.name)}>"]
    for part in model.parts:
        out.append(_link_xml(model, part, frames[part.name], folder, rng))
    for part in model.parts[1:]:
        out.append(_joint_xml(part, frames[part.parent], frames[part.name], rng))
    out.append("</robot>")
    path = folder / f"{model.name}.urdf"
    atomic_write_text(path, "\n".join(out) + "\n")
    return path


def _link_xml(model: ObjectModel, part: Part, frame: _Frame, folder: Path, rng) -> str:
    lo, hi = part.bounds()
    centre = frame.to_local((lo + hi) / 2.0)
    size = np.maximum(hi - lo, 1e-3)
    m = part.mass_kg
    inertia = [m / 12.0 * (size[(k + 1) % 3] ** 2 + size[(k + 2) % 3] ** 2) for k in range(3)]
    inertial_rpy = rng.uniform(-math.pi, math.pi, 3) if rng.random() < 0.5 else np.zeros(3)
    lines = [f"  <link name={quoteattr(part.name)}>",
             f'    <inertial><origin xyz="{_f(centre)}" rpy="{_f(inertial_rpy)}"/><mass value="{m:.6g}"/>'
             f'<inertia ixx="{inertia[0]:.6g}" ixy="0" ixz="0" iyy="{inertia[1]:.6g}" iyz="0" '
             f'izz="{inertia[2]:.6g}"/></inertial>']
    mesh = merge([p.mesh for p in part.pieces])
    local = mesh.transformed(frame.rotation.T, -frame.origin @ frame.rotation)
    offset = np.zeros(3)
    if rng.random() < 0.4:  # the mesh file in a frame of its own: centred, placed by the visual origin
        offset = (local.vertices.min(axis=0) + local.vertices.max(axis=0)) / 2.0
        local = Mesh(local.vertices - offset, local.faces)
    rel = f"{model.name}/{part.name}.obj"
    atomic_write_text(folder / rel, obj_text(local, f"{model.name} {part.name}, metres"))
    rgba = model.part_colour.get(part.name, model.colour)
    lines.append(f'    <visual><origin xyz="{_f(offset)}"/><geometry><mesh filename="{rel}"/></geometry>'
                 f'<material name="m_{part.name}"><color rgba="{_f(rgba)}"/></material></visual>')
    box_rpy = _f(rpy_of(frame.rotation.T))
    for p in part.pieces:
        c = frame.to_local(p.box_centre)
        lines.append(f'    <collision><origin xyz="{_f(c)}" rpy="{box_rpy}"/>'
                     f'<geometry><box size="{_f(p.box_size)}"/></geometry></collision>')
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_xml(part: Part, parent: _Frame, child: _Frame, rng) -> str:
    xyz = parent.to_local(child.origin)
    rel = parent.rotation.T @ child.rotation
    head = (f"  <joint name={quoteattr('j_' + part.name)} type={quoteattr(part.kind)}>"
            f'<origin xyz="{_f(xyz)}" rpy="{_f(rpy_of(rel))}"/>'
            f"<parent link={quoteattr(part.parent)}/><child link={quoteattr(part.name)}/>")
    if part.kind == FIXED:
        return head + "</joint>"
    axis = child.rotation.T @ np.asarray(part.axis, dtype=np.float64)
    sign = 1.0 if rng.random() < 0.5 else -1.0
    # PyBullet scales a prismatic joint's travel by |axis|: only revolute axes may be non-unit
    scale = float(rng.choice([1.0, 2.0, 0.5, 1.5])) if part.kind == REVOLUTE else 1.0
    lower, upper = (0.0, part.travel) if sign > 0 else (-part.travel, 0.0)
    return (head + f'<axis xyz="{_f(sign * scale * axis)}"/>'
            f'<limit lower="{lower + 0.0:.6g}" upper="{upper + 0.0:.6g}" effort="{rng.uniform(20, 200):.4g}" '
            f'velocity="{rng.uniform(0.5, 4):.3g}"/>'
            f'<dynamics damping="{rng.uniform(0.01, 0.4):.3g}" friction="{rng.uniform(0.0, 0.2):.3g}"/></joint>')
