"""A minimal box-built articulated model and its URDF text; :func:`read_urdf` checks a user's URDF.

Frames: every link frame is its parent joint's frame; box offsets are in the link frame; joint
origins are in the parent link frame (no rotations: generated assets are axis-aligned in the object
frame, see :mod:`houseditto.conventions`). Units: metres, kilograms, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from houseditto.conventions import PRISMATIC, REVOLUTE
from houseditto.errors import InputFileError
from houseditto.io_utils import checked_path, is_file, is_inside, path_in_file, read_file_bytes, short, unit_or_none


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
    damping: float = 0.5
    """Viscous joint damping written to ``<dynamics>`` (N·s/m or N·m·s/rad)."""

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
              f'<dynamics damping="{j.damping:.6g}" friction="0.0"/>')
    return s + "</joint>"


# --- reading a user's URDF -----------------------------------------------------------------------
URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
MAX_URDF_BYTES = 64 * 1024 * 1024


@dataclass(frozen=True)
class UrdfJoint:
    """A joint as a URDF states it: ``origin_xyz`` (3,) m and ``origin_rpy`` (3,) rad of the child
    frame in the parent link frame; ``axis`` (3,) unit, in the joint frame; limits (rad or m), None
    when the joint has none (continuous, fixed, or no ``<limit>``)."""

    name: str
    joint_type: str
    parent: str
    child: str
    origin_xyz: tuple[float, float, float]
    origin_rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    lower: float | None
    upper: float | None


@dataclass(frozen=True)
class UrdfLink:
    """A link: ``mass_kg`` (None without ``<inertial>``) and the mesh files its geometry uses."""

    name: str
    mass_kg: float | None
    meshes: tuple[Path, ...]


@dataclass(frozen=True)
class UrdfDescription:
    """What :func:`read_urdf` checked of a URDF file: its tree of links and joints."""

    name: str
    path: Path
    links: tuple[UrdfLink, ...]
    joints: tuple[UrdfJoint, ...]
    root: str

    @property
    def meshes(self) -> tuple[Path, ...]:
        return tuple(m for lk in self.links for m in lk.meshes)


class _Urdf:
    """One pass over a parsed URDF, every value validated; errors name the file and the element."""

    def __init__(self, path: Path, confine_to: Path | None):
        self.path, self.confine_to = path, confine_to

    def fail(self, problem: str):
        raise InputFileError(self.path, problem)

    def attr(self, el, key: str, where: str, default: str | None = None) -> str:
        value = el.get(key, default)
        if value is None:
            self.fail(f"{where}: <{el.tag}> has no {key!r} attribute")
        return value

    def floats(self, el, key: str, where: str, n: int, default: str | None = None, minimum: float | None = None,
               positive: bool = False) -> tuple[float, ...]:
        text = self.attr(el, key, where, default)
        try:
            vals = tuple(float(t) for t in text.split())
        except ValueError:
            vals = ()
        if len(vals) != n:
            self.fail(f"{where}: {el.tag} {key}={short(text, 40)!r} must be {n} number(s)")
        if not all(math.isfinite(v) for v in vals):
            self.fail(f"{where}: {el.tag} {key}={short(text, 40)!r} holds NaN or infinite values")
        if positive and not all(v > 0 for v in vals):
            self.fail(f"{where}: {el.tag} {key}={short(text, 40)!r} must be positive")
        if minimum is not None and not all(v >= minimum for v in vals):
            self.fail(f"{where}: {el.tag} {key}={short(text, 40)!r} must be ≥ {minimum}")
        return vals

    def origin(self, el, where: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
        o = el.find("origin")
        if o is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return self.floats(o, "xyz", where, 3, "0 0 0"), self.floats(o, "rpy", where, 3, "0 0 0")

    def colours(self, el, where: str) -> None:
        for m in el.iter("material"):
            c = m.find("color")
            if c is not None:
                rgba = self.floats(c, "rgba", where, 4)
                if not all(0.0 <= v <= 1.0 for v in rgba):
                    self.fail(f"{where}: color rgba {rgba} must lie in [0, 1]")

    def mesh_file(self, filename: str, where: str) -> Path:
        rel = filename
        for prefix in ("package://", "file://"):
            rel = rel[len(prefix):] if rel.startswith(prefix) else rel
        p = path_in_file(rel, self.path, f"{where}: mesh filename")
        if self.confine_to is not None and p.is_absolute():
            self.fail(f"{where}: absolute mesh path {short(filename, 80)!r} is not allowed (paths are confined "
                      f"to the scene folder)")
        candidates = [self.path.parent / p]
        if filename.startswith("package://") and len(p.parts) > 1:  # package://NAME/rest: try rest too
            candidates.append(self.path.parent / Path(*p.parts[1:]))
        for c in candidates:
            if self.confine_to is not None and not is_inside(self.confine_to, c):
                self.fail(f"{where}: mesh path {short(filename, 80)!r} leaves the scene folder {self.confine_to}")
            if is_file(c):
                return c
        self.fail(f"{where}: mesh file {short(filename, 80)!r} not found (looked at {candidates[0]})")

    def geometry(self, el, where: str) -> list[Path]:
        g = el.find("geometry")
        shapes = [] if g is None else list(g)
        if len(shapes) != 1:
            self.fail(f"{where}: <{el.tag}> must hold a <geometry> with exactly one shape")
        s = shapes[0]
        if s.tag == "box":
            self.floats(s, "size", where, 3, positive=True)
        elif s.tag == "sphere":
            self.floats(s, "radius", where, 1, positive=True)
        elif s.tag in ("cylinder", "capsule"):
            self.floats(s, "radius", where, 1, positive=True)
            self.floats(s, "length", where, 1, positive=True)
        elif s.tag == "mesh":
            if s.get("scale") is not None:
                self.floats(s, "scale", where, 3, positive=True)
            return [self.mesh_file(self.attr(s, "filename", where), where)]
        else:
            self.fail(f"{where}: unknown geometry <{short(s.tag, 40)}>")
        return []

    def link(self, el, is_root: bool) -> UrdfLink:
        name = el.get("name")
        where = f"link {name!r}"
        mass = None
        inertials = el.findall("inertial")
        if len(inertials) > 1:
            self.fail(f"{where}: more than one <inertial>")
        if inertials:
            self.origin(inertials[0], where)
            m = inertials[0].find("mass")
            if m is not None:
                (mass,) = self.floats(m, "value", where, 1, minimum=0.0)
                if mass == 0.0 and not is_root:
                    self.fail(f"{where}: mass must be positive (only the root link may have mass 0)")
            inertia = inertials[0].find("inertia")
            if inertia is not None:
                for k in ("ixx", "iyy", "izz"):
                    self.floats(inertia, k, where, 1, "0", minimum=0.0)
                for k in ("ixy", "ixz", "iyz"):
                    self.floats(inertia, k, where, 1, "0")
        meshes = []
        for part in el.findall("visual") + el.findall("collision"):
            self.origin(part, where)
            meshes += self.geometry(part, where)
        self.colours(el, where)
        return UrdfLink(name, mass, tuple(meshes))

    def joint(self, el, links: set[str]) -> UrdfJoint:
        name = self.attr(el, "name", "a joint")
        where = f"joint {name!r}"
        jtype = self.attr(el, "type", where)
        if jtype not in URDF_JOINT_TYPES:
            self.fail(f"{where}: unknown joint type {short(jtype, 40)!r} (one of {list(URDF_JOINT_TYPES)})")
        ends = []
        for tag in ("parent", "child"):
            e = el.find(tag)
            if e is None:
                self.fail(f"{where}: no <{tag}>")
            link = self.attr(e, "link", where)
            if link not in links:
                self.fail(f"{where}: {tag} link {short(link, 40)!r} is not a link of this URDF")
            ends.append(link)
        xyz, rpy = self.origin(el, where)
        axis = (1.0, 0.0, 0.0)
        if jtype not in ("fixed", "floating"):
            a = el.find("axis")
            if a is not None:
                u = unit_or_none(np.asarray(self.floats(a, "xyz", where, 3)))
                if u is None:
                    self.fail(f"{where}: axis {a.get('xyz')!r} is a zero vector")
                axis = tuple(float(v) for v in u)
        lower = upper = None
        lim = el.find("limit")
        if lim is not None and jtype in ("revolute", "prismatic"):
            (lower,) = self.floats(lim, "lower", where, 1, "0")
            (upper,) = self.floats(lim, "upper", where, 1, "0")
            if lower > upper:
                self.fail(f"{where}: limit lower {lower:g} > upper {upper:g}")
        if lim is not None:
            for k in ("effort", "velocity"):
                self.floats(lim, k, where, 1, "0", minimum=0.0)
        dyn = el.find("dynamics")
        if dyn is not None:
            for k in ("damping", "friction"):
                self.floats(dyn, k, where, 1, "0", minimum=0.0)
        return UrdfJoint(name, jtype, ends[0], ends[1], xyz, rpy, axis, lower, upper)


def read_urdf(path: str | Path, confine_to: str | Path | None = None) -> UrdfDescription:
    """Parse and validate a URDF file: well-formed UTF-8 XML without entity declarations, one tree of
    uniquely named links and joints, known joint types, finite origins, normalisable joint axes,
    ordered limits, positive masses (the root link may have 0), positive box/sphere/cylinder sizes,
    colours in [0, 1], mesh files that exist. With ``confine_to`` (a folder) every mesh path must lie
    inside it: an absolute path or ``..`` leaving it is refused. Every problem raises
    :class:`InputFileError` naming the file and the link or joint."""
    import xml.etree.ElementTree as ET

    path = checked_path(path)
    data = read_file_bytes(path, max_bytes=MAX_URDF_BYTES)
    try:
        text = data.decode("utf-8").upper()
    except UnicodeDecodeError:
        raise InputFileError(path, "not a URDF (not UTF-8 text)") from None
    if "<!ENTITY" in text or "<!DOCTYPE" in text:
        raise InputFileError(path, "URDF files must not declare a DOCTYPE or entities")
    try:
        root = ET.fromstring(data)
    except (ET.ParseError, ValueError, LookupError, RecursionError) as exc:  # LookupError: unknown encoding
        raise InputFileError(path, f"not valid XML ({short(exc, 80)})") from None
    if root.tag != "robot":
        raise InputFileError(path, f"not a URDF (root element <{short(root.tag, 40)}>, expected <robot>)")
    r = _Urdf(path, Path(confine_to) if confine_to is not None else None)
    name = r.attr(root, "name", "robot")
    link_els = root.findall("link")
    if not link_els:
        r.fail("the URDF has no <link>")
    names = [r.attr(el, "name", "a link") for el in link_els]
    if len(set(names)) != len(names):
        r.fail(f"link name {next(n for n in names if names.count(n) > 1)!r} is used twice")
    joints = [r.joint(el, set(names)) for el in root.findall("joint")]
    if len({j.name for j in joints}) != len(joints):
        r.fail("a joint name is used twice")
    parent_of: dict[str, str] = {}
    for j in joints:
        if j.child in parent_of:
            r.fail(f"link {j.child!r} is the child of two joints")
        parent_of[j.child] = j.parent
    roots = [n for n in names if n not in parent_of]
    if len(roots) != 1:
        r.fail(f"the links must form one tree; roots found: {roots[:5]}")
    for n in names:  # every link must reach the root (no cycle)
        seen, k = set(), n
        while k in parent_of:
            if k in seen:
                r.fail(f"the joints form a cycle through link {k!r}")
            seen.add(k)
            k = parent_of[k]
    links = tuple(r.link(el, n == roots[0]) for el, n in zip(link_els, names))
    for el in root.findall("material"):
        r.colours(el, "material")
    return UrdfDescription(name, path, links, tuple(joints), roots[0])
