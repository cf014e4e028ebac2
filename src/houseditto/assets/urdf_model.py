"""A minimal box-built articulated model and its URDF text.

Frames: every link frame is its parent joint's frame; box offsets are in the link frame; joint
origins are in the parent link frame (no rotations: generated assets are axis-aligned in the object
frame, see :mod:`houseditto.conventions`). Units: metres, kilograms, radians.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from xml.sax.saxutils import quoteattr

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE


@dataclass(frozen=True)
class Box:
    """An axis-aligned box: ``size`` (3,) edge lengths, ``centre`` (3,) in the link frame, ``rgba``."""

    size: tuple[float, float, float]
    centre: tuple[float, float, float]
    rgba: tuple[float, float, float, float]

    def corners(self) -> np.ndarray:
        """(8, 3) corner points in the link frame."""
        half = np.asarray(self.size) / 2.0
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return np.asarray(self.centre) + signs * half


@dataclass
class Link:
    name: str
    boxes: list[Box] = field(default_factory=list)
    mass_kg: float = 1.0

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) corners (3,) of the link's boxes in its own frame."""
        pts = np.concatenate([b.corners() for b in self.boxes])
        return pts.min(axis=0), pts.max(axis=0)


@dataclass
class Joint:
    """A joint between two links; ``origin`` (3,) is the child frame's position in the parent frame."""

    name: str
    joint_type: str  # "revolute" | "prismatic" | "fixed"
    parent: str
    child: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0

    @property
    def movable(self) -> bool:
        return self.joint_type in (REVOLUTE, PRISMATIC)


@dataclass
class ArticulatedModel:
    """Links and joints of one object, rooted at ``links[0]`` (the fixed base)."""

    name: str
    category: str
    links: list[Link]
    joints: list[Joint] = field(default_factory=list)

    def link(self, name: str) -> Link:
        for lk in self.links:
            if lk.name == name:
                return lk
        raise KeyError(name)

    def link_origin(self, name: str) -> np.ndarray:
        """(3,) position of a link frame in the object frame at the zero (closed) state."""
        pos = np.zeros(3)
        by_child = {j.child: j for j in self.joints}
        while name in by_child:
            j = by_child[name]
            pos += np.asarray(j.origin)
            name = j.parent
        return pos

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) (3,) of all boxes in the object frame at the closed state."""
        lo, hi = [], []
        for lk in self.links:
            a, b = lk.bounds()
            o = self.link_origin(lk.name)
            lo.append(a + o)
            hi.append(b + o)
        return np.min(lo, axis=0), np.max(hi, axis=0)

    def to_urdf(self) -> str:
        """URDF XML text; collision geometry equals visual geometry."""
        out = ['<?xml version="1.0"?>', f"<robot name={quoteattr(self.name)}>"]
        for lk in self.links:
            out.append(_link_xml(lk))
        for j in self.joints:
            out.append(_joint_xml(j))
        out.append("</robot>")
        return "\n".join(out) + "\n"


def format_floats(v) -> str:
    return " ".join(f"{float(x):.6g}" for x in v)


def _link_xml(lk: Link) -> str:
    lo, hi = lk.bounds()
    size = np.maximum(hi - lo, 1e-3)
    centre = (lo + hi) / 2.0
    m = lk.mass_kg
    ixx, iyy, izz = (m / 12.0 * (size[1] ** 2 + size[2] ** 2), m / 12.0 * (size[0] ** 2 + size[2] ** 2),
                     m / 12.0 * (size[0] ** 2 + size[1] ** 2))
    parts = [f"  <link name={quoteattr(lk.name)}>",
             f'    <inertial><origin xyz="{format_floats(centre)}"/><mass value="{m:.6g}"/>'
             f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" iyz="0"/></inertial>']
    for b in lk.boxes:
        geom = f'<origin xyz="{format_floats(b.centre)}"/><geometry><box size="{format_floats(b.size)}"/></geometry>'
        parts.append(f'    <visual>{geom}<material name="c{format_floats(b.rgba).replace(" ", "_")}">'
                     f'<color rgba="{format_floats(b.rgba)}"/></material></visual>')
        parts.append(f"    <collision>{geom}</collision>")
    parts.append("  </link>")
    return "\n".join(parts)


def _joint_xml(j: Joint) -> str:
    s = (f"  <joint name={quoteattr(j.name)} type={quoteattr(j.joint_type)}>"
         f"<parent link={quoteattr(j.parent)}/><child link={quoteattr(j.child)}/>"
         f'<origin xyz="{format_floats(j.origin)}"/>')
    if j.movable:
        s += (f'<axis xyz="{format_floats(j.axis)}"/>'
              f'<limit lower="{j.lower:.6g}" upper="{j.upper:.6g}" effort="100" velocity="3"/>'
              '<dynamics damping="0.5" friction="0.0"/>')
    return s + "</joint>"
