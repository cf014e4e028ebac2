"""Building blocks of box furniture: carcasses, doors, drawers, lids and handles.

All coordinates are in the object frame of :mod:`houseditto.conventions` (origin at the footprint
centre on the floor, front facing +x, width along y, z up), metres. Every movable part opens with a
positive joint value, limits ``[0, upper]``.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from houseditto.assets.urdf_model import ArticulatedModel, Box, Joint, Link
from houseditto.conventions import PRISMATIC, REVOLUTE

PANEL_M = 0.018
"""Carcass panel thickness (m)."""
FRONT_M = 0.02
"""Door / drawer-front thickness (m)."""
GAP_M = 0.004
"""Gap between neighbouring fronts (m)."""
HANDLE_STYLES = ("bar", "knob", "none", "edge", "recessed")
"""Handle shapes: a bar, a knob, none, an edge pull (a lip along the front's edge) and a recessed grip
(a nearly flush dark strip)."""

WOODS = [(0.76, 0.60, 0.42), (0.55, 0.38, 0.24), (0.90, 0.85, 0.76), (0.35, 0.25, 0.18)]
PAINTS = [(0.95, 0.95, 0.93), (0.30, 0.35, 0.40), (0.55, 0.65, 0.60), (0.80, 0.70, 0.55),
          (0.20, 0.30, 0.45), (0.85, 0.40, 0.30)]
METALS = [(0.75, 0.75, 0.78), (0.15, 0.15, 0.15), (0.70, 0.60, 0.35)]
APPLIANCE = [(0.92, 0.92, 0.92), (0.68, 0.69, 0.71), (0.18, 0.18, 0.20)]


def pick_colour(rng: np.random.Generator, palette) -> tuple[float, float, float, float]:
    """A palette colour with a little jitter, as rgba."""
    c = np.asarray(palette[rng.integers(len(palette))]) + rng.normal(0.0, 0.025, 3)
    r, g, b = np.clip(c, 0.02, 0.98)
    return (float(r), float(g), float(b), 1.0)


@dataclass(frozen=True)
class BuildStyle:
    """What a builder may vary beyond its category's own draws: the gap between neighbouring fronts
    and the handle shapes with their probabilities (:data:`DEFAULT_STYLE` is the apartments' look)."""

    gap_m: float = GAP_M
    """Gap between neighbouring fronts (m)."""
    handle_styles: tuple[str, ...] = HANDLE_STYLES[:3]
    """Handle shapes drawn from (names of :data:`HANDLE_STYLES`)."""
    handle_p: tuple[float, ...] = (0.55, 0.25, 0.20)
    """Their probabilities."""


DEFAULT_STYLE = BuildStyle()


@dataclass(frozen=True)
class Front:
    """A rectangle of the front plane ``x = x_front``: ``y0 < y1``, ``z0 < z1`` (metres); ``gap`` is
    left between the fronts it is split into."""

    y0: float
    y1: float
    z0: float
    z1: float
    gap: float = GAP_M

    @property
    def width(self) -> float:
        return self.y1 - self.y0

    @property
    def height(self) -> float:
        return self.z1 - self.z0

    def rows(self, fractions) -> list[Front]:
        """Split bottom-to-top into rows with the given height fractions, leaving fronts gaps."""
        f = np.asarray(fractions, dtype=float) / np.sum(fractions)
        edges = self.z0 + np.concatenate([[0.0], np.cumsum(f)]) * self.height
        g = self.gap / 2
        return [Front(self.y0, self.y1, a + g, b - g, self.gap) for a, b in pairwise(edges)]

    def columns(self, n: int) -> list[Front]:
        """Split left (−y) to right (+y) into ``n`` equal columns."""
        edges = np.linspace(self.y0, self.y1, n + 1)
        g = self.gap / 2
        return [Front(a + g, b - g, self.z0, self.z1, self.gap) for a, b in pairwise(edges)]


class ModelBuilder:
    """Accumulates links and joints of one object; the base link is created first."""

    def __init__(self, name: str, category: str, rng: np.random.Generator, style: BuildStyle = DEFAULT_STYLE):
        self.rng, self.style = rng, style
        self.base = Link("base", [], mass_kg=20.0)
        self.model = ArticulatedModel(name=name, category=category, links=[self.base])

    def box(self, size, centre, rgba) -> None:
        """A static box of the base link (object frame)."""
        self.base.boxes.append(Box(tuple(map(float, size)), tuple(map(float, centre)), rgba))

    def carcass(self, width, depth, z0, z1, rgba, back=True, top=True, shelves=0) -> Front:
        """Open-front carcass spanning x ∈ [−depth/2, depth/2]; returns its front opening."""
        t = PANEL_M
        h = z1 - z0
        x_mid = 0.0
        for sy in (-1, 1):
            self.box((depth, t, h), (x_mid, sy * (width / 2 - t / 2), z0 + h / 2), rgba)
        self.box((depth, width - 2 * t, t), (x_mid, 0.0, z0 + t / 2), rgba)
        if top:
            self.box((depth, width - 2 * t, t), (x_mid, 0.0, z1 - t / 2), rgba)
        if back:
            self.box((t, width - 2 * t, h - 2 * t), (-depth / 2 + t / 2, 0.0, z0 + h / 2), rgba)
        for k in range(shelves):
            z = z0 + h * (k + 1) / (shelves + 1)
            self.box((depth - 2 * t, width - 2 * t, t), (t / 2, 0.0, z), rgba)
        return Front(-width / 2, width / 2, z0, z1, self.style.gap_m)

    def pick_handle(self) -> str:
        """A handle shape drawn by the style's probabilities."""
        s = self.style
        return str(s.handle_styles[self.rng.choice(len(s.handle_styles), p=s.handle_p)])

    def _link(self, name: str, boxes: list[Box], mass: float) -> str:
        link_name = f"{name}_{len(self.model.links)}"
        self.model.links.append(Link(link_name, boxes, mass_kg=mass))
        return link_name

    def _handle(self, style: str, at_y: float, at_z: float, vertical: bool, rgba,
                thickness: float = FRONT_M) -> list[Box]:
        """Handle boxes in a front's link frame, on its outer face (x = thickness/2)."""
        if style == "none":
            return []
        if style == "knob":
            return [Box((0.03, 0.025, 0.025), (thickness / 2 + 0.015, at_y, at_z), rgba)]
        length = float(self.rng.uniform(0.10, 0.22))
        if style == "recessed":  # a dark strip 2 mm proud of the face
            size = (0.002, 0.03, length) if vertical else (0.002, length, 0.03)
            return [Box(size, (thickness / 2 + 0.001, at_y, at_z), (0.08, 0.08, 0.08, 1.0))]
        if style == "edge":  # a thin lip standing 1 cm proud, longer than a bar
            size = (0.012, 0.012, 1.8 * length) if vertical else (0.012, 1.8 * length, 0.012)
            return [Box(size, (thickness / 2 + 0.006, at_y, at_z), rgba)]
        size = (0.025, 0.018, length) if vertical else (0.025, length, 0.018)
        return [Box(size, (thickness / 2 + 0.0125, at_y, at_z), rgba)]

    def door(self, f: Front, x_front: float, hinge: str, rgba, handle: str, handle_rgba,
             upper=None, mass=None, thickness: float = FRONT_M) -> None:
        """A door on front rectangle ``f`` whose back face is at ``x_front``; ``hinge`` ∈ left (−y),
        right (+y), bottom, top."""
        rng = self.rng
        w, h = f.width, f.height
        xc = x_front + thickness / 2
        inset = 0.06
        if hinge in ("left", "right"):
            sgn = -1.0 if hinge == "left" else 1.0
            y_h = f.y0 if hinge == "left" else f.y1
            origin = (xc, y_h, (f.z0 + f.z1) / 2)
            panel = Box((thickness, w, h), (0.0, -sgn * w / 2, 0.0), rgba)
            hz = float(np.clip(rng.uniform(-0.1, 0.1) * h, -h / 2 + 0.1, h / 2 - 0.1))
            boxes = [panel, *self._handle(handle, -sgn * (w - inset), hz, True, handle_rgba, thickness)]
            axis = (0.0, 0.0, sgn)
            upper = float(rng.uniform(np.deg2rad(85), np.deg2rad(115))) if upper is None else upper
        else:
            sgn = 1.0 if hinge == "bottom" else -1.0
            z_h = f.z0 if hinge == "bottom" else f.z1
            origin = (xc, (f.y0 + f.y1) / 2, z_h)
            panel = Box((thickness, w, h), (0.0, 0.0, sgn * h / 2), rgba)
            boxes = [panel, *self._handle(handle, 0.0, sgn * (h - inset), False, handle_rgba, thickness)]
            axis = (0.0, sgn, 0.0)
            upper = float(rng.uniform(np.deg2rad(80), np.deg2rad(95))) if upper is None else upper
        mass = float(np.clip(w * h * 12.0, 1.0, 12.0)) if mass is None else mass
        child = self._link("door", boxes, mass)
        self.model.joints.append(Joint(f"{child}_joint", REVOLUTE, "base", child, origin, axis, 0.0, upper))

    def drawer(self, f: Front, x_front: float, depth: float, rgba, inner_rgba, handle: str,
               handle_rgba) -> None:
        """A drawer: front panel on ``f`` plus an open tray reaching ``depth`` behind it."""
        w, h = f.width, f.height
        t = 0.012
        tray_h = max(h - 0.05, 0.04)
        tray_w = w - 2 * PANEL_M - 0.01
        zc = -h / 2 + 0.02 + tray_h / 2
        boxes = [
            Box((FRONT_M, w, h), (0.0, 0.0, 0.0), rgba),
            Box((depth, tray_w, t), (-depth / 2 - FRONT_M / 2, 0.0, -h / 2 + 0.02), inner_rgba),
            Box((t, tray_w, tray_h), (-depth - FRONT_M / 2 + t / 2, 0.0, zc), inner_rgba),
        ]
        for sy in (-1, 1):
            boxes.append(Box((depth, t, tray_h), (-depth / 2 - FRONT_M / 2, sy * (tray_w / 2 - t / 2), zc),
                             inner_rgba))
        hz = h * 0.15 if h > 0.2 else 0.0
        boxes += self._handle(handle, 0.0, hz, False, handle_rgba)
        origin = (x_front + FRONT_M / 2, (f.y0 + f.y1) / 2, (f.z0 + f.z1) / 2)
        upper = float(self.rng.uniform(0.75, 0.9) * depth)
        child = self._link("drawer", boxes, float(np.clip(w * h * 10.0, 0.8, 6.0)))
        self.model.joints.append(Joint(f"{child}_joint", PRISMATIC, "base", child, origin, (1.0, 0.0, 0.0),
                                       0.0, upper))

    def lid(self, width, depth, z_top, rgba, handle: str, handle_rgba, x_back=None, upper=None) -> None:
        """A lid hinged along its back edge (x = ``x_back``) at height ``z_top``, opening upwards."""
        x_back = -depth / 2 if x_back is None else x_back
        boxes = [Box((depth, width, FRONT_M), (depth / 2, 0.0, FRONT_M / 2), rgba)]
        if handle != "none":
            boxes.append(Box((0.025, 0.12, 0.02), (depth + 0.0125, 0.0, FRONT_M / 2), handle_rgba))
        upper = float(self.rng.uniform(np.deg2rad(80), np.deg2rad(95))) if upper is None else upper
        child = self._link("lid", boxes, float(np.clip(width * depth * 8.0, 0.5, 8.0)))
        self.model.joints.append(Joint(f"{child}_joint", REVOLUTE, "base", child, (x_back, 0.0, z_top),
                                       (0.0, -1.0, 0.0), 0.0, upper))

    def slider(self, f: Front, x_front: float, direction: float, travel: float, rgba, handle: str,
               handle_rgba) -> None:
        """A lateral sliding panel on ``f`` moving along ``direction`` · y (±1) by up to ``travel``."""
        w, h = f.width, f.height
        boxes = [Box((FRONT_M, w, h), (0.0, 0.0, 0.0), rgba)]
        boxes += self._handle(handle, -direction * (w / 2 - 0.05), 0.0, True, handle_rgba)
        origin = (x_front + FRONT_M / 2, (f.y0 + f.y1) / 2, (f.z0 + f.z1) / 2)
        child = self._link("slider", boxes, float(np.clip(w * h * 10.0, 2.0, 15.0)))
        self.model.joints.append(Joint(f"{child}_joint", PRISMATIC, "base", child, origin,
                                       (0.0, direction, 0.0), 0.0, travel))
